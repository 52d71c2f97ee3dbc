"""Models the simulation tests share (written here so the tests do not depend on the examples' values)."""

from __future__ import annotations

from pathlib import Path

import dcml

DIFF_DRIVE = """
BEGIN DifferentialDrive
ACTION : u_l, u_r;
PARAM : L = 0.16, r = 0.033;
CONFIG : x, y, theta periodic;
d(x) = r / 2 * (u_l + u_r) * cos(theta);
d(y) = r / 2 * (u_l + u_r) * sin(theta);
d(theta) = (r / L) * (u_r - u_l);
END;
"""

# A car whose actions and steering angle have limits (the limits' tests).
LIMITED_CAR = """
BEGIN Car
ACTION : v in [-0.8, 0.8], w in [-1, 1];
PARAM : L = 2.5;
CONFIG : x, y, theta periodic, phi in [-0.6, 0.6];
d(x) = v * cos(theta);
d(y) = v * sin(theta);
d(theta) = v * tan(phi) / L;
d(phi) = w;
END;
"""

# A kinematic car (bicycle model): rear axle at (x, y), wheelbase L, steering angle phi as an action.
CAR = """
BEGIN Car
ACTION : v, phi;
PARAM : L = 2.5;
CONFIG : x, y, theta;
d(x) = v * cos(theta);
d(y) = v * sin(theta);
d(theta) = v / L * tan(phi);
END;
"""

# The paper's Listing 4 (kept verbatim in examples/) with parameter defaults and its angles periodic.
BART = (
    (Path(__file__).resolve().parents[2] / "examples" / "listing4-bart.dcml")
    .read_text(encoding="utf-8")
    .replace(
        "PARAM : tt_wheel_half_axis, tt_wheel_radius, tt_steer_offset;",
        "PARAM : tt_wheel_half_axis = 0.2, tt_wheel_radius = 0.1, tt_steer_offset = 0.05;",
    )
    .replace(
        "theta, x_front, y_front, phi_front, x_rear, y_rear, phi_rear;",
        "theta periodic, x_front, y_front, phi_front periodic, x_rear, y_rear, phi_rear periodic;",
    )
)
assert "tt_steer_offset = 0.05" in BART and "phi_rear periodic" in BART

BART_X0 = {"x_front": 0.5, "y_front": 0.0, "phi_front": 0.0, "x_rear": -0.5, "y_rear": 0.0, "phi_rear": 0.0}


EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def simulation_scenarios() -> list[Path]:
    """The example scenarios `dcml simulate` runs: those with a [simulation] table (a planning
    scenario, for `dcml plan`, has none)."""
    import tomllib

    paths = sorted(EXAMPLES.glob("*.toml"))
    return [p for p in paths if "simulation" in tomllib.loads(p.read_text(encoding="utf-8"))]


def model(text: str):
    (m,) = dcml.loads(text).models
    return m


# theta0 = atan2(s, -1): pi for s = 0.0, -pi for s = -0.0 (the drive turns one way or the other)
SIGNED = """
BEGIN Signed
ACTION : v;
PARAM : s = 0.0;
VAR : theta0;
CONFIG : x, y;
theta0 = atan2(s, -1);
d(x) = v * cos(theta0 / 2 + 0.1);
d(y) = v * sin(theta0 / 2 + 0.1);
END;
"""
