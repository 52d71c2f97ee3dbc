"""Warm `simulate` calls and warm-cache cold starts (issue 24 items 2 and 3; figures in bench/README.md,
"Simulation"), each a ratio measured in this run.

    python bench/bench_warm.py           # every row
    python bench/bench_warm.py --quick   # fewer repetitions

Rows, BART (`examples/bart.dcml`, its defaults) for 10 s at rtol 1e-8, atol 1e-10, 101 outputs, native engine:
0. the warm call's ladder on BART and on the differential drive, each rung's thread processor time per
   call (the best of several rounds) and its ratio to numbalsoda's DOP853 on the same model in this run
   (`sim_peers.numbalsoda_row`; skipped without numbalsoda): the C call alone (`dcml_run` through ctypes,
   its buffer made once), `native.run` (the general path's run of the C call), `prepare(...).simulate(x0)`
   and `simulate(...)`;
1. per-call processor time (`time.process_time` over many calls) of a warm `simulate` given actions as a
   mapping, as a schedule (a list), as a parsed `Actions` object, and through `prepare(...)(x0)`, each
   against the C integration alone (`Trajectory.wall_time`, the floor Python cannot go below);
2. a whole `dcml simulate --scenario examples/bart-s-curve.toml` process with the disk cache warm vs
   `python -c "import numpy, scipy.integrate"` (the child's processor time, user + system, best of
   several: wall time moves with the host's load), and whether SymPy was imported.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "server"))
sys.path.insert(0, str(ROOT / "bench"))  # sim_peers

import dcml  # noqa: E402
from dcml.simulation import Actions, simulate  # noqa: E402

X0 = {"x_front": 0.25, "y_front": 0.0, "phi_front": 0.0, "x_rear": -0.25, "y_rear": 0.0, "phi_rear": 0.0}
U = {"left_f_s": 4.0, "right_f_s": 6.0, "left_r_s": 5.0, "right_r_s": 5.0}
SCHEDULE = [(3.0, U), (6.0, {**U, "left_f_s": 6.0, "right_f_s": 4.0}), (float("inf"), U)]
KW = {"rtol": 1e-8, "atol": 1e-10, "outputs": [k * 0.1 for k in range(101)], "engine": "native"}


def per_call(fn, calls: int, repeat: int) -> float:
    """The least processor time per call over `repeat` rounds of `calls` calls."""
    best = float("inf")
    for _ in range(repeat):
        start = time.process_time()
        for _ in range(calls):
            fn()
        best = min(best, (time.process_time() - start) / calls)
    return best


def warm_rows(calls: int, repeat: int) -> None:
    bart = dcml.load(ROOT / "examples" / "bart.dcml").model("Bart")
    parsed = Actions.parse(bart, U)
    rows = {
        "mapping": lambda: simulate(bart, X0, U, 10.0, **KW),
        "schedule": lambda: simulate(bart, X0, SCHEDULE, 10.0, **KW),
        "Actions": lambda: simulate(bart, X0, parsed, 10.0, **KW),
    }
    prepare = getattr(__import__("dcml.simulation", fromlist=["prepare"]), "prepare", None)
    if prepare is not None:
        problem = prepare(bart, U, 10.0, **KW)
        rows["prepare(...)(x0)"] = lambda: problem(X0)
    for fn in rows.values():  # warm every cache (and the processor's) first
        for _ in range(200):
            fn()
    floor = min(simulate(bart, X0, U, 10.0, **KW).wall_time for _ in range(200))
    for name, fn in rows.items():
        cpu = per_call(fn, calls, repeat)
        print(f"warm simulate, actions as {name:18s} {cpu * 1e6:7.1f} µs/call  {cpu / floor:5.2f}× the C call")
    print(f"the C call alone (Trajectory.wall_time)   {floor * 1e6:7.1f} µs")


DRIVE_X0, DRIVE_U = {"x": 0.0, "y": 0.0, "theta": 0.0}, {"u_l": 2.0, "u_r": 3.0}


def c_call(run):
    """The warm path's C call for the prepared `run` from its start, with a buffer made once (`warm.layout`)."""
    import ctypes

    from dcml.simulation import warm

    entry, sim, _, first, flags = warm.layout(run)
    room = run.call.buffer[0]
    values = (ctypes.c_double * (first + room))()
    return entry, sim, values, flags, room


def ladder_rows(number: int, repeat: int) -> None:
    """The warm call's rungs on BART and the drive beside numbalsoda's DOP853 (bench/sim_peers.py)."""
    import sim_peers as peers
    from dcml.numeric import compile as compile_model
    from dcml.simulation import native, prepare

    cases = [
        ("BART", "bart.dcml", X0, U),
        ("differential drive", "differential-drive.dcml", DRIVE_X0, DRIVE_U),
    ]
    table = []
    for name, file, x0, u in cases:
        m = dcml.load(ROOT / "examples" / file).models[0]
        run = prepare(m, u, 10.0, **KW)
        problem = run.problem.at(x0)
        entry, sim, values, flags, room = c_call(run)
        z = [x0[n] for n in run.problem.cache.differential_names]

        def alone(entry=entry, sim=sim, values=values, head=(flags, room, *z)):
            values[: len(head)] = head
            return entry(sim, values)

        rungs = {
            "the C call alone (dcml_run, its buffer made once)": alone,
            "native.run (the general path's run)": lambda problem=problem, call=run.call: native.run(problem, call),
            "prepare(...).simulate(x0)": lambda run=run, x0=x0: run.simulate(x0),
            "simulate(...)": lambda m=m, x0=x0, u=u: simulate(m, x0, u, 10.0, **KW),
        }
        for fn in rungs.values():
            for _ in range(200):
                fn()
        case = peers.Case(name, ROOT / "examples" / file, m, x0, u, None)
        params = list(compile_model(m, None).params)
        start = simulate(m, x0, u, 10.0, **KW).y[0]
        diff = list(run.problem.cache.differential)
        args = (case, params, [u[a.name] for a in m.actions], start[diff], repeat)
        before = peers.numbalsoda_row(*args)
        timed = dict.fromkeys(rungs, float("inf"))
        for _ in range(repeat):  # the rungs' rounds interleaved: a change of the host's load meets them all
            for rung, fn in rungs.items():
                timed[rung] = min(timed[rung], peers.best(fn, 1, number)[0])
        after = peers.numbalsoda_row(*args)  # before and after the rungs: the better of the two
        found = before if isinstance(before, str) else min(before, after, key=lambda row: row[0])
        table.append((name, timed, found))
    print(
        f"the warm call's ladder, 10 s, 101 outputs, rtol 1e-8 (thread CPU per call, best of {repeat} × {number},"
        " the rungs' rounds interleaved; numbalsoda the better of a run before and one after them):"
    )
    print("  | rung | " + " | ".join(f"{name} µs | / numbalsoda" for name, _, _ in table) + " |")
    for rung in table[0][1]:
        cells = []
        for _, timed, found in table:
            ratio = "—" if isinstance(found, str) else f"{timed[rung] / found[0]:.2f}×"
            cells.append(f"{timed[rung] * 1e6:.1f} | {ratio}")
        print(f"  | {rung} | " + " | ".join(cells) + " |")
    cells = []
    for _, _, found in table:
        cells.append(f"skipped ({found})" if isinstance(found, str) else f"{found[0] * 1e6:.1f} ({found[1]} f) | 1.00×")
    print("  | numbalsoda DOP853 (numba cfunc) | " + " | ".join(cells) + " |")


WRAPPER = """
import sys
from dcml.cli.main import main
try:
    main(sys.argv[1:])
except SystemExit:
    pass
print("SYMPY" if "sympy" in sys.modules else "NO-SYMPY", file=sys.stderr)
"""


def whole(argv: list[str], env: dict[str, str]) -> tuple[float, str]:
    """The processor time (user + system) of one child process, and the last line of its stderr."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    done = subprocess.run(argv, capture_output=True, text=True, env=env, cwd=ROOT, check=False)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, done.stderr.strip().splitlines()[-1] if done.stderr.strip() else ""


def cold_rows(repeat: int) -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT / "server")}
    cli = [sys.executable, "-c", WRAPPER, "simulate", "--scenario", "examples/bart-s-curve.toml"]
    whole(cli, env)  # fill the caches
    runs = [whole(cli, env) for _ in range(repeat)]
    base = min(whole([sys.executable, "-c", "import numpy, scipy.integrate"], env)[0] for _ in range(repeat))
    best = min(t for t, _ in runs)
    print(
        f"warm-cache `dcml simulate` of BART, whole process {best * 1e3:6.0f} ms CPU vs import numpy,"
        f" scipy.integrate {base * 1e3:4.0f} ms: {best / base:4.2f}×; {runs[-1][1]}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} at the start")
    ladder_rows(200 if args.quick else 1000, 3 if args.quick else 7)
    warm_rows(500 if args.quick else 2000, 3 if args.quick else 5)
    cold_rows(3 if args.quick else 7)
    print(f"load average {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} at the end")


if __name__ == "__main__":
    main()
