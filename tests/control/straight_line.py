"""A differential drive driving a straight line, and tracking laws along it made in the tests:
the open loop (zero gains) and an LQR whose constant gain SciPy's `solve_discrete_are` gives for the
line's linearization (time-invariant along a straight line)."""

from __future__ import annotations

from pathlib import Path

import dcml
import numpy as np
from dcml.control.law import TrackingLaw

ROOT = Path(__file__).resolve().parents[2]
MODEL_FILE = ROOT / "examples" / "differential-drive.dcml"
R, L = 0.033, 0.16  # the model's defaults
SPEED = 0.2  # m/s along x
WHEEL = SPEED / R  # rad/s, both wheels


def model():
    return dcml.load(MODEL_FILE).model("DifferentialDrive")


def line_law(
    steps: int = 100, dt: float = 0.1, *, closed: bool = True, q=(10.0, 10.0, 1.0), r=1e-3, engine: str = "numpy"
) -> TrackingLaw:
    """The line from (0, 0) heading 0 at SPEED, `steps` of `dt` (the states the model's RK4 steps
    give, so a nominal run retraces it to the bit); gains from the discrete Riccati equation of its
    linearization (zero with `closed` False)."""
    from dcml.simulation import propagate
    from scipy.linalg import solve_discrete_are

    u = np.full((1, steps, 2), WHEEL)
    x_ref = propagate(model(), np.zeros((1, 3)), u, dt, steps, trajectory=True, engine=engine)[0]
    u_ref = np.full((steps, 2), WHEEL)
    A = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, SPEED * dt], [0.0, 0.0, 1.0]])
    B = dt * np.array([[R / 2, R / 2], [0.0, 0.0], [-R / L, R / L]])
    Q, Rm = np.diag(q), r * np.eye(2)
    S = solve_discrete_are(A, B, Q, Rm)
    K = np.linalg.solve(Rm + B.T @ S @ B, B.T @ S @ A)
    gains = np.broadcast_to(K if closed else np.zeros_like(K), (steps, 2, 3)).copy()
    return TrackingLaw(
        "DifferentialDrive", ("x", "y", "theta"), ("u_l", "u_r"), 0.0, dt, x_ref, u_ref, gains,
        np.array([0.0, 0.0, 2 * np.pi]), np.array([-6.7, -6.7]), np.array([6.7, 6.7]),
    )  # fmt: skip


#: The line's end (2 m along x after 10 s), its goal region, and room around it.
LINE_PLAN = """
[plan]
robot_radius = 0.04
[plan.goal]
x = 2.0
y = 0.0
tolerance = 0.05
[plan.bounds]
x = [-1, 3]
y = [-1, 1]
"""

#: The line as a scenario: a schedule at 0.2 m/s for 10 s, judged by a goal region 5 cm wide at its end
#: ([plan] judges; the reference is the schedule's) and tracked with Q on x and y (1/0.05²); the tests add an
#: [uncertainty] table (±3 % wheel radius, 0.02 rad of heading at the start).
LINE_SCENARIO = (
    """\
[model]
file = "differential-drive.dcml"
[initial]
x = 0
y = 0
theta = 0
[actions]
u_l = 6.0606060606060606
u_r = 6.0606060606060606
[simulation]
t_end = 10
dt = 0.1
"""
    + LINE_PLAN.lstrip("\n")
    + """[track]
reference = "schedule"
Q = { x = 400, y = 400 }  # 1/0.05²: within the goal's 5 cm
"""
)
