"""A simulation's result: times, every configuration and the actions at each time, and how it was
computed; CSV out and back in."""

from __future__ import annotations

import csv
import io
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from pathlib import Path

    import numpy as np

    from ..language.model import Model
    from ..numeric import NumericModel
    from .limits import Crossing


@dataclass(eq=False)  # not frozen: a frozen dataclass's __init__ costs 2 us more, a tenth of a warm call's Python
class Trajectory:
    """`t` (k,), `y` (k, n: every configuration, algebraic ones computed and periodic ones wrapped
    into their range at each output) and `u` (k, m: the actions then). `tr["theta"]` is a column
    by name (a configuration, an action or "t"); `final` the last configuration. `engine` and
    `method` say what computed it ("native", "scipy" or "numpy"; "RK45", "RK4", …), `engine_note`
    why that engine when `auto` chose; `steps` the accepted steps, `nfev` evaluations of f;
    `crossings` what left its limits (with on_limit="warn"; the one it stopped at with "stop")."""

    t: np.ndarray
    y: np.ndarray
    u: np.ndarray
    config_names: tuple[str, ...]
    action_names: tuple[str, ...]
    engine: str = ""
    method: str = ""
    steps: int = 0
    nfev: int = 0
    wall_time: float = 0.0
    engine_note: str | None = None
    model_name: str = ""
    extra: dict[str, Any] = field(default_factory=dict, repr=False)  # an engine's own notes, JSON-ish
    #: the values that left their limits (`dcml.simulation.limits.Crossing`), in time order
    crossings: tuple[Crossing, ...] = ()

    def __len__(self) -> int:
        return len(self.t)

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "t":
            return self.t
        if name in self.config_names:
            return self.y[:, self.config_names.index(name)]
        if name in self.action_names:
            return self.u[:, self.action_names.index(name)]
        known = ", ".join(("t", *self.config_names, *self.action_names))
        raise KeyError(f"the trajectory has no column `{name}`; it has {known}")

    @property
    def final(self) -> dict[str, float]:
        """Every configuration's value at the last output."""
        return {name: float(v) for name, v in zip(self.config_names, self.y[-1], strict=True)}

    @property
    def header(self) -> list[str]:
        return ["t", *self.config_names, *self.action_names]

    def to_csv(self, target: str | os.PathLike[str] | io.TextIOBase) -> None:
        """Write the header (t, every configuration, every action) and one row per output, each
        number with all its digits (`repr`), so `from_csv` reads back exactly the same values. A path
        is replaced all at once, never through a symbolic link (`dcml.outputs.write`)."""
        if isinstance(target, str | os.PathLike):
            from .. import outputs

            text = io.StringIO()
            self._write(text)
            outputs.write(target, text.getvalue().encode("utf-8"))
        else:
            self._write(target)

    def _write(self, f) -> None:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(self.header)
        for t, y, u in zip(self.t.tolist(), self.y.tolist(), self.u.tolist(), strict=True):
            writer.writerow([repr(t), *map(repr, y), *map(repr, u)])

    @classmethod
    def from_csv(
        cls,
        source: str | os.PathLike[str] | io.TextIOBase,
        model: Model | NumericModel | None = None,
        *,
        actions: Sequence[str] | None = None,
    ) -> Trajectory:
        """Read a CSV written by `to_csv`. The header does not say where the configurations end, so
        give the model (a `Model` or `NumericModel`; its names must match the header) or the
        action names (the last columns)."""
        import numpy as np

        if isinstance(source, str | os.PathLike):
            with open(source, newline="", encoding="utf-8") as f:
                rows = list(csv.reader(f))
        else:
            rows = list(csv.reader(source))
        if not rows or not rows[0] or rows[0][0] != "t":
            raise ValueError("not a trajectory CSV: the first column must be `t`")
        header = rows[0][1:]
        if model is not None:
            configs = tuple(getattr(c, "name", c) for c in getattr(model, "configs", None) or model.configurations)
            action_names = tuple(getattr(a, "name", a) for a in model.actions)
            if tuple(header) != configs + action_names:
                raise ValueError(
                    f"the CSV's columns ({', '.join(header)}) are not model `{getattr(model, 'name', '')}`'s"
                    f" configurations and actions ({', '.join(configs + action_names)})"
                )
        elif actions is not None:
            action_names = tuple(actions)
            if tuple(header[len(header) - len(action_names) :]) != action_names:
                raise ValueError(f"the CSV's last columns are not the actions {', '.join(action_names)}")
            configs = tuple(header[: len(header) - len(action_names)])
        else:
            raise ValueError("give the model or the action names: the CSV header alone does not say which are which")
        try:
            data = np.array([[float(v) for v in row] for row in rows[1:] if row], dtype=float)
        except ValueError as error:
            raise ValueError(f"not a trajectory CSV: {error}") from None
        data = data.reshape(-1, 1 + len(header))
        n = len(configs)
        return cls(data[:, 0], data[:, 1 : 1 + n], data[:, 1 + n :], configs, action_names, engine="csv")

    def plot(self, path: str | os.PathLike[str], **options: Any) -> Path:  # options: plot_trajectory's
        """Draw the trajectory into `path` (PNG or SVG); see `dcml.simulation.trajectory_plot.plot_trajectory`."""
        from .trajectory_plot import plot_trajectory

        return plot_trajectory(self, path, **options)
