"""Propagations per CPU second on BART: the C++ engine (`engine = "cpp"`) against a hand-built C++ OMPL
program over the same generated adapter (`dcml generate --target cpp --with ompl --scenario`).

    python bench/bench_cpp_engine.py              # KPIECE and RRT, 10 s each
    python bench/bench_cpp_engine.py --time 3     # shorter runs

Both plan BART's corridor (examples/bart-plan.toml: its bounds, discs, obstacles and chassis constraint)
towards a goal no plan reaches (tolerance 1e-9), so each runs its whole time limit, in the same state
space (the adapter's `so2_state_space()`: the angles as SO(2)), the same step (0.1 s as 4 RK4 steps),
the same control durations and the same planner. The program is what one would write by hand: the
adapter's ODESolver propagator (`so2_state_propagator`, RK4 at 0.025 s), a validity checker of the
scenario's discs, obstacles and constraint written out in C++ and judged at each step's end, a
projection on the front unit's place for KPIECE. The engine judges every RK4 substep (the plan's
semantics), through the native checker. CPU seconds: the planner's own (std::clock in the program,
`time.process_time` around the engine's solve), not the compilation, nor Python's start.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "server"))
BART = ROOT / "examples" / "bart-plan.toml"

PROGRAM = r"""
#include "bart_ompl.hpp"

#include <ompl/base/ProjectionEvaluator.h>
#include <ompl/base/goals/GoalRegion.h>
#include <ompl/control/SimpleSetup.h>
#include <ompl/control/planners/kpiece/KPIECE1.h>
#include <ompl/control/planners/rrt/RRT.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>

namespace ob = ompl::base;
namespace oc = ompl::control;
using Model = ::robotics::models::Bart;
using A = dcml_ompl::Adapter<Model>;

static const Model MODEL{};
static const double RADIUS = 0.15 + 1e-4;  // the scenario's robot_radius and the planner's margin

static double box(double x0, double y0, double x1, double y1, double x, double y) {
    double dx = std::fmax(std::fmax(x0 - x, 0.0), x - x1), dy = std::fmax(std::fmax(y0 - y, 0.0), y - y1);
    if (dx == 0.0 && dy == 0.0) return -std::fmin(std::fmin(x - x0, x1 - x), std::fmin(y - y0, y1 - y));
    return std::hypot(dx, dy);
}

static double triangle(double x, double y) {  // (4.3, 1.2), (4.9, 1.2), (4.6, 0.3)
    const double p[3][2] = {{4.3, 1.2}, {4.9, 1.2}, {4.6, 0.3}};
    bool inside = false;
    double nearest = HUGE_VAL;
    for (int i = 0; i < 3; i++) {
        int j = (i + 1) % 3;
        double ax = p[i][0], ay = p[i][1], bx = p[j][0], by = p[j][1];
        if (((ay > y) != (by > y)) && x < ax + (y - ay) * (bx - ax) / (by - ay)) inside = !inside;
        double ex = bx - ax, ey = by - ay, l2 = ex * ex + ey * ey;
        double s = std::fmin(1.0, std::fmax(0.0, ((x - ax) * ex + (y - ay) * ey) / l2));
        nearest = std::fmin(nearest, std::hypot(x - ax - s * ex, y - ay - s * ey));
    }
    return inside ? -nearest : nearest;
}

static bool clear(double x, double y) {
    return std::hypot(x - 1.5, y - 0.5) - 0.3 > RADIUS && box(3.0, -1.2, 3.4, -0.3, x, y) > RADIUS &&
           triangle(x, y) > RADIUS;
}

static Model::state_type full(const ob::State *state) {
    double values[A::dimension];
    A::read(state, values);
    return A::configurations(MODEL, values);
}

class Counting : public oc::StatePropagator {
public:
    Counting(const oc::SpaceInformationPtr &si, oc::StatePropagatorPtr inner)
        : oc::StatePropagator(si), inner_(inner) {}
    void propagate(const ob::State *s, const oc::Control *c, double d, ob::State *r) const override {
        ++count;
        inner_->propagate(s, c, d, r);
    }
    mutable std::atomic<long> count{0};
private:
    oc::StatePropagatorPtr inner_;
};

class Front : public ob::ProjectionEvaluator {
public:
    explicit Front(const ob::StateSpace *space) : ob::ProjectionEvaluator(space) {}
    unsigned int getDimension() const override { return 2; }
    void defaultCellSizes() override { cellSizes_ = {6.8 / 20, 2.4 / 20}; }
    void project(const ob::State *state, Eigen::Ref<Eigen::VectorXd> out) const override {
        double values[A::dimension];
        A::read(state, values);
        out(0) = values[0];
        out(1) = values[1];
    }
};

class Goal : public ob::GoalRegion {
public:
    explicit Goal(const ob::SpaceInformationPtr &si) : ob::GoalRegion(si) { setThreshold(1e-9); }
    double distanceGoal(const ob::State *state) const override {
        auto y = full(state);
        return std::hypot(y[0] - 5.6, y[1]);
    }
};

int main(int argc, char **argv) {
    const char *planner = argc > 1 ? argv[1] : "kpiece";
    double limit = argc > 2 ? std::atof(argv[2]) : 10.0;
    ompl::msg::setLogLevel(ompl::msg::LOG_ERROR);
    ompl::RNG::setSeed(1);
    auto space = A::so2_state_space();
    space->registerDefaultProjection(std::make_shared<Front>(space.get()));
    oc::SimpleSetup ss(A::control_space(space));
    auto si = ss.getSpaceInformation();
    auto counting = std::make_shared<Counting>(si, A::so2_state_propagator(si, MODEL, 0.025));
    ss.setStatePropagator(counting);
    ss.setStateValidityChecker([si](const ob::State *s) {
        if (!si->satisfiesBounds(s)) return false;
        auto y = full(s);
        double length = std::hypot(y[3] - y[6], y[4] - y[7]);  // x_front - x_rear, y_front - y_rear
        return clear(y[3], y[4]) && clear(y[6], y[7]) && length >= 0.45 + 1e-4 && length <= 0.55 - 1e-4;
    });
    si->setPropagationStepSize(0.1);
    si->setMinMaxControlDuration(2, 10);
    ob::ScopedState<> start(space);
    const double values[A::dimension] = {0.25, 0.0, 0.0, -0.25, 0.0, 0.0};
    A::write(values, start.get());
    ss.setStartState(start);
    ss.setGoal(std::make_shared<Goal>(si));
    if (std::strcmp(planner, "rrt") == 0)
        ss.setPlanner(std::make_shared<oc::RRT>(si));
    else
        ss.setPlanner(std::make_shared<oc::KPIECE1>(si));
    ss.setup();
    std::clock_t began = std::clock();
    ss.solve(limit);
    double cpu = double(std::clock() - began) / CLOCKS_PER_SEC;
    std::printf("%ld %.6f\n", counting->count.load(), cpu);
    return 0;
}
"""


def hand_built(folder: Path) -> Path:
    """The program, compiled against the adapter the CLI generates from the scenario's bounds."""
    from dcml.planning import cpp_engine

    out = folder / "gen"
    subprocess.run(
        [sys.executable, "-m", "dcml.cli.main", "generate", str(ROOT / "examples" / "bart.dcml"), "--target", "cpp",
         "--with", "ompl", "--scenario", str(BART), "-o", str(out)],
        check=True, capture_output=True,
    )  # fmt: skip
    (out / "main.cpp").write_text(PROGRAM, encoding="utf-8")
    binary = folder / "hand-built"
    command = [*cpp_engine.compiler(), "-std=c++17", "-O2", "-ffp-contract=off", *cpp_engine.include_flags()]
    subprocess.run([*command, "-o", str(binary), str(out / "main.cpp"), "-lompl"], check=True)
    return binary


def engine_run(planner: str, limit: float) -> tuple[int, float]:
    from dcml.jobs.plan import load
    from dcml.planning import cpp_engine
    from dcml.planning.propagator import StatePropagator
    from dcml.planning.solve import MARGIN
    from dcml.scenario import plan_binding

    text = BART.read_text(encoding="utf-8").replace("tolerance = 0.35", "tolerance = 1e-9")
    text = text.replace('file = "bart.dcml"', f'file = "{(BART.parent / "bart.dcml").as_posix()}"')
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "bart.toml"
        path.write_text(text, encoding="utf-8")
        scenario, model = load(path)
    problem = plan_binding.bind_plan(scenario, model)
    stepper = StatePropagator(problem, "native", margin=MARGIN)
    cpp_engine.library()  # built before the clock starts
    began = time.process_time()
    cpp_engine.solve(problem, stepper, planner, limit, seed=1)
    return stepper.count, time.process_time() - began


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--time", type=float, default=10.0, help="seconds per run (default 10)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        binary = hand_built(Path(folder))
        print(f"{'planner':8} {'engine props/CPU s':>20} {'hand-built props/CPU s':>24} {'ratio':>7}")
        for planner in ("kpiece", "rrt"):
            count, cpu = engine_run(planner, args.time)
            done = subprocess.run([str(binary), planner, str(args.time)], capture_output=True, text=True, check=True)
            theirs, their_cpu = done.stdout.split()
            ours, hand = count / cpu, int(theirs) / float(their_cpu)
            print(f"{planner:8} {ours:20,.0f} {hand:24,.0f} {ours / hand:7.2f}", flush=True)


if __name__ == "__main__":
    main()
