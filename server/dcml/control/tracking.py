"""`track(model, reference, …)`: a time-varying LQR along a reference and its closed loop, as plain data.

    import dcml
    from dcml.control import track
    unicycle = dcml.load("examples/unicycle.dcml").model("Unicycle")
    result = track(unicycle, {"start": {"x": 0, "y": 0, "theta": 0}, "controls": [({"v": 0.5, "omega": 0.4}, 15)]},
                   dt=0.1, offset={"y": 0.2})
    result.summary()["final_error"]          # each configuration's error at the reference's end
    result.law.gains.shape                   # (N, m, n): the law (`TrackingLaw`) the loop ran
    result.csv_text(); result.plot("track.png")

The reference is a `PlanResult` (its controls, re-simulated on steps of dt), a mapping with `start`
(every differential configuration, by name or in CONFIG order) and `controls` (pairs of the actions,
by name or in ACTION order, and a duration [s]), or a `reference.Reference` already made. The law
is `lqr.tracking_law` with Bryson's weights under the ones given; the loop `closed_loop.simulate_loop`
from the reference's start moved by `offset`.
"""

from __future__ import annotations

import io
import math
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import lqr
from .closed_loop import ClosedLoop, simulate_loop
from .law import TrackingLaw
from .reference import Reference, ReferenceError, extend, from_controls, from_plan
from .track_request import DEFAULT_DT, DEFAULT_SUBSTEPS

#: An action this close to its limit (relative to the limit's size, at least absolutely) counts as saturated.
SATURATION = 1e-9


class TrackError(ValueError):
    """The tracking run cannot be made as asked; the message says why (and `key`, when known, which
    argument or scenario value)."""

    def __init__(self, message: str, key: str | None = None) -> None:
        super().__init__(message)
        self.key = key


@dataclass(frozen=True)
class TrackResult:
    """The law, the closed loop it drove, and what they were made from."""

    model_name: str
    config_names: tuple[str, ...]
    action_names: tuple[str, ...]
    law: TrackingLaw
    loop: ClosedLoop
    weights: lqr.Weights
    source: str  # where the reference came from ("plan", "optimized plan", "schedule", …)
    reference_steps: int  # the reference's own steps (the law's may go on, at rest, to t_end)
    substeps: int
    offset: dict[str, float]
    algebraic: tuple[int, ...]
    plane: tuple[str, str] | None  # the configurations of the plane (x, y), when the model has them
    heading: str | None
    law_time: float  # making the law [s]
    plan: dict[str, Any] | None = None  # the plan's summary, when the reference is a plan made for it
    note: str | None = None
    drawing: dict[str, Any] = field(default_factory=dict, repr=False)  # title, size, dpi

    def errors(self) -> np.ndarray:
        """(K + 1, n): the loop's error from the reference at each step (periodic ones wrapped; past the
        reference's end, from its last state)."""
        X = self.loop.states
        return np.array([self.law.error(k, X[k]) for k in range(len(X))])

    def plane_error(self) -> np.ndarray | None:
        """(K + 1,): the distance from the reference in the plane, when there is one."""
        if self.plane is None:
            return None
        e = self.errors()
        i, j = (self.config_names.index(n) for n in self.plane)
        return np.hypot(e[:, i], e[:, j])

    def saturated(self) -> np.ndarray:
        """(K, m) bools: each action at its limit."""
        U = self.loop.actions
        low, high = self.law.u_low, self.law.u_high
        near = SATURATION * np.maximum(1.0, np.maximum(np.abs(np.nan_to_num(low)), np.abs(np.nan_to_num(high))))
        return (low + near >= U) | (high - near <= U)

    def summary(self) -> dict[str, Any]:
        """Plain data for JSON: the reference, the law, the loop's errors."""
        e = self.errors()
        N = self.reference_steps
        names = self.config_names
        plane = self.plane_error()
        finite = bool(np.all(np.isfinite(self.loop.states)))
        sat = self.saturated()
        out: dict[str, Any] = {
            "model": self.model_name,
            "reference": self.source,
            "steps": N,
            "law_steps": self.law.steps,
            "dt": self.law.dt,
            "substeps": self.substeps,
            "reference_end": self.law.t0 + N * self.law.dt,
            "t_end": float(self.loop.times[-1]),
            "engine": self.loop.engine,
            "engine_note": self.loop.engine_note,
            "offset": dict(self.offset),
            "weights": {
                "Q": _named(names, self.weights.Q),
                "R": _named(self.action_names, self.weights.R),
                "Q_f": _named(names, self.weights.Q_f),
            },
            "start_error": _named(names, e[0]),
            "final_error": _named(names, e[min(N, len(e) - 1)]),
            "end_error": _named(names, e[-1]),
            "max_error": _named(names, np.max(np.abs(e), axis=0)),
            "rms_error": _named(names, np.sqrt(np.mean(e**2, axis=0))),
            "plane": list(self.plane) if self.plane else None,
            "plane_error": None
            if plane is None
            else {
                "start": _number(plane[0]),
                "final": _number(plane[min(N, len(plane) - 1)]),
                "end": _number(plane[-1]),
                "max": _number(np.max(plane)),
            },
            "saturated_share": float(np.mean(np.any(sat, axis=1))) if sat.size else 0.0,
            "saturated_steps": {a: int(sat[:, j].sum()) for j, a in enumerate(self.action_names)},
            "finite": finite,
            "law_time": self.law_time,
            "loop_time": self.loop.wall_time,
            "final": _named(names, self.loop.states[-1]),
            "note": self.note,
        }
        if self.plan is not None:
            out["plan"] = self.plan
        return out

    def csv_text(self) -> str:
        """Header (t, every configuration, every action, then the reference's as `ref.NAME` and each
        configuration's error as `err.NAME`), one row per control step, all digits; the last row's
        actions are those of its step (the last step's, held)."""
        X, U, t = self.loop.states, self.loop.actions, self.loop.times
        e = self.errors()
        law = self.law
        header = [
            "t",
            *self.config_names,
            *self.action_names,
            *(f"ref.{n}" for n in self.config_names),
            *(f"ref.{a}" for a in self.action_names),
            *(f"err.{n}" for n in self.config_names),
        ]
        out = io.StringIO()
        out.write(",".join(header) + "\n")
        K = len(U)
        for k in range(len(X)):
            u = U[min(k, K - 1)] if K else []
            j = min(k, law.steps - 1)
            row = (t[k], *X[k], *u, *law.reference_state(k), *law.u_ref[j], *e[k])
            out.write(",".join(repr(float(v)) for v in row) + "\n")
        return out.getvalue()

    def to_csv(self, target: str | os.PathLike[str]) -> Path:
        """Replace the file at `target` with `csv_text()`, atomically (never through a link)."""
        from .. import outputs

        return outputs.write(target, self.csv_text().encode("utf-8"))

    def plot(self, path: str | os.PathLike[str]) -> Path:
        """Draw the loop against the reference (`tracking_plot`) into a .png or .svg, replaced atomically."""
        from . import tracking_plot

        return tracking_plot.plot_tracking(self, path)


def _named(names: Sequence[str], values) -> dict[str, float | None]:
    return {n: _number(v) for n, v in zip(names, values, strict=True)}


def _number(value) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


def track(
    model,
    reference,
    *,
    params: Mapping[str, float] | Sequence[float] | None = None,
    dt: float | None = None,
    substeps: int | None = None,
    offset: Mapping[str, float] | None = None,
    Q: Mapping[str, float] | None = None,
    R: Mapping[str, float] | None = None,
    Q_f: Mapping[str, float] | None = None,
    t_end: float | None = None,
    settle: float = 0.0,
    engine: str = "auto",
    plane: tuple[str, str] | None = None,
    heading: str | None = None,
) -> TrackResult:
    """The LQR along `reference` for `model` (a checked `dcml.Model`) and its closed loop (see the
    module). `dt` and `substeps`: the control step [s] (default 0.1) and the model's RK4 steps in each
    (default 4), for a reference that is not made yet. `t_end`: the loop's end, at or past the
    reference's; or `settle`: how long it runs on after the reference's end [s]. `plane`/`heading`:
    the configurations the summary's distance and the plot use (default `x`, `y` and `theta` when
    the model has them).
    TrackError (with the argument's name) for anything that cannot be used."""
    from .. import numeric as numerics

    try:
        compiled = numerics.compile(model, params)
    except ValueError as error:
        raise TrackError(str(error), "params") from None
    if isinstance(reference, Reference):
        ref = reference
    else:
        ref = make_reference(compiled, reference, DEFAULT_DT if dt is None else dt, substeps or DEFAULT_SUBSTEPS)
    return track_reference(
        compiled,
        ref,
        offset=offset,
        Q=Q,
        R=R,
        Q_f=Q_f,
        t_end=t_end,
        settle=settle,
        engine=engine,
        plane=plane,
        heading=heading,
    )


def make_reference(compiled, reference, dt: float, substeps: int) -> Reference:
    """A `Reference` from a PlanResult or a mapping (see the module)."""
    _check_grid(dt, substeps)
    try:
        if hasattr(reference, "controls") and hasattr(reference, "path"):
            return from_plan(compiled, reference, dt, substeps)
        if isinstance(reference, Mapping) and "controls" in reference:
            start = _vector(compiled.configurations, reference.get("start"), "reference start", compiled.n)
            controls = [
                (_vector(compiled.actions, values, "a control's actions", compiled.m), float(duration))
                for values, duration in reference["controls"]
            ]
            return from_controls(compiled, start, controls, dt, substeps, str(reference.get("source", "controls")))
    except ReferenceError as error:
        raise TrackError(str(error), "reference") from None
    except (TypeError, ValueError) as error:
        raise TrackError(f"reference: {error}", "reference") from None
    raise TrackError(
        "reference must be a PlanResult, a Reference or a mapping with `start` and `controls`, "
        f"not {type(reference).__name__}",
        "reference",
    )


def _check_grid(dt, substeps) -> None:
    if isinstance(dt, bool) or not isinstance(dt, int | float) or not (math.isfinite(dt) and dt > 0):
        raise TrackError(f"dt must be a number of seconds > 0, not {dt!r}", "dt")
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise TrackError(f"substeps must be a whole number ≥ 1, not {substeps!r}", "substeps")


def _vector(names: tuple[str, ...], values, what: str, size: int) -> list[float]:
    """Values by name (every one of `names`; for a start, the differential ones suffice: the others are
    computed) or in order."""
    if isinstance(values, Mapping):
        unknown = [k for k in values if k not in names]
        if unknown:
            raise ValueError(f"{what} names `{unknown[0]}`, which is not one of {', '.join(names)}")
        return [float(values.get(n, 0.0)) for n in names]
    if values is None:
        raise ValueError(f"{what} is missing")
    out = [float(v) for v in values]
    if len(out) != size:
        raise ValueError(f"{what} needs {size} values ({', '.join(names)}), not {len(out)}")
    return out


def track_reference(
    compiled,
    ref: Reference,
    *,
    offset: Mapping[str, float] | None = None,
    Q: Mapping[str, float] | None = None,
    R: Mapping[str, float] | None = None,
    Q_f: Mapping[str, float] | None = None,
    t_end: float | None = None,
    settle: float = 0.0,
    engine: str = "auto",
    plane: tuple[str, str] | None = None,
    heading: str | None = None,
    plan: dict[str, Any] | None = None,
    note: str | None = None,
) -> TrackResult:
    """`track` for a compiled model (`dcml.numeric.NumericModel`) and a made reference."""
    from .closed_loop import LoopError

    names = compiled.configurations
    algebraic = set(compiled.algebraic)
    x0 = ref.x_ref[0].copy()
    for name, value in (offset or {}).items():
        if name not in names:
            raise TrackError(
                f"offset: `{name}` is not one of the configurations ({', '.join(names)})", f"offset.{name}"
            )
        if names.index(name) in algebraic:
            raise TrackError(f"offset: `{name}` is algebraic, computed from the others", f"offset.{name}")
        x0[names.index(name)] += float(value)
    if not (isinstance(settle, int | float) and not isinstance(settle, bool) and 0 <= settle < math.inf):
        raise TrackError(f"settle must be a number of seconds ≥ 0, not {settle!r}", "settle")
    if t_end is not None and settle:
        raise TrackError("give t_end or settle, not both", "settle")
    if t_end is None and settle:
        t_end = ref.t_end + settle
    if t_end is not None:
        if not (isinstance(t_end, int | float) and not isinstance(t_end, bool) and math.isfinite(t_end)):
            raise TrackError(f"t_end must be a number of seconds, not {t_end!r}", "t_end")
        if t_end < ref.t_end - 1e-9 * ref.dt:
            raise TrackError(
                f"t_end = {t_end:g} s ends before the reference, at {ref.t_end:g} s: give a later one (or none)",
                "t_end",
            )
    began = time.perf_counter()
    try:
        if t_end is not None:
            ref = extend(compiled, ref, t_end)
        w = lqr.weights(compiled, ref, Q, R, Q_f)
        law = lqr.tracking_law(compiled, ref, w)
    except lqr.WeightError as error:
        raise TrackError(str(error), f"{error.table}.{error.name}") from None
    except ReferenceError as error:
        raise TrackError(str(error), "t_end") from None
    except (ValueError, np.linalg.LinAlgError) as error:
        raise TrackError(f"no tracking law along this reference: {error}", "reference") from None
    law_time = time.perf_counter() - began
    try:
        loop = simulate_loop(compiled, law, x0, t_end=t_end, substeps=ref.substeps, engine=engine)
    except LoopError as error:
        raise TrackError(str(error), "engine" if "engine" in str(error) else "t_end") from None
    plane = plane if plane is not None else (("x", "y") if {"x", "y"} <= set(names) else None)
    heading = heading if heading is not None else ("theta" if "theta" in names else None)
    return TrackResult(
        model_name=compiled.model.name,
        config_names=names,
        action_names=compiled.actions,
        law=law,
        loop=loop,
        weights=w,
        source=ref.source,
        reference_steps=ref.own_steps,
        substeps=ref.substeps,
        offset={k: float(v) for k, v in (offset or {}).items()},
        algebraic=tuple(sorted(algebraic)),
        plane=plane,
        heading=heading,
        law_time=law_time,
        plan=plan,
        note=note,
    )
