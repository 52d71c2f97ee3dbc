"""A `TrackingLaw` as the plain numbers code generation prints (`dcml.codegen.law_table.LawTable`:
`dcml generate --with tracking`), and the law's step at a time, as every generated target takes it."""

from __future__ import annotations

from ..codegen.law_table import LawTable, step_at
from .law import TrackingLaw


def table(law: TrackingLaw, source: str = "a reference") -> LawTable:
    """The law's arrays as flat tuples of floats (row-major)."""

    def flat(array) -> tuple[float, ...]:
        return tuple(float(v) for v in array.ravel())

    return LawTable(
        model_name=law.model_name,
        config_names=tuple(law.config_names),
        action_names=tuple(law.action_names),
        t0=float(law.t0),
        dt=float(law.dt),
        x_ref=flat(law.x_ref),
        u_ref=flat(law.u_ref),
        gains=flat(law.gains),
        periods=flat(law.periods),
        u_low=flat(law.u_low),
        u_high=flat(law.u_high),
        source=source,
    )


def actions_at(law: TrackingLaw, t: float, x):
    """The law's actions at time t (at the step `codegen.law_table.step_at` gives, as the generated code)."""
    return law.actions(step_at(law.t0, law.dt, law.steps, t), x)
