"""The C++ engine: the whole plan in C++ against the system's OMPL (`libompl-dev`), for `[plan] engine =
"cpp"` (and "auto" where it works).

One fixed C++ source (`cpp_engine.cpp`, package data) serves every model and scenario: it is built once
by the C++ compiler (`$CXX`, else `c++` or `g++` on PATH) with OMPL's headers and `-lompl`, and kept in the
user's private cache of native libraries (`simulation.native_build`: ownership checks, pruning), named by
the hash of its source and command line. What varies is data (`Problem`, filled here from a
`PlanningProblem`) and the native engine's step: the checker's `dcml_plan_t` rules, `dcml_plan_step` and
`dcml_plan_valid` of `validity.c` and the model library's `dcml_propagate`, passed by address from the
`StatePropagator` of the native engine — so each propagation is the Python engine's native one, the
model's own library is the one `simulate` builds, and the same independent check applies unchanged.
Its tree, path and controls come back as plain numbers in a `solve.Solution`.
"""

from __future__ import annotations

import ctypes
import functools
import glob
import math
import os
import shlex
import shutil
import threading
import time
from collections.abc import Callable
from importlib import resources
from types import ModuleType
from typing import TYPE_CHECKING

from .plan_errors import PlanError
from .planners import CPP_ONLY, PLANNERS

if TYPE_CHECKING:
    from ..simulation.native_build import Library
    from .planning_problem import PlanningProblem
    from .propagator import StatePropagator
    from .solve import Solution

#: The planners' codes in cpp_engine.cpp.
CODES = {name: k for k, name in enumerate(PLANNERS)}
#: Syclop's grid over the workspace: cells per side. Measured on the planning benchmark's bug traps
#: (7 x 5 m, a 0.5 m robot; bench/README.md, "Syclop"): 8 solved 0 of 11, 16 12 of 15, 32 14 of 15, 48 14 of 15.
SYCLOP_GRID = 32
#: States Syclop samples to estimate its regions' free volume, once per plan: OMPL's default 100,000 cost
#: 0.4 s of processor per plan there (validity checks); 10,000 solved as many.
SYCLOP_FREE_SAMPLES = 10_000
#: The C++ standard and OMPL's library; OMPL 1.5's headers need Eigen's.
STANDARD = "-std=c++17"
LIBS = ("-lompl", "-lm")
#: Seconds between two polls of the cancel flag and the progress (on a thread of OMPL's).
POLL_PERIOD = 0.05
#: Where OMPL's and Eigen's headers are looked for (the first prefix holding them).
PREFIXES = ("/usr/include", "/usr/local/include", "/opt/homebrew/include")


@functools.cache
def fixed_source() -> str:
    """The engine's fixed C++ (package data)."""
    return resources.files(__package__).joinpath("cpp_engine.cpp").read_text(encoding="utf-8")


def compiler() -> list[str] | None:
    """The C++ compiler's command line: `$CXX` (split like a shell's), else `c++` or `g++` on PATH."""
    wanted = os.environ.get("CXX", "")
    for command in [shlex.split(wanted)] if wanted else [["c++"], ["g++"]]:
        if command and shutil.which(command[0]) is not None:
            return command
    return None


def include_flags() -> list[str] | None:
    """-I flags of OMPL's and Eigen's headers, or None when OMPL's are not found."""
    for prefix in PREFIXES:
        found = sorted(glob.glob(os.path.join(prefix, "ompl-*", "ompl", "control", "SimpleSetup.h")))
        if found:
            ompl_dir = os.path.dirname(os.path.dirname(os.path.dirname(found[-1])))
            flags = [f"-I{ompl_dir}"]
            eigen = os.path.join(prefix, "eigen3")
            return flags + ([f"-I{eigen}"] if os.path.isdir(eigen) else [])
    return None


_BUILT: dict[tuple[str, str, str], Library | str] = {}
_LOCK = threading.Lock()


def library() -> Library:
    """The engine's library, built (once per machine: cached) or loaded; PlanError saying why not."""
    from ..simulation import native_build

    key = (os.environ.get("CXX", ""), os.environ.get("CC", ""), os.environ.get("PATH", ""))
    with _LOCK:
        if key not in _BUILT:
            _BUILT[key] = _build(native_build)
    found = _BUILT[key]
    if isinstance(found, str):
        raise PlanError(f"the cpp engine is unavailable: {found}")
    return found


def _build(native_build: ModuleType) -> Library | str:
    command = compiler()
    if command is None:
        wanted = os.environ.get("CXX") or "c++"
        return f"no C++ compiler: `{wanted}` is not on PATH (set CXX to a C++ compiler)"
    flags = include_flags()
    if flags is None:
        return "OMPL's C++ headers are not installed (install libompl-dev)"
    why = native_build.unavailable()  # the native checker and the model's library need the C compiler
    if why is not None:
        return why
    full = [*command, STANDARD, *flags]
    sources = {"dcml_cpp_engine.cpp": fixed_source()}
    key = native_build.source_key([*full, *LIBS], sources)
    try:
        lib = native_build.load(full, sources, key, 0, 0, declare=_declare, libs=LIBS)
    except native_build.BuildError as error:
        return str(error)
    if lib.handle.dcml_cpp_problem_size() != ctypes.sizeof(Problem):
        return f"dcml_cpp_problem_t has {lib.handle.dcml_cpp_problem_size()} bytes, Problem {ctypes.sizeof(Problem)}"
    return lib


def unavailable() -> str | None:
    """None when the cpp engine works here, else why not (one line; built and cached once)."""
    try:
        library()
    except PlanError as error:
        return error.message
    return None


def choose(engine: str) -> tuple[bool, str | None]:
    """Whether `engine` (one of PLAN_ENGINES) plans in C++ — "cpp" (PlanError when it cannot), "auto"
    when it works here — and, when "auto" cannot, why (a note for the result)."""
    if engine == "cpp":
        library()
        return True, None
    if engine != "auto":
        return False, None
    why = unavailable()
    return why is None, None if why is None else f"engine auto: {why}; planned with OMPL's Python wheel"


POLL = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_long)
_I32, _I64, _D, _V = ctypes.c_int32, ctypes.c_int64, ctypes.c_double, ctypes.c_void_p


class Problem(ctypes.Structure):
    """`dcml_cpp_problem_t` (see cpp_engine.cpp)."""

    _fields_ = [
        ("rules", _V), ("step", _V), ("valid", _V), ("propagate", _V), ("p", _V),
        ("nx", _I32), ("nd", _I32), ("m", _I32), ("method", _I32), ("diff", _V),
        ("low", _V), ("high", _V), ("periodic", _V), ("weight", _V), ("ulow", _V), ("uhigh", _V), ("start", _V),
        ("ngoal", _I32), ("goal_index", _V), ("goal_position", _V), ("goal_value", _V), ("goal_period", _V),
        ("goal_tolerance", _V), ("tolerance", _D), ("heading_tolerance", _D),
        ("proj_x", _I32), ("proj_y", _I32), ("cell_x", _D), ("cell_y", _D),
        ("step_size", _D), ("min_steps", _I32), ("max_steps", _I32), ("substeps", _I32), ("margin", _D),
        ("planner", _I32), ("goal_bias", _D), ("time_limit", _D), ("seed", _I64), ("timed", _I32),
        ("grid", _I32), ("plane_x", _I32), ("plane_y", _I32),
        ("area_x0", _D), ("area_y0", _D), ("area_x1", _D), ("area_y1", _D), ("free_samples", _I32),
        ("poll", POLL), ("poll_period", _D),
    ]  # fmt: skip


def _declare(handle: ctypes.CDLL) -> None:
    P = ctypes.POINTER
    handle.dcml_cpp_problem_size.restype = ctypes.c_long
    handle.dcml_cpp_plan.restype = _V
    handle.dcml_cpp_plan.argtypes = [P(Problem)]
    handle.dcml_cpp_sizes.argtypes = [_V, P(ctypes.c_long), P(_D)]
    handle.dcml_cpp_status.restype = ctypes.c_char_p
    handle.dcml_cpp_status.argtypes = [_V]
    handle.dcml_cpp_error.restype = ctypes.c_char_p
    handle.dcml_cpp_error.argtypes = [_V]
    handle.dcml_cpp_copy.argtypes = [_V, P(_D), P(_D), P(_D), P(_D), P(_I64)]
    handle.dcml_cpp_free.argtypes = [_V]
    handle.dcml_cpp_goal_distance.restype = _D
    handle.dcml_cpp_goal_distance.argtypes = [P(Problem), P(_D)]
    handle.dcml_cpp_valid.restype = ctypes.c_int
    handle.dcml_cpp_distance.restype = _D
    handle.dcml_cpp_distance.argtypes = [P(Problem), P(_D), P(_D)]
    handle.dcml_cpp_valid.argtypes = [P(Problem), P(_D)]


def _doubles(values: list[float]) -> ctypes.Array:
    return (_D * max(1, len(values)))(*values)


def _ints(values: list[int]) -> ctypes.Array:
    return (_I32 * max(1, len(values)))(*values)


def problem_data(
    problem: PlanningProblem,
    stepper: StatePropagator,
    planner: str = "kpiece",
    time_limit: float = 1.0,
    seed: int | None = None,
) -> tuple[Problem, list]:
    """The engine's data for `problem` over the native `stepper`; (the struct, what it points into:
    keep it while the struct is used)."""
    from .solve import MARGIN

    table = problem.table
    names = problem.config_names
    differential = list(problem.differential)
    position = {i: k for k, i in enumerate(differential)}
    rules, step, valid, propagate, params = stepper.native_parts()
    low = [lo for lo, _ in problem.state_bounds]
    high = [hi for _, hi in problem.state_bounds]
    periodic = [int(c) for c in problem.circular]  # SO(2) as in the wheel's space (narrower bounds: an interval)
    weights = list(problem.distance_weights)  # the wheel's space's, given or from the spans
    ulow = [lo for lo, _ in problem.control_bounds]
    uhigh = [hi for _, hi in problem.control_bounds]
    start = [problem.start[i] for i in differential]
    goal = list(problem.goal)
    own = table.goal_tolerances
    proj, cells = _projection(problem)
    bias = math.nan if table.goal_bias is None else float(table.goal_bias)
    timed = planner == "sst" and table.objective.get("time", 0.0) > 0
    arrays = [
        _ints(differential), _doubles(low), _doubles(high), _ints(periodic), _doubles(weights), _doubles(ulow),
        _doubles(uhigh), _doubles(start), _ints([i for i, _ in goal]), _ints([position.get(i, -1) for i, _ in goal]),
        _doubles([v for _, v in goal]), _doubles([problem.periods[i] or 0.0 for i, _ in goal]),
        _doubles([float(own.get(names[i], math.nan)) for i, _ in goal]), params,
    ]  # fmt: skip
    addr = [ctypes.addressof(a) for a in arrays]
    made = Problem(
        rules.value, step, valid, propagate, addr[13], len(names), len(differential), len(problem.action_names),
        stepper_method(), addr[0], addr[1], addr[2], addr[3], addr[4], addr[5], addr[6], addr[7],
        len(goal), addr[8], addr[9], addr[10], addr[11], addr[12], table.tolerance, table.heading_tolerance,
        proj[0], proj[1], cells[0], cells[1], table.step, table.control_duration[0], table.control_duration[1],
        stepper.substeps, MARGIN, CODES[planner], bias, time_limit, -1 if seed is None else seed, int(timed),
        *_syclop(problem, planner), POLL(0), POLL_PERIOD,
    )  # fmt: skip
    return made, [*arrays, stepper]


def _syclop_plane(problem: PlanningProblem) -> tuple[int, int] | None:
    """The robot's x and y Syclop grids (the plot's plane, else the robot's first point), both
    differential configurations, or None."""
    for pair in (problem.plane, *problem.points[:1]):
        if pair is not None and all(i in problem.differential for i in pair):
            return pair
    return None


def syclop_unavailable(problem: PlanningProblem) -> str | None:
    """None when the Syclop planners can plan `problem`, else why not (to follow "planner `…` ")."""
    if _syclop_plane(problem) is None:
        return "grids the plane of the robot's x and y, which must be differential configurations of the model"
    if not (problem.goal and all(i in problem.differential for i, _ in problem.goal)):
        return "leads its tree to a goal region it samples: give a goal over differential configurations only"
    return None


def _syclop(problem: PlanningProblem, planner: str) -> tuple:
    """Syclop's fields of the struct: its grid's cells per side, the positions among the differential
    configurations of the robot's x and y, the grid's rectangle (the workspace, else those two
    configurations' bounds) and the states sampled for the regions' free volume; zeros for another
    planner. PlanError when Syclop cannot plan it (`syclop_unavailable`: it samples states in a cell by
    setting x and y, and leads to a goal region it samples)."""
    if planner not in CPP_ONLY:
        return (0, 0, 0, 0.0, 0.0, 0.0, 0.0, 0)
    why = syclop_unavailable(problem)
    if why is not None:
        raise PlanError(f"planner `{planner}` {why}; choose another planner (e.g. rrt)")
    differential = list(problem.differential)
    ix, iy = (differential.index(i) for i in _syclop_plane(problem))
    if problem.workspace is not None:
        area = problem.workspace
    else:
        (x0, x1), (y0, y1) = problem.state_bounds[ix], problem.state_bounds[iy]
        area = (x0, y0, x1, y1)
    return (SYCLOP_GRID, ix, iy, *area, SYCLOP_FREE_SAMPLES)


def stepper_method() -> int:
    from .native_checker import RK4

    return RK4


def _projection(problem: PlanningProblem) -> tuple[tuple[int, int], tuple[float, float]]:
    """The two configurations KPIECE, EST and PDST grow their trees over — the robot's first point,
    else the plot's plane, when both have bounds (differential or checked ones), else the first two
    differential configurations — and their cells (a twentieth of each span, as OMPL's default)."""
    spans = {i: (lo, hi) for i, (lo, hi) in zip(problem.differential, problem.state_bounds, strict=True)}
    for i, lo, hi in problem.checked_bounds:
        spans.setdefault(i, (lo, hi))
    for pair in (problem.points[0] if problem.points else None, problem.plane):
        if pair is not None and all(i in spans for i in pair):
            return pair, tuple((spans[i][1] - spans[i][0]) / 20 for i in pair)  # type: ignore[return-value]
    first = problem.differential[0]
    second = problem.differential[1] if len(problem.differential) > 1 else first
    return (first, second), ((spans[first][1] - spans[first][0]) / 20, (spans[second][1] - spans[second][0]) / 20)


def _run(handle: ctypes.CDLL, data: Problem) -> int | None:
    """`dcml_cpp_plan` on a thread of its own while this one waits in short joins, so that a signal
    (Ctrl-C: the CLI's handler sets its stop flag, which `poll` reads) is handled meanwhile: Python
    runs signal handlers on the main thread only, between its own instructions, never during a
    foreign call."""
    out: list[int | None] = [None]

    def work() -> None:
        out[0] = handle.dcml_cpp_plan(ctypes.byref(data))

    worker = threading.Thread(target=work, name="dcml-cpp-plan", daemon=True)
    worker.start()
    while worker.is_alive():
        worker.join(POLL_PERIOD)
    return out[0]


def solve(
    problem: PlanningProblem,
    stepper: StatePropagator,
    planner: str,
    time_limit: float,
    should_stop: Callable[[], bool] | None = None,
    progress: Callable[[float, str], None] | None = None,
    strict_bias: bool = True,
    seed: int | None = None,
) -> Solution:
    """Plan in C++ (see `solve.solve`: the same Solution); `stepper` (the native engine's) gets the
    propagation count and the engine's name. A seed is taken by every plan, so a seeded plan repeats
    in one process too."""
    from .solve import Solution

    handle = library().handle
    note = None
    table = problem.table
    data, keep = problem_data(problem, stepper, planner, time_limit, seed)
    sampleable = bool(problem.goal) and all(i in problem.differential for i, _ in problem.goal)
    if planner in CPP_ONLY and table.goal_bias is not None:
        if strict_bias:  # the scenario chose both
            raise PlanError(f"planner `{planner}` takes no goal bias; leave plan.goal_bias out")
        note = f"planner `{planner}` has no goal bias: plan.goal_bias is not used"  # as the wheel's planners
    if table.goal_bias is not None and not sampleable:
        raise PlanError(
            "plan.goal_bias needs a goal OMPL can sample: one over differential configurations only; "
            "leave goal_bias out"
        )
    began = time.monotonic()

    def poll(count: int) -> int:
        try:
            if progress is not None:
                fraction = min(1.0, (time.monotonic() - began) / time_limit)
                progress(fraction, f"{planner}: {count} propagations")
            return int(should_stop is not None and bool(should_stop()))
        except Exception:  # never into C++: a failing callback stops the plan
            return 1

    data.poll = POLL(poll)
    result = _run(handle, data)
    if not result:
        raise PlanError("the cpp engine ran out of memory")
    try:
        error = handle.dcml_cpp_error(result).decode("utf-8", "replace")
        if error:
            raise PlanError(f"the cpp engine failed: {error}")
        sizes, elapsed = (ctypes.c_long * 7)(), _D()
        handle.dcml_cpp_sizes(result, sizes, ctypes.byref(elapsed))
        ncontrols, nstates, nvertices, nedges, count, exact, found = list(sizes)
        nd, m = len(problem.differential), len(problem.action_names)
        controls, durations = (_D * max(1, ncontrols * m))(), (_D * max(1, ncontrols))()
        states, vertices, edges = (_D * max(1, nstates))(), (_D * max(1, nvertices))(), (_I64 * max(1, 2 * nedges))()
        handle.dcml_cpp_copy(result, controls, durations, states, vertices, edges)
        text = handle.dcml_cpp_status(result).decode("utf-8", "replace")
    finally:
        handle.dcml_cpp_free(result)
    del keep
    stepper.count = count
    stepper.engine = "cpp"
    plain = [(list(controls[k * m : (k + 1) * m]), durations[k]) for k in range(ncontrols)]
    path = [list(states[k : k + nd]) for k in range(0, nstates, nd)]
    nodes = [list(vertices[k : k + nd]) for k in range(0, nvertices, nd)]
    tree = [(nodes[edges[2 * e]], nodes[edges[2 * e + 1]]) for e in range(nedges)]
    distance = problem.goal_distance(stepper.full(path[-1])) if path else math.inf
    return Solution(text, bool(exact), bool(found), elapsed.value, plain, path, tree, len(nodes), distance, note)
