"""What a tracking run is asked (a scenario's `[track]` table, read by `dcml.scenario.track_table`):
plain data and the accepted values, importing nothing (the scenario reader takes them without NumPy)."""

from __future__ import annotations

from dataclasses import dataclass, field

#: Where the reference comes from: the scenario's [plan] (planned, optimized when it asks) or its
#: [actions] schedule (simulated).
SOURCES = ("plan", "schedule")
#: Who runs the closed loop: the law in C around the model's generated C, NumPy, or C when it works.
LOOP_ENGINES = ("auto", "native", "numpy")
#: A control step's range [s], and the model's RK4 substeps per control step at most.
DT_RANGE = (1e-6, 1e3)
MAX_SUBSTEPS = 1000
#: Offsets and weights lie within ±MAX_VALUE (squared in the Riccati pass, they stay far from overflow).
MAX_VALUE = 1e9
#: The substeps of each control step unless the table says: a plan's propagation takes 4 RK4 steps
#: per step (`dcml plan`), so that its path is re-simulated in the same arithmetic.
DEFAULT_SUBSTEPS = 4
#: The control step of a schedule's reference without [simulation] dt [s].
DEFAULT_DT = 0.1


@dataclass(frozen=True)
class TrackRequest:
    """`reference`: a SOURCES word, None: "plan" when the scenario has a [plan] table, else "schedule".
    `dt`: the control step, None: the plan's step (a schedule: [simulation] dt, else DEFAULT_DT).
    `t_end`: the closed loop's end, None: the reference's end plus `settle` [s] (the time the loop
    runs on after it, its reference at rest; a plan's length is known only once planned).
    `offset`: added to the reference's start (differential configurations, by name). `Q`, `R`,
    `Q_f`: diagonal weights by name over Bryson's defaults (`dcml.control.lqr`)."""

    reference: str | None = None
    dt: float | None = None
    substeps: int = DEFAULT_SUBSTEPS
    t_end: float | None = None
    settle: float = 0.0
    engine: str = "auto"
    offset: dict[str, float] = field(default_factory=dict)
    Q: dict[str, float] = field(default_factory=dict)
    R: dict[str, float] = field(default_factory=dict)
    Q_f: dict[str, float] = field(default_factory=dict)
