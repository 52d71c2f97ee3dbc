"""The fixed-step results recorded from the code before the step kernels were shared (issue 21, step 2):
`propagate` (native and NumPy, RK4 and Euler, held and per-step actions), `simulate` with RK4 (native and
NumPy, actions that depend on t and the state), and the planner's propagator (native and Python) give the
same bits as then. `step_record.json` holds the SHA-256 of each result's bytes, written by
`python tests/simulation/test_step_record.py` from the old code; the relations that held bit for bit then
(the native and NumPy batch paths equal, and simulate's two RK4 engines) are asserted as well."""

from __future__ import annotations

import hashlib
import json
import random
import sys
from pathlib import Path

import numpy as np
import pytest
from dcml.simulation import native, propagate, simulate

if __package__:
    from .models import BART, BART_X0, CAR, DIFF_DRIVE, model
else:  # run as a script to write the record
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from simulation.models import BART, BART_X0, CAR, DIFF_DRIVE, model

RECORD = Path(__file__).with_name("step_record.json")
HAS_CC = native.unavailable() is None


def _digest(values) -> str:
    return hashlib.sha256(np.ascontiguousarray(values, dtype=float).tobytes()).hexdigest()


def _propagations() -> dict[str, np.ndarray]:
    out = {}
    rng = np.random.default_rng(5)
    cases = {"bart": (BART, 9, 4), "drive": (DIFF_DRIVE, 3, 2), "car": (CAR, 3, 2)}
    for name, (text, n, m) in cases.items():
        X0 = rng.normal(size=(8, n))
        if name == "bart":
            X0[:, 3] += 1.0
        U = rng.uniform(-5, 5, size=(8, m))
        per_step = rng.uniform(-5, 5, size=(8, 25, m))
        for method in ("rk4", "euler"):
            for engine in ("numpy", "native"):
                for kind, actions in (("held", U), ("per-step", per_step)):
                    out[f"propagate {name} {method} {engine} {kind}"] = propagate(
                        model(text), X0, actions, 0.02, 25, method=method, engine=engine, trajectory=True
                    )
    return out


def _simulations() -> dict[str, np.ndarray]:
    out = {}
    bart = {"left_f_s": 1.0, "right_f_s": 3.0, "left_r_s": "2 + sin(t)", "right_r_s": "2 + 0.1 * x_front"}
    cases = {
        "bart": (BART, BART_X0, [(1.3, bart), (float("inf"), {**bart, "left_f_s": -1.0})], 3.0),
        "car": (CAR, [0.0, 0.0, 0.3], {"v": "1 + 0.5 * sin(2 * t)", "phi": "0.2 * cos(theta)"}, 4.0),
    }
    for name, (text, x0, actions, t_end) in cases.items():
        for engine in ("scipy", "native"):  # RK4 without the native engine: NumPy's fixed steps
            tr = simulate(model(text), x0, actions, t_end, method="RK4", outputs=0.05, engine=engine)
            out[f"simulate {name} RK4 {engine}"] = np.concatenate([tr.t[:, None], tr.y, tr.u], axis=1)
    return out


def _planner() -> dict[str, np.ndarray]:
    from dcml.jobs.plan import load
    from dcml.planning.propagator import StatePropagator
    from dcml.scenario.plan_binding import bind_plan

    root = Path(__file__).resolve().parents[2] / "examples"
    s, m = load(root / "bart-plan.toml")
    problem = bind_plan(s, m)
    out = {}
    for engine in ("native", "python"):
        stepper = StatePropagator(problem, engine)
        rng = random.Random(7)
        rows = []
        for _ in range(20):
            z = [rng.uniform(-2, 2) for _ in problem.differential]
            u = [rng.uniform(-10, 10) for _ in problem.action_names]
            rows.append(stepper.step(z, u, 0.1) + list(stepper.full(z)))
        out[f"planner bart {engine}"] = np.array(rows)
    return out


def _everything() -> dict[str, np.ndarray]:
    return {**_propagations(), **_simulations(), **_planner()}


@pytest.fixture(scope="module")
def results() -> dict[str, np.ndarray]:
    if not HAS_CC:
        pytest.skip("no working C compiler")
    pytest.importorskip("ompl")
    return _everything()


def test_every_fixed_step_result_has_the_bits_recorded_from_the_old_code(results):
    recorded = json.loads(RECORD.read_text(encoding="utf-8"))
    assert sorted(recorded) == sorted(results)
    changed = [name for name, values in results.items() if _digest(values) != recorded[name]]
    assert not changed, changed


def test_native_and_numpy_batches_are_equal_bit_for_bit(results):
    for name, values in results.items():
        if name.startswith("propagate") and " native " in name:
            np.testing.assert_array_equal(values, results[name.replace(" native ", " numpy ")], err_msg=name)


def test_simulate_rk4_gives_the_same_bits_on_both_engines(results):
    for name in ("bart", "car"):
        np.testing.assert_array_equal(results[f"simulate {name} RK4 native"], results[f"simulate {name} RK4 scipy"])


def test_the_planner_propagators_are_equal_bit_for_bit(results):
    np.testing.assert_array_equal(results["planner bart native"], results["planner bart python"])


if __name__ == "__main__":
    found = _everything()
    RECORD.write_text(json.dumps({k: _digest(v) for k, v in sorted(found.items())}, indent=1) + "\n", encoding="utf-8")
    print(f"{len(found)} results recorded in {RECORD}")
