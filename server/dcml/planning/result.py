"""A plan as plain data: what the planner found, the path with every configuration, the controls,
and the independent check. `to_csv`, `summary` (for JSON) and `plot`."""

from __future__ import annotations

import io
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .independent_check import Check


@dataclass(frozen=True)
class Phase:
    """One step of the anytime pipeline: "planner" (the sampling-based planner's first solution),
    "shortcut" or "optimize"; the cost of the best plan after it, whether that plan passed the
    independent check, the time it took [s], and a note when it was skipped, failed or gained nothing."""

    name: str
    cost: float  # inf: no plan (yet)
    verified: bool
    time: float
    note: str | None = None

    def summary(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "cost": self.cost if math.isfinite(self.cost) else None,
            "verified": self.verified,
            "time": self.time,
            "note": self.note,
        }


@dataclass
class PlanResult:
    """`solved`: the independent check passed on an exact solution of OMPL's, or on the optimizer's
    plan from a near miss of the planner (`solved_by` says which; an approximate or unchecked path is
    never reported as solved). `path` holds every configuration (algebraic ones
    computed) at each of the plan's propagation steps, `times` their times; `controls` the action
    values with their durations [s] (a planner's last whole numbers of `step`; an optimized plan's
    any duration, its steps then shorter than `step`). `cost` is the plan's under `objective`;
    `phases` say what each phase of the pipeline gave, `phase` names the one reported. `stopped`:
    the caller stopped the planner before its time limit (the best path found so far is kept)."""

    model_name: str
    planner: str
    status: str  # OMPL's word: "Exact solution", "Approximate solution", "Timeout", …
    exact: bool
    check: Check
    time: float  # spent solving [s]
    propagations: int
    tree_size: int
    path_length: float  # in the plane, along the path's steps (nan without a plane)
    goal_distance: float  # of the planner's last state
    engine: str  # the propagator: "native" or "python"
    seed: int | None  # the seed OMPL took (None: not seeded, and the plan cannot be repeated)
    stopped: bool
    config_names: tuple[str, ...]
    action_names: tuple[str, ...]
    times: list[float]
    path: list[list[float]]
    controls: list[tuple[dict[str, float], float]]
    #: what the plot draws besides the path: the problem and the tree's edges in the plane
    drawing: dict[str, Any] = field(default_factory=dict, repr=False)
    note: str | None = None  # e.g. why the seed was not used
    #: the plan's cost under `objective` (term → weight, `dcml.planning.cost`; nan when a term is
    #: undefined, e.g. a length without a plane)
    cost: float = math.nan
    objective: dict[str, float] = field(default_factory=lambda: {"time": 1.0})
    phases: list[Phase] = field(default_factory=list)
    phase: str = "planner"  # the phase whose plan this is (the best verified one)
    #: the phase whose plan first reached the goal and passed the check: "planner" (OMPL's exact
    #: solution), "optimize" (a near miss of the planner the optimizer closed); None: not solved
    solved_by: str | None = None

    @property
    def solved(self) -> bool:
        return self.check.passed and (self.exact or self.solved_by is not None)

    def __getitem__(self, name: str) -> list[float]:
        """A column of the path by name: `t` or a configuration."""
        if name == "t":
            return list(self.times)
        return [row[self.config_names.index(name)] for row in self.path]

    def actions_at(self, k: int) -> list[float]:
        """The actions applied from the path's k-th step on (the last control's at the end)."""
        step_end = 0.0
        for values, duration in self.controls:
            step_end += duration
            if self.times[k] < step_end - 1e-9:
                return [values[a] for a in self.action_names]
        return [self.controls[-1][0][a] for a in self.action_names] if self.controls else []

    def cost_label(self) -> str:
        """ ", time 8.23 s (optimize)": the cost and the phase that gave the plan, for a title ("" without a cost)."""
        if math.isnan(self.cost):
            return ""
        terms = [t for t, w in self.objective.items() if w]
        if len(terms) == 1 and self.objective[terms[0]] == 1:
            name = terms[0] + (f" {self.cost:.4g} s" if terms[0] == "time" else f" {self.cost:.4g}")
        else:
            name = f"cost {self.cost:.4g}"
        return f", {name} ({self.phase})"

    def csv_text(self) -> str:
        """Header (t, every configuration, every action) and one row per step, all digits."""
        out = io.StringIO()
        out.write(",".join(("t", *self.config_names, *self.action_names)) + "\n")
        for k, (t, row) in enumerate(zip(self.times, self.path, strict=True)):
            actions = self.actions_at(k) or [math.nan] * len(self.action_names)
            out.write(",".join(repr(float(v)) for v in (t, *row, *actions)) + "\n")
        return out.getvalue()

    def to_csv(self, target: str | os.PathLike[str] | io.TextIOBase) -> None:
        """Write `csv_text()` to a stream, or replace the file at a path atomically."""
        if isinstance(target, str | os.PathLike):
            from ..simulation.trajectory_plot import save

            save(target, self.csv_text().encode("utf-8"))
        else:
            target.write(self.csv_text())

    def summary(self) -> dict[str, Any]:
        """Plain data for JSON: the planner's figures, the check, the controls."""
        return {
            "model": self.model_name,
            "planner": self.planner,
            "solved": self.solved,
            "exact": self.exact,
            "status": self.status,
            "stopped": self.stopped,
            "time": self.time,
            "propagations": self.propagations,
            "tree_size": self.tree_size,
            "path_length": None if math.isnan(self.path_length) else self.path_length,
            "duration": self.times[-1] if self.times else 0.0,
            "goal_distance": self.goal_distance,
            "engine": self.engine,
            "seed": self.seed,
            "note": self.note,
            "steps": max(0, len(self.path) - 1),
            "controls": [{"duration": d, **values} for values, d in self.controls],
            "check": self.check.summary(),
            "cost": None if math.isnan(self.cost) else self.cost,
            "objective": dict(self.objective),
            "phase": self.phase,
            "solved_by": self.solved_by if self.solved else None,
            "phases": [p.summary() for p in self.phases],
        }

    def plot(self, path: str | os.PathLike[str], *, footprints: int | None = None) -> Path:
        """Draw the plan (see `dcml.planning.plan_plot`) into a .png or .svg, replaced atomically."""
        from . import plan_plot

        return plan_plot.plot_plan(self, path, footprints=footprints)
