"""FMPy simulates every example scenario on the FMUs (FMI 3 and 2) and matches `dcml simulate` to 1e-8,
each configuration relative to its largest magnitude over the run (at least 1), periodic ones modulo their
period (`fmu_runs.error`):

* Model Exchange with FMPy's CVode (BDF, rtol 1e-12) against `dcml simulate` (Dormand–Prince 5(4), rtol
  1e-12, atol 1e-14), the scenario's actions set as inputs at every evaluation of f;
* Co-Simulation with the FMU's Dormand–Prince (cs.solver 1; the importer's tolerance 1e-12, cs.atol 1e-14)
  against `dcml simulate` with the actions held over each communication step (the output step);
* Co-Simulation with the FMU's fixed-step RK4 (cs.solver 2) against `dcml simulate --method RK4` with the
  same held actions: the same step kernel, so far closer than 1e-8 (1e-12 asserted).

And FMPy's own driver, `simulate_fmu`, runs BART's S-curve from its input table (the schedule as steps)."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import simulate_fmu

from .fmu_runs import bound, error, grid, reference, run_cs, run_me, simulation_scenarios

#: One worker builds the FMUs once for every test here (`conftest.builds`) rather than each worker again.
pytestmark = pytest.mark.xdist_group("fmu")

SCENARIOS = simulation_scenarios()


def _key(name: str) -> tuple[str, str]:
    model, _ = bound(name)
    return (bound_file(name), model.name)


def bound_file(name: str) -> str:
    from dcml import scenario as scenarios

    from .fmu_runs import EXAMPLES

    return scenarios.read(EXAMPLES / name).model_file


def test_every_scenario_that_simulates_is_compared():
    assert len(SCENARIOS) >= 10 and "bart-s-curve.toml" in SCENARIOS and "unicycle-slalom.toml" in SCENARIOS


@pytest.mark.slow
@pytest.mark.parametrize("fmi", [3, 2])
@pytest.mark.parametrize("name", SCENARIOS)
def test_model_exchange_with_cvode_matches_dcml_simulate(builds, name, fmi):
    built = builds.get(_key(name), fmi)
    assert error(built.model, run_me(built.folder, fmi, name), reference(name)) <= 1e-8


@pytest.mark.slow
@pytest.mark.parametrize("fmi", [3, 2])
@pytest.mark.parametrize("name", SCENARIOS)
def test_co_simulation_matches_dcml_simulate_with_the_actions_held(builds, name, fmi):
    built = builds.get(_key(name), fmi)
    assert error(built.model, run_cs(built.folder, fmi, name, 1), reference(name, held=True)) <= 1e-8
    rk4 = run_cs(built.folder, fmi, name, 2)
    assert error(built.model, rk4, reference(name, held=True, method="RK4")) <= 1e-12


@pytest.mark.parametrize("fmi", [3, 2])
def test_fmpy_simulate_fmu_runs_bart_from_an_input_table(builds, fmi):
    name = "bart-s-curve.toml"
    model, setup = bound(name)
    built = builds.get(_key(name), fmi)
    dt, times = grid(setup)
    names = [a.name for a in model.actions]
    rows = []
    for seg_start, end, seg in setup.actions.switches(0.0, setup.t_end):
        values = setup.actions.constant_rows[seg]
        rows += [(seg_start, *values), (end, *values)]
    table = np.array(rows, dtype=[("time", float)] + [(n, float) for n in names])
    want_me, want_cs = reference(name), reference(name, held=True)
    columns = ["x_front", "y_front", "phi_front.wrapped", "x", "y", "theta"]
    order = [c.name for c in model.configs]
    picked = [order.index(c.removesuffix(".wrapped")) for c in columns]
    for kind, tolerance, want in (("ModelExchange", 1e-12, want_me), ("CoSimulation", 1e-12, want_cs)):
        result = simulate_fmu(
            str(built.path),
            fmi_type=kind,
            start_values=setup.x0,
            input=table,
            stop_time=setup.t_end,
            output_interval=dt,
            relative_tolerance=tolerance,
            output=columns,
            record_events=False,
        )
        assert np.allclose(result["time"], times, atol=1e-9)
        got = np.array([result[c] for c in columns]).T
        d = got - want[:, picked]
        d[:, [2, 5]] = (d[:, [2, 5]] + np.pi) % (2 * np.pi) - np.pi  # the headings, modulo 2 pi
        assert np.max(np.abs(d)) <= 1e-8, kind
