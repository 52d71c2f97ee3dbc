"""The cpp target's OMPL adapter (`dcml generate --target cpp --with ompl`).

A small C++ planner, compiled with g++ against Debian's libompl-dev (OMPL 1.5), plans the
differential drive (an open square) and BART (an open corridor) with control-based RRT over the
generated `<stem>_ompl.hpp` (RK4 and the adaptive solver), and checks each solution: exact,
within the time limit, its final state within the goal tolerance, every state inside the bounds,
and every segment reproduced by integrating the generated model class itself with Boost.Odeint
(not through the adapter); one step past a periodic configuration's range comes back wrapped. The
examples have no limits on their positions, which a planner needs: the test gives them limits
in a copy. Also the generator's refusals (`--with` with no limits, an unknown adapter, another
target) and the marker rule for the new file.
"""

from __future__ import annotations

import re
import subprocess
import sys
import textwrap
from dataclasses import dataclass
from pathlib import Path

import dcml
import pytest
from dcml import codegen
from dcml_test_helpers import EXAMPLES, clean_env
from test_codegen_harness import require

OMPL_INCLUDE = Path("/usr/include/ompl-1.5")
EIGEN_INCLUDE = Path("/usr/include/eigen3")
COMPILE = ["g++", "-std=c++17", "-O1", "-Wall", "-Wextra", "-Werror", "-pedantic"]
LIBRARIES = ["-isystem", str(OMPL_INCLUDE), "-isystem", str(EIGEN_INCLUDE), "-lompl"]
RUNS = 3  # plans per model, each with its own seed (OMPL seeds once per process)
LINE = re.compile(r"^(?P<kind>plan|wrap|clamp) (?P<fields>.*)$", re.M)


def dcml_generate(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "dcml.cli.main", "generate", *args],
        capture_output=True,
        text=True,
        env=clean_env(),
        check=False,
    )


def with_limits(path: Path, limits: dict[str, tuple[float, float]]) -> str:
    """The document at `path` with `in [lo, hi]` written after each named declaration."""
    text = path.read_text(encoding="utf-8")
    (model,) = dcml.load(path).models
    at = {d.name: model.absolute(d.span).end_offset for d in model.configs if d.name in limits}
    assert set(at) == set(limits), f"{path.name} declares no {set(limits) - set(at)}"
    for name in sorted(at, key=at.get, reverse=True):
        lo, hi = limits[name]
        text = f"{text[: at[name]]} in [{lo}, {hi}]{text[at[name] :]}"
    return text


# -- the generator's refusals and the marker rule ---------------------------------------------


@pytest.mark.parametrize(
    ("example", "unbounded", "line"),
    [("differential-drive.dcml", ["x", "y"], 15), ("bart.dcml", ["x_front", "y_front", "x_rear", "y_rear"], 19)],
)
def test_an_unbounded_differential_configuration_is_refused_at_its_declaration(tmp_path, example, unbounded, line):
    result = dcml_generate(str(EXAMPLES / example), "--target", "cpp", "--with", "ompl", "-o", str(tmp_path))
    assert result.returncode == 1, result.stderr
    first = result.stderr.splitlines()[0]
    assert first.startswith(f"{EXAMPLES / example}:{line}:"), first
    assert ", ".join(f"`{n}`" for n in unbounded) in first
    assert "`in [lo, hi]`" in first
    assert "`theta`" not in first  # periodic: its range is its bound; BART's x, y are algebraic
    assert not list(tmp_path.iterdir()), "nothing is written when the adapter is refused"


def test_an_unbounded_action_is_refused_by_name(tmp_path):
    source = tmp_path / "m.dcml"
    source.write_text("BEGIN M\nACTION : v in [-1, 1], w;\nCONFIG : x in [0, 1];\nd(x) = v + w;\nEND;\n")
    result = dcml_generate(str(source), "--target", "cpp", "--with", "ompl", "-o", str(tmp_path / "out"))
    assert result.returncode == 1
    assert result.stderr.startswith(f"{source}:2:")
    assert "`w` has none" in result.stderr and "`v`" not in result.stderr
    assert not (tmp_path / "out").exists()


def test_with_an_unknown_adapter_is_a_usage_error_naming_the_valid_ones(tmp_path):
    result = dcml_generate(str(EXAMPLES / "bart.dcml"), "--target", "cpp", "--with", "ros", "-o", str(tmp_path))
    assert result.returncode == 2
    assert "--with" in result.stderr and "'ompl'" in result.stderr
    assert "Traceback" not in result.stderr


@pytest.mark.parametrize("target", ["c", "java", "python", "all"])
def test_with_ompl_on_another_target_is_a_usage_error_with_the_fix(tmp_path, target):
    result = dcml_generate(str(EXAMPLES / "bart.dcml"), "--target", target, "--with", "ompl", "-o", str(tmp_path))
    assert result.returncode == 2
    assert "--with ompl" in result.stderr and "use --target cpp" in result.stderr
    assert not list(tmp_path.iterdir())


def test_the_python_api_takes_an_adapter_only_where_the_target_has_it():
    document = dcml.analyze(with_limits(EXAMPLES / "differential-drive.dcml", {"x": (0, 4), "y": (0, 4)}))
    files = codegen.generate(document, "cpp", adapters=("ompl",), source="dd.dcml")
    assert list(files) == ["dd.hpp", "dd_ompl.hpp"]
    assert "struct Adapter<::robotics::models::DifferentialDrive>" in files["dd_ompl.hpp"]
    assert "DIFFERENTIAL = {{0, 1, 2}}" in files["dd_ompl.hpp"]
    for target, adapter in (("c", "ompl"), ("cpp", "ros")):
        with pytest.raises(ValueError, match=f"no adapter `{adapter}`"):
            codegen.generate(document, target, adapters=(adapter,))


def test_the_adapter_is_a_marked_file_beside_the_header_and_never_overwrites_an_edit(tmp_path):
    source = tmp_path / "differential-drive.dcml"
    source.write_text(with_limits(EXAMPLES / "differential-drive.dcml", {"x": (0, 4), "y": (0, 4)}))
    out = tmp_path / "out"
    args = (str(source), "--target", "cpp", "--with", "ompl", "-o", str(out))
    first = dcml_generate(*args)
    assert first.returncode == 0, first.stderr
    header, adapter = out / "differential_drive.hpp", out / "differential_drive_ompl.hpp"
    assert first.stdout.split() == [str(header), str(adapter)]
    assert codegen.is_marked(adapter.read_text().partition("\n")[0])
    assert '#include "differential_drive.hpp"' in adapter.read_text()
    assert dcml_generate(*args).returncode == 0  # unchanged: rewritten as is

    adapter.write_text(adapter.read_text() + "// mine\n")
    refused = dcml_generate(*args)
    assert refused.returncode == 1
    assert str(adapter) in refused.stderr and "edited by hand" in refused.stderr
    assert adapter.read_text().endswith("// mine\n")
    without = dcml_generate(str(source), "--target", "cpp", "-o", str(out))  # the adapter only on request
    assert without.returncode == 0 and without.stdout.split() == [str(header)]


# -- the C++ planner ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Problem:
    example: str
    stem: str
    cls: str
    #: Limits the test gives the model's unbounded differential configurations (the world).
    limits: dict[str, tuple[float, float]]
    #: Start: differential configurations in the adapter's order.
    start: tuple[float, ...]
    #: The goal: a disc around (gx, gy) in the configurations with these indices (algebraic allowed).
    goal_indices: tuple[int, int]
    goal: tuple[float, float]
    tolerance: float
    time_limit: float


PROBLEMS = [
    Problem(
        "differential-drive.dcml",
        "differential_drive",
        "robotics::models::DifferentialDrive",
        {"x": (0.0, 4.0), "y": (0.0, 4.0)},  # an open square
        (0.5, 0.5, 0.0),
        (0, 1),
        (3.5, 3.5),
        0.25,
        20.0,
    ),
    Problem(
        "bart.dcml",
        "bart",
        "robotics::models::Bart",
        {"x_front": (-1.0, 6.0), "y_front": (-1.0, 1.0), "x_rear": (-1.0, 6.0), "y_rear": (-1.0, 1.0)},  # a corridor
        (0.25, 0.0, 0.0, -0.25, 0.0, 0.0),  # x_front, y_front, phi_front, x_rear, y_rear, phi_rear
        (0, 1),  # Bart's x, y: algebraic, the midpoint of the two units
        (4.5, 0.0),
        0.3,
        30.0,
    ),
]

PLANNER = r"""
#include "{stem}_ompl.hpp"

#include <boost/numeric/odeint.hpp>
#include <ompl/base/ScopedState.h>
#include <ompl/base/goals/GoalRegion.h>
#include <ompl/control/SimpleSetup.h>
#include <ompl/control/planners/rrt/RRT.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>
#include <ompl/util/Time.h>

#include <cmath>
#include <cstdio>

namespace ob = ompl::base;
namespace oc = ompl::control;
using Model = {cls};
using A = dcml_ompl::Adapter<Model>;

constexpr double STEP = 0.125;          // propagation step (exact in binary: segments re-integrate exactly)
constexpr double INTEGRATION = 0.03125; // the ODE solver's step

// A disc in two configurations of the whole vector (algebraic ones computed by the adapter).
class Disc : public ob::GoalRegion {{
public:
    Disc(const ob::SpaceInformationPtr &si, const Model &model) : ob::GoalRegion(si), model_(model) {{
        setThreshold({tolerance});
    }}
    double distanceGoal(const ob::State *state) const override {{
        const auto y = A::configurations(model_, state);
        return std::hypot(y[{gi}] - {gx}, y[{gj}] - {gy});
    }}
private:
    Model model_;
}};

// One segment integrated on the generated class itself (Boost.Odeint's RK4), then its project.
Model::state_type segment(const Model &model, const ob::State *from, const oc::Control *control, double duration) {{
    Model at = model;
    const double *u = control->as<oc::RealVectorControlSpace::ControlType>()->values;
    Model::action_type actions{{}};
    std::copy(u, u + Model::action_dimension, actions.begin());
    at.set_action(actions);
    Model::state_type y = A::configurations(model, from);
    boost::numeric::odeint::runge_kutta4<Model::state_type> stepper;
    const int steps = static_cast<int>(std::lround(duration / INTEGRATION));
    for (int n = 0; n < steps; ++n)
        stepper.do_step(at, y, n * INTEGRATION, INTEGRATION);
    at.project(y);
    return y;
}}

double difference(const Model::state_type &y, const ob::State *state) {{
    const double *q = state->as<ob::RealVectorStateSpace::StateType>()->values;
    double worst = 0.0;
    for (std::size_t i = 0; i < A::dimension; ++i)
        worst = std::max(worst, std::abs(y[A::DIFFERENTIAL[i]] - q[i]));
    return worst;
}}

// The largest difference between the path's states and its segments integrated on the model.
double deviation(const Model &model, const oc::PathControl &path) {{
    double worst = 0.0;
    for (std::size_t k = 0; k + 1 < path.getStateCount(); ++k)
        worst = std::max(worst, difference(segment(model, path.getState(k), path.getControl(k),
                                                   path.getControlDuration(k)), path.getState(k + 1)));
    return worst;
}}

void start_state(ob::ScopedState<> &start) {{
    const double values[] = {{{start}}};
    for (std::size_t i = 0; i < A::dimension; ++i)
        start[i] = values[i];
}}

// One RRT plan, propagated by the adapter's state propagator with this ODE solver.
template <class Solver>
void plan(const Model &model, int run, const char *solver) {{
    auto space = A::state_space();
    oc::SimpleSetup ss(A::control_space(space));
    const oc::SpaceInformationPtr si = ss.getSpaceInformation();
    ss.setStatePropagator(A::state_propagator<Solver>(si, model, INTEGRATION));
    ss.setStateValidityChecker([si](const ob::State *s) {{ return si->satisfiesBounds(s); }});
    si->setPropagationStepSize(STEP);
    si->setMinMaxControlDuration(1, 8);
    ob::ScopedState<> start(space);
    start_state(start);
    ss.setStartState(start);
    auto goal = std::make_shared<Disc>(si, model);
    ss.setGoal(goal);
    ss.setPlanner(std::make_shared<oc::RRT>(si));
    const ompl::time::point began = ompl::time::now();
    const ob::PlannerStatus status = ss.solve({time_limit});
    const double seconds = ompl::time::seconds(ompl::time::now() - began);
    const bool exact = status == ob::PlannerStatus::EXACT_SOLUTION && ss.haveExactSolutionPath();
    double distance = -1.0, worst = -1.0;
    bool inside = false;
    std::size_t states = 0;
    if (ss.haveSolutionPath()) {{
        const oc::PathControl &path = ss.getSolutionPath();
        states = path.getStateCount();
        distance = goal->distanceGoal(path.getState(states - 1));
        inside = true;
        for (std::size_t k = 0; k < states; ++k)
            inside = inside && si->satisfiesBounds(path.getState(k));
        worst = deviation(model, path);
    }}
    std::printf("plan run=%d solver=%s exact=%d seconds=%.3f states=%zu distance=%.6g inside=%d deviation=%.3g\n",
                run, solver, exact ? 1 : 0, seconds, states, distance, inside ? 1 : 0, worst);
}}

// Each periodic configuration just below its upper end, one step with the actions alternately at
// their lower and upper limits (turning up): the propagator wraps it as the model's project does.
void wrap(const Model &model) {{
    auto space = A::state_space();
    auto si = std::make_shared<oc::SpaceInformation>(space, A::control_space(space));
    si->setStatePropagator(A::state_propagator(si, model, INTEGRATION));
    si->setStateValidityChecker([](const ob::State *) {{ return true; }});
    si->setPropagationStepSize(STEP);
    si->setMinMaxControlDuration(1, 1);
    si->setup();
    ob::ScopedState<> from(space);
    start_state(from);
    for (std::size_t i = 0; i < A::dimension; ++i)
        if (Model::Y_PERIODIC[A::DIFFERENTIAL[i]])
            from[i] = Model::Y_HI[A::DIFFERENTIAL[i]] - 0.01;
    oc::Control *control = si->allocControl();
    double *u = control->as<oc::RealVectorControlSpace::ControlType>()->values;
    for (std::size_t k = 0; k < Model::action_dimension; ++k)
        u[k] = k % 2 ? Model::U_HI[k] : Model::U_LO[k];
    ob::State *to = si->allocState();
    si->propagate(from.get(), control, 1, to);
    const double *q = to->as<ob::RealVectorStateSpace::StateType>()->values;
    int periodic = 0, crossed = 0;
    for (std::size_t i = 0; i < A::dimension; ++i)
        if (Model::Y_PERIODIC[A::DIFFERENTIAL[i]]) {{
            ++periodic;
            crossed += q[i] < from[i] ? 1 : 0;
        }}
    std::printf("wrap periodic=%d crossed=%d inside=%d deviation=%.3g\n", periodic, crossed,
                si->satisfiesBounds(to) ? 1 : 0, difference(segment(model, from.get(), control, STEP), to));
    si->freeState(to);
    si->freeControl(control);
}}

// The post-propagation event on a state past every upper limit: the periodic configurations come
// back wrapped; the others stay where they are, or with clamp sit on their limits.
void clamp(const Model &model) {{
    auto space = A::state_space();
    int kept = 0, clamped = 0, wrapped = 0, others = 0;
    for (const bool on : {{false, true}}) {{
        ob::ScopedState<> state(space);
        for (std::size_t i = 0; i < A::dimension; ++i)
            state[i] = Model::Y_HI[A::DIFFERENTIAL[i]] + 0.5;
        A::post_propagation(model, on)(nullptr, nullptr, 0.0, state.get());
        for (std::size_t i = 0; i < A::dimension; ++i) {{
            const std::size_t c = A::DIFFERENTIAL[i];
            if (Model::Y_PERIODIC[c]) {{
                wrapped += std::abs(state[i] - (Model::Y_LO[c] + 0.5)) < 1e-12 ? 1 : 0;
            }} else {{
                others += on ? 1 : 0;
                kept += !on && state[i] == Model::Y_HI[c] + 0.5 ? 1 : 0;
                clamped += on && state[i] == Model::Y_HI[c] ? 1 : 0;
            }}
        }}
    }}
    std::printf("clamp others=%d kept=%d clamped=%d wrapped=%d\n", others, kept, clamped, wrapped);
}}

int main() {{
    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
    ompl::RNG::setSeed(20261216);
    const Model model;
    wrap(model);
    clamp(model);
    for (int run = 0; run < {runs}; ++run)
        plan<oc::ODEBasicSolver<>>(model, run, "basic");
    plan<oc::ODEAdaptiveSolver<>>(model, {runs}, "adaptive");
    return 0;
}}
"""


def have_ompl() -> bool:
    return (OMPL_INCLUDE / "ompl/control/ODESolver.h").is_file() and EIGEN_INCLUDE.is_dir()


@pytest.fixture(scope="module")
def planners(tmp_path_factory) -> dict[str, subprocess.Popen]:
    """Each problem's planner, generated and compiled (in parallel), then started."""
    require(have_ompl(), "libompl-dev (OMPL 1.5 headers with Eigen)")
    root = tmp_path_factory.mktemp("ompl")
    compiling = {}
    for problem in PROBLEMS:
        source = root / problem.example
        source.write_text(with_limits(EXAMPLES / problem.example, problem.limits), encoding="utf-8")
        generated = dcml_generate(str(source), "--target", "cpp", "--with", "ompl", "-o", str(root))
        assert generated.returncode == 0, generated.stderr
        program = root / f"plan_{problem.stem}.cpp"
        program.write_text(
            textwrap.dedent(PLANNER).format(
                stem=problem.stem,
                cls=problem.cls,
                tolerance=problem.tolerance,
                gi=problem.goal_indices[0],
                gj=problem.goal_indices[1],
                gx=problem.goal[0],
                gy=problem.goal[1],
                start=", ".join(map(str, problem.start)),
                time_limit=problem.time_limit,
                runs=RUNS,
            )
        )
        binary = root / f"plan_{problem.stem}"
        command = [*COMPILE, "-I", str(root), str(program), "-o", str(binary), *LIBRARIES]
        compiling[problem.stem] = (subprocess.Popen(command, stderr=subprocess.PIPE, text=True), binary)
    started = {}
    for stem, (process, _binary) in compiling.items():
        _, errors = process.communicate(timeout=600)
        assert process.returncode == 0, f"g++ failed on the {stem} planner:\n{errors[-4000:]}"
    for stem, (_, binary) in compiling.items():  # one at a time: the two cores are shared
        started[stem] = subprocess.run([str(binary)], capture_output=True, text=True, timeout=600, check=False)
    return started


def lines(finished: subprocess.CompletedProcess, kind: str) -> list[dict[str, str]]:
    assert finished.returncode == 0, finished.stderr
    return [
        dict(f.split("=") for f in m["fields"].split()) for m in LINE.finditer(finished.stdout) if m["kind"] == kind
    ]


@pytest.mark.parametrize("problem", PROBLEMS, ids=lambda p: p.stem)
def test_rrt_plans_the_example_over_the_generated_adapter(planners, problem):
    runs = lines(planners[problem.stem], "plan")
    assert [r["solver"] for r in runs] == ["basic"] * RUNS + ["adaptive"], planners[problem.stem].stdout
    for run in runs:
        assert run["exact"] == "1", f"no exact solution within {problem.time_limit} s: {run}"
        assert float(run["seconds"]) <= problem.time_limit + 1.0, run
        assert int(run["states"]) >= 2, run
        assert 0.0 <= float(run["distance"]) <= problem.tolerance, run
        assert run["inside"] == "1", f"a state of the path is outside the bounds: {run}"
        # RK4 with the planner's own step reproduces the path to rounding; the adaptive solver to its tolerance
        allowed = 1e-9 if run["solver"] == "basic" else 1e-4
        assert 0.0 <= float(run["deviation"]) <= allowed, f"the path is not the model's trajectory: {run}"


@pytest.mark.parametrize("problem", PROBLEMS, ids=lambda p: p.stem)
def test_the_propagator_wraps_the_periodic_configurations_as_the_model_does(planners, problem):
    (wrap,) = lines(planners[problem.stem], "wrap")
    (model,) = dcml.load(EXAMPLES / problem.example).models
    periodic = [c.name for c in model.differential_configs if c.periodic]
    assert periodic and int(wrap["periodic"]) == len(periodic), wrap
    assert int(wrap["crossed"]) == len(periodic), f"a periodic configuration went past its range unwrapped: {wrap}"
    assert wrap["inside"] == "1", wrap
    assert 0.0 <= float(wrap["deviation"]) <= 1e-9, wrap


@pytest.mark.parametrize("problem", PROBLEMS, ids=lambda p: p.stem)
def test_the_post_propagation_event_clamps_only_when_asked(planners, problem):
    (clamp,) = lines(planners[problem.stem], "clamp")
    (model,) = dcml.load(EXAMPLES / problem.example).models
    differential = model.differential_configs
    others = sum(not c.periodic for c in differential)
    assert int(clamp["others"]) == others == len(problem.limits), clamp
    assert int(clamp["kept"]) == others, f"without clamp a state outside its limits was moved: {clamp}"
    assert int(clamp["clamped"]) == others, f"with clamp a state was left outside its limits: {clamp}"
    assert int(clamp["wrapped"]) == 2 * sum(c.periodic for c in differential), clamp


# -- limits from a scenario, angles as SO(2) ---------------------------------------------------

SO2_PROGRAM = r"""
#include "bart_ompl.hpp"

#include <ompl/base/ScopedState.h>
#include <ompl/control/SpaceInformation.h>

#include <cmath>
#include <cstdio>

namespace ob = ompl::base;
namespace oc = ompl::control;
using Model = ::robotics::models::Bart;
using A = dcml_ompl::Adapter<Model>;

// One step turning across the seam (both phi just below pi), by the real-vector space's propagator
// and by the SO(2) one: the same configurations (the SO(2) ones read back into the model's range).
int main() {
    const Model model;
    double worst = 0.0;
    int wrapped = 0;
    auto plain = A::state_space();
    auto so2 = A::so2_state_space();
    auto a = std::make_shared<oc::SpaceInformation>(plain, A::control_space(plain));
    auto b = std::make_shared<oc::SpaceInformation>(so2, A::control_space(so2));
    a->setStatePropagator(A::state_propagator(a, model, 0.025));
    b->setStatePropagator(A::so2_state_propagator(b, model, 0.025));
    for (auto si : {a, b}) {
        si->setStateValidityChecker([](const ob::State *) { return true; });
        si->setPropagationStepSize(0.1);
        si->setMinMaxControlDuration(1, 1);
        si->setup();
    }
    const double start[A::dimension] = {1.0, 0.0, 3.1, 0.5, 0.0, 3.1};
    ob::ScopedState<> from_a(plain), from_b(so2);
    for (std::size_t i = 0; i < A::dimension; ++i) from_a[i] = start[i];
    A::write(start, from_b.get());
    oc::Control *ca = a->allocControl(), *cb = b->allocControl();
    const double u[4] = {-4.0, 6.0, -4.0, 6.0};  // each unit turning left
    for (int k = 0; k < 4; ++k) {
        ca->as<oc::RealVectorControlSpace::ControlType>()->values[k] = u[k];
        cb->as<oc::RealVectorControlSpace::ControlType>()->values[k] = u[k];
    }
    ob::State *to_a = a->allocState(), *to_b = b->allocState();
    a->propagate(from_a.get(), ca, 3, to_a);
    b->propagate(from_b.get(), cb, 3, to_b);
    double values[A::dimension];
    A::read(to_b, values);
    const double *q = to_a->as<ob::RealVectorStateSpace::StateType>()->values;
    for (std::size_t i = 0; i < A::dimension; ++i) {
        double d = std::remainder(values[i] - q[i], 2 * 3.141592653589793);
        worst = std::fmax(worst, std::fabs(d));
        wrapped += A::PERIODIC[i] && q[i] < 0 ? 1 : 0;
    }
    std::printf("so2 wrapped=%d deviation=%.3g low=%g,%g high=%g,%g\n", wrapped, worst, A::LOW[0], A::LOW[1],
                A::HIGH[0], A::HIGH[1]);
    return 0;
}
"""


def test_a_scenario_gives_the_adapter_its_limits_and_so2_plans_the_same_steps(tmp_path):
    """BART has no limits on its positions: refused alone, generated with the scenario's [plan.bounds];
    its SO(2) space steps across the seam as the real-vector one does."""
    require(have_ompl(), "libompl-dev (OMPL 1.5 headers with Eigen)")
    refused = dcml_generate(str(EXAMPLES / "bart.dcml"), "--target", "cpp", "--with", "ompl", "-o", str(tmp_path))
    assert refused.returncode == 1 and "or plan bounds in a scenario (--scenario S.toml)" in refused.stderr
    scenario = EXAMPLES / "bart-plan.toml"
    args = [str(EXAMPLES / "bart.dcml"), "--target", "cpp", "--with", "ompl", "--scenario", str(scenario)]
    generated = dcml_generate(*args, "-o", str(tmp_path))
    assert generated.returncode == 0, generated.stderr
    program = tmp_path / "so2.cpp"
    program.write_text(SO2_PROGRAM, encoding="utf-8")
    binary = tmp_path / "so2"
    compiled = subprocess.run(
        [*COMPILE, "-I", str(tmp_path), str(program), "-o", str(binary), *LIBRARIES], capture_output=True, text=True
    )
    assert compiled.returncode == 0, compiled.stderr[-4000:]
    done = subprocess.run([str(binary)], capture_output=True, text=True, timeout=60, check=True)
    (found,) = [
        dict(f.split("=") for f in m["fields"].split()) for m in re.finditer(r"^so2 (?P<fields>.*)$", done.stdout, re.M)
    ]
    assert found["low"] == "-0.6,-1.2" and found["high"] == "6.2,1.2"  # the scenario's bounds of x_front, y_front
    assert found["wrapped"] == "2" and float(found["deviation"]) <= 1e-9, found


def test_scenario_is_an_option_of_the_ompl_adapter(tmp_path):
    alone = dcml_generate(str(EXAMPLES / "bart.dcml"), "--target", "cpp", "--scenario", "x.toml", "-o", str(tmp_path))
    assert (
        alone.returncode == 2
        and "--scenario gives the OMPL adapter its limits: use it with --with ompl" in alone.stderr
    )
    bare = tmp_path / "bare.toml"
    bare.write_text("[initial]\nx_front = 0\n", encoding="utf-8")
    args = ["--target", "cpp", "--with", "ompl", "--scenario", str(bare), "-o", str(tmp_path)]
    missing = dcml_generate(str(EXAMPLES / "bart.dcml"), *args)
    assert missing.returncode == 1 and "plan: missing: --scenario needs a [plan] table" in missing.stderr
