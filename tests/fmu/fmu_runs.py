"""Running the example scenarios on an FMU through FMPy's own classes and solver, and with `dcml simulate`,
for the comparisons of test_simulate.py. The actions are set as the FMU's inputs: in Model Exchange at
every evaluation of f (CVode's right-hand side sets the time, then the inputs of the scenario's segment at
that time: a schedule or an expression of t), each switch of the schedule restarting CVode; in
Co-Simulation once per communication step, held over it (the reference is then `dcml simulate` with those
held values as a schedule)."""

from __future__ import annotations

import functools
import itertools
import math
import tomllib
from pathlib import Path

import numpy as np
from dcml import scenario as scenarios
from dcml.jobs import scenario_model
from dcml.simulation import simulate
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Model, FMU2Slave, defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.fmi3 import FMU3Model, FMU3Slave
from fmpy.sundials import CVodeSolver

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
#: Tolerances: the reference (`dcml simulate`, Dormand–Prince 5(4)) and Co-Simulation's Dormand–Prince
#: run at rtol 1e-12, atol 1e-14; CVode (BDF) at rtol 1e-12 (FMPy's absolute tolerance: rtol × nominal 1).
RTOL, ATOL = 1e-12, 1e-14


def simulation_scenarios() -> list[str]:
    """The example scenarios that simulate (a [simulation] t_end) a model that has every parameter's value."""
    out = []
    for path in sorted(EXAMPLES.glob("*.toml")):
        if "sweep" in tomllib.loads(path.read_text(encoding="utf-8")):
            continue  # a sweep file (dcml sweep), not a scenario
        scenario = scenarios.read(path)
        if scenario.t_end is None:
            continue
        model, _ = bound(path.name)
        if all(v is not None for v in model.param_defaults):
            out.append(path.name)
    return out


@functools.cache
def bound(name: str):
    scenario = scenarios.read(EXAMPLES / name)
    model, _ = scenario_model.load(scenario, lambda p: Path(p).read_bytes())
    return model, scenarios.bind_simulation(scenario, model)


def grid(setup) -> tuple[float, np.ndarray]:
    """The output step and times, as `dcml simulate` gives them: every step from 0, and t_end."""
    dt = setup.dt or setup.t_end / 200
    times = dt * np.arange(math.floor(setup.t_end / dt + 1e-9) + 1)
    if setup.t_end - times[-1] > 1e-9 * dt:
        times = np.append(times, setup.t_end)
    return dt, times


def actions_at(model, setup, segment: int, t: float) -> list[float]:
    p = [setup.params[q.name] for q in model.params]
    return setup.actions.values(segment, t, [0.0] * len(model.configs), p, lambda y, u: y)


def columns(model) -> list[tuple[str, str, bool]]:
    """(FMU variable, dcml column, periodic) of every configuration as `dcml simulate` reports it."""
    algebraic = {model.configs[i].name for i in _algebraic(model)}
    out = []
    for c in model.configs:
        wrapped = c.periodic and c.name not in algebraic
        out.append((f"{c.name}.wrapped" if wrapped else c.name, c.name, c.periodic))
    return out


def _algebraic(model) -> tuple[int, ...]:
    from dcml.symbolic.stages import lowered

    return lowered(model).algebraic


class _Instance:
    """An FMPy instance of an unpacked FMU, its real getters and setters by name."""

    def __init__(self, folder: Path, fmi: int, kind: str, messages: list[str] | None = None) -> None:
        """`messages`: a list the FMU's logger appends each message to (else FMPy prints them)."""
        self.md = read_model_description(str(folder))
        self.fmi = fmi
        iface = self.md.modelExchange if kind == "me" else self.md.coSimulation
        cls = {(3, "me"): FMU3Model, (2, "me"): FMU2Model, (3, "cs"): FMU3Slave, (2, "cs"): FMU2Slave}[fmi, kind]
        self.fmu = cls(
            guid=self.md.guid, unzipDirectory=str(folder), modelIdentifier=iface.modelIdentifier, instanceName="t"
        )
        if messages is None:
            self.fmu.instantiate()
        elif fmi == 3:
            self.fmu.instantiate(logMessage=lambda env, status, category, text: messages.append(text.decode()))
        else:
            self.logger = fmi2CallbackLoggerTYPE(
                lambda env, name, status, category, text: messages.append(text.decode())
            )
            self.callbacks = fmi2CallbackFunctions()
            self.callbacks.logger = self.logger
            self.callbacks.allocateMemory = defaultCallbacks.allocateMemory
            self.callbacks.freeMemory = defaultCallbacks.freeMemory
            self.fmu.instantiate(callbacks=self.callbacks)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}

    def set(self, values: dict[str, float]) -> None:
        if values:
            refs = [self.vr[n] for n in values]
            (self.fmu.setFloat64 if self.fmi == 3 else self.fmu.setReal)(refs, list(values.values()))

    def get(self, names: list[str]) -> list[float]:
        refs = [self.vr[n] for n in names]
        return list((self.fmu.getFloat64 if self.fmi == 3 else self.fmu.getReal)(refs))

    def initialize(self, tolerance: float | None = None) -> None:
        if self.fmi == 2:
            self.fmu.setupExperiment(tolerance=tolerance, startTime=0.0)
            self.fmu.enterInitializationMode()
        else:
            self.fmu.enterInitializationMode(tolerance=tolerance, startTime=0.0)
        self.fmu.exitInitializationMode()

    def free(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()


class _NoInput:
    def apply(self, *args, **kwargs) -> None:
        pass


def run_me(folder: Path, fmi: int, name: str) -> np.ndarray:
    """The scenario on the FMU's Model Exchange with FMPy's CVode: (times, configurations)."""
    model, setup = bound(name)
    _, times = grid(setup)
    inst = _Instance(folder, fmi, "me")
    actions = [a.name for a in model.actions]
    segment = [0]

    def set_time(t: float) -> None:
        inst.fmu.setTime(t)
        inst.set(dict(zip(actions, actions_at(model, setup, segment[0], t), strict=True)))

    inst.set(setup.params)
    inst.set(setup.x0)
    set_time(0.0)
    inst.initialize()
    if fmi == 2:
        inst.fmu.enterEventMode()
        inst.fmu.newDiscreteStates()
    inst.fmu.enterContinuousTimeMode()
    fmu = inst.fmu
    solver = CVodeSolver(
        nx=len(inst.md.derivatives),
        nz=0,
        get_x=fmu.getContinuousStates,
        set_x=fmu.setContinuousStates,
        get_dx=fmu.getContinuousStateDerivatives if fmi == 3 else fmu.getDerivatives,
        get_z=fmu.getEventIndicators,
        get_nominals=fmu.getNominalsOfContinuousStates,
        set_time=set_time,
        input=_NoInput(),
        startTime=0.0,
        relativeTolerance=RTOL,
        maxNumSteps=10**6,
    )
    names = [c for c, _, _ in columns(model)]
    rows = [inst.get(names)]
    k = 1
    t = 0.0
    for start, end, seg in setup.actions.switches(0.0, setup.t_end):
        segment[0] = seg
        if start > 0.0:
            set_time(start)
            solver.reset(start)
        while k < len(times) and times[k] <= end + 1e-12:
            _, _, t = solver.step(t, times[k])
            set_time(times[k])
            rows.append(inst.get(names))
            k += 1
        if t < end:  # the switch between two outputs: on to it
            _, _, t = solver.step(t, end)
    inst.free()
    return np.array(rows)


def run_cs(folder: Path, fmi: int, name: str, solver: int) -> np.ndarray:
    """The scenario on the FMU's Co-Simulation (cs.solver 1 Dormand–Prince, 2 RK4), one communication
    step per output step, the actions at its start held: (times, configurations)."""
    model, setup = bound(name)
    _, times = grid(setup)
    inst = _Instance(folder, fmi, "cs")
    actions = [a.name for a in model.actions]
    inst.set(setup.params)
    inst.set(setup.x0)
    inst.set({"cs.atol": ATOL})
    (inst.fmu.setInt32 if fmi == 3 else inst.fmu.setInteger)([inst.vr["cs.solver"]], [solver])
    inst.initialize(tolerance=RTOL)
    names = [c for c, _, _ in columns(model)]
    rows = [inst.get(names)]
    for t, t_next in itertools.pairwise(times):
        inst.set(dict(zip(actions, actions_at(model, setup, setup.actions.segment_at(t), t), strict=True)))
        inst.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=t_next - t)
        rows.append(inst.get(names))
    inst.free()
    return np.array(rows)


def reference(name: str, *, held: bool = False, method: str = "RK45") -> np.ndarray:
    """`dcml simulate` of the scenario at the outputs (with `held`, its actions held over each output
    step, as Co-Simulation holds its inputs), every configuration as reported."""
    model, setup = bound(name)
    dt, times = grid(setup)
    actions = setup.actions
    if held:
        names = [a.name for a in model.actions]
        actions = [
            (
                math.inf if k == len(times) - 2 else times[k + 1],
                dict(zip(names, actions_at(model, setup, setup.actions.segment_at(t), t), strict=True)),
            )
            for k, t in enumerate(times[:-1])
        ]
    tr = simulate(
        model,
        setup.x0,
        actions,
        setup.t_end,
        params=setup.params,
        method=method,
        rtol=RTOL,
        atol=ATOL,
        outputs=dt,
        on_limit="ignore",
        engine="native",
    )
    assert np.allclose(tr.t, times, rtol=0, atol=1e-9), "the reference's output times"
    return np.array([tr[c] for _, c, _ in columns(model)]).T


def error(model, got: np.ndarray, want: np.ndarray) -> float:
    """The largest difference over the run, each configuration's relative to its largest magnitude
    (at least 1); a periodic one's modulo its period."""
    worst = 0.0
    for j, (_, _, periodic) in enumerate(columns(model)):
        d = got[:, j] - want[:, j]
        if periodic:
            lo, hi = model.config_bounds[j]
            d = (d + (hi - lo) / 2) % (hi - lo) - (hi - lo) / 2
        scale = max(1.0, float(np.max(np.abs(want[:, j]))))
        worst = max(worst, float(np.max(np.abs(d))) / scale)
    return worst
