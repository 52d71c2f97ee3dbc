// The C++ engine's planner: a whole plan against the system's OMPL (libompl-dev), fixed C++ for every
// model and scenario. Everything model-specific arrives as data in a `dcml_cpp_problem_t` filled by
// `dcml.planning.cpp_engine`: the state space's bounds, periodic flags and weights, the actions' bounds,
// the start, the goal, the planner's options — and the planner's step and validity judge as the
// function pointers of the native checker (`dcml_plan_step` / `dcml_plan_valid` of validity.c over its
// `dcml_plan_t` rules, the model library's `dcml_propagate` inside), so that a propagation here is the
// very computation of the Python engine's native path and the independent check applies unchanged.
//
// The state space is a compound one: a periodic differential configuration is an SO2 subspace (its
// range mapped onto (-pi, pi]), the others one real vector of their values times their weights; each
// subspace's weight is its configuration's distance weight (per unit of the configuration), and the
// distance is the wheel's (WeightedCompound). With
// `timed`, a last subspace holds the elapsed time, weight 0 (out of the distance), which SST's cost
// (the time between a motion's end states) reads.

#include <ompl/base/Goal.h>
#include <ompl/base/OptimizationObjective.h>
#include <ompl/base/PlannerData.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProjectionEvaluator.h>
#include <ompl/base/goals/GoalSampleableRegion.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/spaces/SO2StateSpace.h>
#include <ompl/control/PathControl.h>
#include <ompl/control/SimpleSetup.h>
#include <ompl/control/StatePropagator.h>
#include <ompl/control/planners/est/EST.h>
#include <ompl/control/planners/kpiece/KPIECE1.h>
#include <ompl/control/planners/pdst/PDST.h>
#include <ompl/control/planners/rrt/RRT.h>
#include <ompl/control/planners/sst/SST.h>
#include <ompl/control/planners/syclop/GridDecomposition.h>
#include <ompl/control/planners/syclop/SyclopEST.h>
#include <ompl/control/planners/syclop/SyclopRRT.h>
#include <ompl/control/spaces/RealVectorControlSpace.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace ob = ompl::base;
namespace oc = ompl::control;

extern "C" {
typedef int (*dcml_step_t)(const void *rules, const double *z, const double *u, double dt, long substeps,
                           double margin, double *traj);
typedef int (*dcml_valid_t)(const void *rules, const double *y, double margin);
typedef void (*dcml_propagate_t)(const double *p, long n_states, const double *X0, const double *U, int per_step,
                                 double dt, long steps, int method, int keep, double *out);
// Polled while planning (from a thread of OMPL's): nonzero stops the planner.
typedef int (*dcml_poll_t)(long propagations);

// The plan asked, as data (its ctypes twin: cpp_engine.Problem).
typedef struct {
    const void *rules;        // the native checker's dcml_plan_t
    dcml_step_t step;         // dcml_plan_step
    dcml_valid_t valid;       // dcml_plan_valid
    dcml_propagate_t propagate;  // the model library's dcml_propagate (0 steps: the configurations projected)
    const double *p;          // the parameters' values
    int32_t nx, nd, m, method;
    const int32_t *diff;      // nd: the differential configurations' indices
    const double *low, *high; // nd: their bounds (a periodic one's range)
    const int32_t *periodic;  // nd
    const double *weight;     // nd: distance weight per unit of the configuration
    const double *ulow, *uhigh;  // m: the actions' bounds
    const double *start;      // nd
    int32_t ngoal;
    const int32_t *goal_index;   // into every configuration
    const int32_t *goal_position;  // into the differential ones, -1 for an algebraic one
    const double *goal_value, *goal_period;  // period 0: not periodic
    const double *goal_tolerance;  // its own tolerance, NaN: none (in the ball / the angle window)
    double tolerance, heading_tolerance;
    int32_t proj_x, proj_y;   // configurations (any) KPIECE/EST/PDST grow their trees over
    double cell_x, cell_y;
    double step_size;         // propagation step [s]
    int32_t min_steps, max_steps, substeps;
    double margin;
    int32_t planner;          // 0 kpiece, 1 rrt, 2 est, 3 sst, 4 pdst, 5 syclop-rrt, 6 syclop-est
    double goal_bias;         // NaN: the planner's default
    double time_limit;        // [s]
    int64_t seed;             // < 0: none
    int32_t timed;            // elapsed time as an extra state (SST's time cost)
    int32_t grid;             // Syclop: cells per side of its grid over the area
    int32_t plane_x, plane_y; // Syclop: the differential configurations (positions) of the robot's x and y
    double area_x0, area_y0, area_x1, area_y1;  // Syclop: the grid's rectangle (the workspace)
    int32_t free_samples;     // Syclop: states sampled for the regions' free volume
    dcml_poll_t poll;
    double poll_period;       // [s]
} dcml_cpp_problem_t;

long dcml_cpp_problem_size(void) { return (long)sizeof(dcml_cpp_problem_t); }
}

namespace {

const double PI = 3.14159265358979323846;
// RealVectorStateSpace::satisfiesBounds's slack, as the Python engine's own bounds check
const double EPS = std::numeric_limits<double>::epsilon();

struct Result {
    std::string status, error;
    int exact = 0, found = 0;
    double time = 0.0;
    long propagations = 0;
    std::vector<double> controls, durations, states, vertices;
    std::vector<int64_t> edges;
};

// Values of the differential configurations <-> OMPL's compound state: the plain ones in the first
// subspace (a real vector, each value times its weight, so that its Euclidean distance is the weighted
// one), each periodic one an SO2 subspace of its own after it, the elapsed time (`timed`) the last.
struct Mapping {
    const dcml_cpp_problem_t *c;
    int nplain = 0, nangles = 0;
    std::vector<int> sub, slot;         // per configuration: its subspace, its place in the real vector
    std::vector<double> centre, scale;  // periodic: so2 = remainder((v - centre) * scale, 2 pi); plain: v * scale

    explicit Mapping(const dcml_cpp_problem_t *problem)
      : c(problem), sub(problem->nd), slot(problem->nd), centre(problem->nd), scale(problem->nd)
    {
        for (int k = 0; k < c->nd; k++)
            if (!c->periodic[k]) slot[k] = nplain++;
        for (int k = 0; k < c->nd; k++) {
            centre[k] = 0.5 * (c->low[k] + c->high[k]);
            if (c->periodic[k]) {
                sub[k] = (nplain > 0) + nangles++;
                scale[k] = 2.0 * PI / (c->high[k] - c->low[k]);
            } else {
                sub[k] = 0;
                scale[k] = c->weight[k] > 0 ? c->weight[k] : 1.0;  // a weight of 0 would lose the value
            }
        }
    }
    int clock() const { return (nplain > 0) + nangles; }
    void read(const ob::State *state, double *z) const
    {
        const auto *s = state->as<ob::CompoundState>();
        const double *plain = nplain > 0 ? s->as<ob::RealVectorStateSpace::StateType>(0)->values : nullptr;
        for (int k = 0; k < c->nd; k++)
            z[k] = c->periodic[k] ? centre[k] + s->as<ob::SO2StateSpace::StateType>(sub[k])->value / scale[k]
                                  : plain[slot[k]] / scale[k];
    }
    void write(const double *z, ob::State *state) const
    {
        auto *s = state->as<ob::CompoundState>();
        double *plain = nplain > 0 ? s->as<ob::RealVectorStateSpace::StateType>(0)->values : nullptr;
        for (int k = 0; k < c->nd; k++) {
            if (c->periodic[k])
                s->as<ob::SO2StateSpace::StateType>(sub[k])->value =
                    std::remainder((z[k] - centre[k]) * scale[k], 2.0 * PI);
            else
                plain[slot[k]] = z[k] * scale[k];
        }
    }
    double &elapsed(ob::State *state) const
    {
        return state->as<ob::CompoundState>()->as<ob::RealVectorStateSpace::StateType>(clock())->values[0];
    }
    double elapsed(const ob::State *state) const
    {
        return state->as<ob::CompoundState>()->as<ob::RealVectorStateSpace::StateType>(clock())->values[0];
    }
    // Every configuration (algebraic ones computed) from the differential ones.
    void full(const double *z, double *y) const
    {
        std::vector<double> x(c->nx > 0 ? c->nx : 1, 0.0), u(c->m > 0 ? c->m : 1, 0.0);
        for (int k = 0; k < c->nd; k++) x[c->diff[k]] = z[k];
        c->propagate(c->p, 1, x.data(), u.data(), 0, 0.0, 0, c->method, 0, y);
    }
};

class Propagator : public oc::StatePropagator {
  public:
    Propagator(const oc::SpaceInformationPtr &si, const Mapping &map, std::atomic<long> &count)
      : oc::StatePropagator(si), map_(map), c_(map.c), count_(count), z_(c_->nd), u_(c_->m > 0 ? c_->m : 1),
        traj_(static_cast<std::size_t>(c_->nx) * (c_->substeps + 1))
    {
    }
    void propagate(const ob::State *state, const oc::Control *control, double duration,
                   ob::State *result) const override
    {
        count_.fetch_add(1, std::memory_order_relaxed);
        map_.read(state, z_.data());  // all of state first: OMPL may pass result as state
        double before = c_->timed ? map_.elapsed(state) : 0.0;
        const double *values = control->as<oc::RealVectorControlSpace::ControlType>()->values;
        for (int j = 0; j < c_->m; j++) u_[j] = values[j];
        int refused = c_->step(c_->rules, z_.data(), u_.data(), duration, c_->substeps, c_->margin, traj_.data());
        const double *end = traj_.data() + static_cast<std::size_t>(c_->substeps) * c_->nx;
        for (int k = 0; k < c_->nd; k++)  // a refused substep: NaN, which the validity checker refuses
            z_[k] = refused ? std::numeric_limits<double>::quiet_NaN() : end[c_->diff[k]];
        map_.write(z_.data(), result);
        if (c_->timed) map_.elapsed(result) = before + duration;
    }
    bool canPropagateBackward() const override { return false; }

  private:
    const Mapping &map_;
    const dcml_cpp_problem_t *c_;
    std::atomic<long> &count_;
    mutable std::vector<double> z_, u_, traj_;
};

// Whether the differential configurations z are allowed: finite, within their bounds (with the slack of
// OMPL's own check), and by the native checker's rules on every configuration (y: room for them).
bool allowed(const Mapping &map, const double *z, double *y)
{
    const dcml_cpp_problem_t *c = map.c;
    for (int k = 0; k < c->nd; k++) {
        double v = z[k];
        if (!std::isfinite(v)) return false;
        if (!c->periodic[k] && !(v >= c->low[k] - EPS && v <= c->high[k] + EPS)) return false;
    }
    map.full(z, y);
    return c->valid(c->rules, y, c->margin) == 0;
}

class Validity : public ob::StateValidityChecker {
  public:
    Validity(const ob::SpaceInformationPtr &si, const Mapping &map)
      : ob::StateValidityChecker(si), map_(map), c_(map.c), z_(c_->nd), y_(c_->nx > 0 ? c_->nx : 1)
    {
    }
    bool isValid(const ob::State *state) const override
    {
        map_.read(state, z_.data());
        return allowed(map_, z_.data(), y_.data());
    }

  private:
    const Mapping &map_;
    const dcml_cpp_problem_t *c_;
    mutable std::vector<double> z_, y_;
};

// PlanningProblem.goal_distance over the full configuration: the Euclidean distance over the goal's
// plain configurations without their own tolerance, the largest of the angles' differences (scaled by
// tolerance / heading_tolerance) and of each own-tolerance one's (scaled by tolerance / its own).
double goal_distance(const dcml_cpp_problem_t *c, const double *y)
{
    double plain = 0.0, worst = 0.0;
    for (int g = 0; g < c->ngoal; g++) {
        double d = y[c->goal_index[g]] - c->goal_value[g];
        double period = c->goal_period[g];
        if (period > 0) d = std::remainder(d, period);
        double own = c->goal_tolerance[g];
        if (!std::isnan(own))
            worst = std::fmax(worst, std::fabs(d) * c->tolerance / own);
        else if (period > 0)
            worst = std::fmax(worst, std::fabs(d) * c->tolerance / c->heading_tolerance);
        else
            plain += d * d;
    }
    return std::fmax(std::sqrt(plain), worst);
}

class Goal : public ob::GoalSampleableRegion {
  public:
    Goal(const ob::SpaceInformationPtr &si, const Mapping &map)
      : ob::GoalSampleableRegion(si), map_(map), c_(map.c), z_(c_->nd), y_(c_->nx > 0 ? c_->nx : 1),
        sampler_(si->allocStateSampler())
    {
        setThreshold(c_->tolerance);
        sampleable_ = c_->ngoal > 0;
        for (int g = 0; g < c_->ngoal; g++) sampleable_ = sampleable_ && c_->goal_position[g] >= 0;
    }
    double distanceGoal(const ob::State *state) const override
    {
        map_.read(state, z_.data());
        map_.full(z_.data(), y_.data());
        return goal_distance(c_, y_.data());
    }
    void sampleGoal(ob::State *state) const override
    {
        sampler_->sampleUniform(state);
        map_.read(state, z_.data());
        for (int g = 0; g < c_->ngoal; g++) {
            int k = c_->goal_position[g];
            double own = c_->goal_tolerance[g];
            double width = !std::isnan(own) ? own
                         : c_->goal_period[g] > 0 ? c_->heading_tolerance
                                                  : c_->tolerance / std::sqrt(static_cast<double>(c_->ngoal));
            double v = c_->goal_value[g] + rng_.uniformReal(-0.99 * width, 0.99 * width);
            z_[k] = c_->periodic[k] ? v : std::fmin(c_->high[k], std::fmax(c_->low[k], v));
        }
        map_.write(z_.data(), state);
    }
    unsigned int maxSampleCount() const override { return sampleable_ ? 0x7fffffffu : 0u; }
    bool couldSample() const override { return sampleable_; }

  private:
    const Mapping &map_;
    const dcml_cpp_problem_t *c_;
    mutable std::vector<double> z_, y_;
    ob::StateSamplerPtr sampler_;
    mutable ompl::RNG rng_;
    bool sampleable_;
};

// The robot's place in the plane (any two configurations, algebraic ones computed).
class Plane : public ob::ProjectionEvaluator {
  public:
    Plane(const ob::StateSpace *space, const Mapping &map)
      : ob::ProjectionEvaluator(space), map_(map), c_(map.c), z_(c_->nd), y_(c_->nx > 0 ? c_->nx : 1)
    {
    }
    unsigned int getDimension() const override { return 2; }
    void defaultCellSizes() override { cellSizes_ = {c_->cell_x, c_->cell_y}; }
    void project(const ob::State *state, Eigen::Ref<Eigen::VectorXd> projection) const override
    {
        map_.read(state, z_.data());
        map_.full(z_.data(), y_.data());
        projection(0) = y_[c_->proj_x];
        projection(1) = y_[c_->proj_y];
    }

  private:
    const Mapping &map_;
    const dcml_cpp_problem_t *c_;
    mutable std::vector<double> z_, y_;
};

// Syclop's workspace decomposition: a grid of `grid` x `grid` cells over the area, a state's region
// that of its (x, y) (kept inside the area: OMPL's grid has no region outside it), and a state sampled
// in a region as the state sampler's with x and y replaced (within their own bounds).
class Cells : public oc::GridDecomposition {
  public:
    Cells(const Mapping &map, const ob::RealVectorBounds &area)
      : oc::GridDecomposition(map.c->grid, 2, area), map_(map), c_(map.c), z_(c_->nd)
    {
    }
    void project(const ob::State *state, std::vector<double> &coord) const override
    {
        map_.read(state, z_.data());
        coord.resize(2);
        coord[0] = inside(z_[c_->plane_x], 0);
        coord[1] = inside(z_[c_->plane_y], 1);
    }
    void sampleFullState(const ob::StateSamplerPtr &sampler, const std::vector<double> &coord,
                         ob::State *state) const override
    {
        sampler->sampleUniform(state);
        map_.read(state, z_.data());
        int k[2] = {c_->plane_x, c_->plane_y};
        for (int i = 0; i < 2; i++) z_[k[i]] = std::fmin(c_->high[k[i]], std::fmax(c_->low[k[i]], coord[i]));
        map_.write(z_.data(), state);
    }

  private:
    double inside(double v, int i) const
    {
        double lo = getBounds().low[i], hi = getBounds().high[i];
        return std::fmin(hi - 1e-9 * (hi - lo), std::fmax(lo, v));
    }
    const Mapping &map_;
    const dcml_cpp_problem_t *c_;
    mutable std::vector<double> z_;
};

// SST's cost with `timed`: the elapsed time between a motion's ends.
class Elapsed : public ob::OptimizationObjective {
  public:
    Elapsed(const ob::SpaceInformationPtr &si, const Mapping &map) : ob::OptimizationObjective(si), map_(map)
    {
        description_ = "elapsed time";
    }
    ob::Cost stateCost(const ob::State *) const override { return identityCost(); }
    ob::Cost motionCost(const ob::State *s1, const ob::State *s2) const override
    {
        return ob::Cost(map_.elapsed(s2) - map_.elapsed(s1));
    }

  private:
    const Mapping &map_;
};

// The planners' distance, the one rule of both engines (the Python wheel's is OMPL's own
// CompoundStateSpace::distance over the same layout): the weighted Euclidean distance over the plain
// configurations (the first subspace holds each value times its weight) plus, for each periodic one,
// its weight times its difference the short way round. OMPL's compound distance computes exactly this;
// it is written out inline for the layout Mapping gives (rather than through each subspace's virtual
// distance) because RRT's nearest-neighbour search is most of its time.
class WeightedCompound : public ob::CompoundStateSpace {
  public:
    WeightedCompound(int nplain, int nangles) : nplain_(nplain), nangles_(nangles) {}
    double distance(const ob::State *a, const ob::State *b) const override
    {
        const auto *s1 = a->as<ob::CompoundState>();
        const auto *s2 = b->as<ob::CompoundState>();
        double sum = 0.0, angles = 0.0;
        int first = 0;
        if (nplain_ > 0) {
            const double *p = s1->as<ob::RealVectorStateSpace::StateType>(0)->values;
            const double *q = s2->as<ob::RealVectorStateSpace::StateType>(0)->values;
            for (int i = 0; i < nplain_; i++) sum += (p[i] - q[i]) * (p[i] - q[i]);
            first = 1;
        }
        for (int i = first; i < first + nangles_; i++) {
            double d = std::fabs(s1->as<ob::SO2StateSpace::StateType>(i)->value -
                                 s2->as<ob::SO2StateSpace::StateType>(i)->value);
            angles += (d > PI ? 2.0 * PI - d : d) * weights_[i];  // as SO2StateSpace::distance, weighted
        }
        return std::sqrt(sum) + angles;  // the clock (timed), if any, is out of the distance
    }

  private:
    int nplain_, nangles_;
};

ob::StateSpacePtr state_space(const dcml_cpp_problem_t *c)
{
    Mapping map(c);
    auto space = std::make_shared<WeightedCompound>(map.nplain, map.nangles);
    if (map.nplain > 0) {
        auto plain = std::make_shared<ob::RealVectorStateSpace>(map.nplain);
        ob::RealVectorBounds bounds(map.nplain);
        for (int k = 0; k < c->nd; k++)
            if (!c->periodic[k]) {
                bounds.setLow(map.slot[k], c->low[k] * map.scale[k]);
                bounds.setHigh(map.slot[k], c->high[k] * map.scale[k]);
            }
        plain->setBounds(bounds);
        space->addSubspace(plain, 1.0);
    }
    for (int k = 0; k < c->nd; k++)
        if (c->periodic[k])  // an angle's distance a, in the configuration's units a / scale, weighed
            space->addSubspace(std::make_shared<ob::SO2StateSpace>(), c->weight[k] / map.scale[k]);
    if (c->timed) {
        auto clock = std::make_shared<ob::RealVectorStateSpace>(1);
        clock->setBounds(0.0, 1e12);
        space->addSubspace(clock, 0.0);
    }
    space->lock();
    return space;
}

void plan(const dcml_cpp_problem_t *c, Result &out)
{
    ompl::msg::setLogLevel(ompl::msg::LOG_NONE);  // "seeding after random numbers were drawn": expected here
    if (c->seed >= 0) ompl::RNG::setSeed(static_cast<std::uint_fast32_t>(c->seed));  // every plan: repeatable
    ompl::msg::setLogLevel(ompl::msg::LOG_ERROR);
    Mapping map(c);
    ob::StateSpacePtr space = state_space(c);
    int m = c->m > 0 ? c->m : 1;
    auto controls = std::make_shared<oc::RealVectorControlSpace>(space, m);
    ob::RealVectorBounds ubounds(m);
    for (int j = 0; j < m; j++) {
        ubounds.setLow(j, c->m > 0 ? c->ulow[j] : 0.0);
        ubounds.setHigh(j, c->m > 0 ? c->uhigh[j] : 0.0);
    }
    controls->setBounds(ubounds);
    oc::SimpleSetup setup(controls);
    oc::SpaceInformationPtr si = setup.getSpaceInformation();
    std::atomic<long> count{0};
    space->registerDefaultProjection(std::make_shared<Plane>(space.get(), map));
    setup.setStatePropagator(std::make_shared<Propagator>(si, map, count));
    setup.setStateValidityChecker(std::make_shared<Validity>(si, map));
    si->setPropagationStepSize(c->step_size);
    si->setMinMaxControlDuration(c->min_steps, c->max_steps);
    auto goal = std::make_shared<Goal>(si, map);
    ob::ScopedState<> start(space);
    map.write(c->start, start.get());
    if (c->timed) map.elapsed(start.get()) = 0.0;
    setup.addStartState(start);
    setup.setGoal(goal);
    ob::PlannerPtr planner;
    double bias = c->goal_bias;
    switch (c->planner) {
    case 0: { auto p = std::make_shared<oc::KPIECE1>(si); if (!std::isnan(bias)) p->setGoalBias(bias); planner = p; break; }
    case 1: { auto p = std::make_shared<oc::RRT>(si); if (!std::isnan(bias)) p->setGoalBias(bias); planner = p; break; }
    case 2: { auto p = std::make_shared<oc::EST>(si); if (!std::isnan(bias)) p->setGoalBias(bias); planner = p; break; }
    case 3: { auto p = std::make_shared<oc::SST>(si); if (!std::isnan(bias)) p->setGoalBias(bias); planner = p; break; }
    case 4: { auto p = std::make_shared<oc::PDST>(si); if (!std::isnan(bias)) p->setGoalBias(bias); planner = p; break; }
    case 5: case 6: {  // Syclop: its own goal-directed leads, no goal bias
        ob::RealVectorBounds area(2);
        area.setLow(0, c->area_x0); area.setHigh(0, c->area_x1);
        area.setLow(1, c->area_y0); area.setHigh(1, c->area_y1);
        auto cells = std::make_shared<Cells>(map, area);
        std::shared_ptr<oc::Syclop> p;
        if (c->planner == 5) p = std::make_shared<oc::SyclopRRT>(si, cells);
        else p = std::make_shared<oc::SyclopEST>(si, cells);
        if (c->free_samples > 0) p->setNumFreeVolumeSamples(c->free_samples);
        planner = p;
        break;
    }
    default: out.error = "unknown planner code"; return;
    }
    setup.setPlanner(planner);
    if (c->timed) setup.getProblemDefinition()->setOptimizationObjective(std::make_shared<Elapsed>(si, map));
    setup.setup();
    auto began = std::chrono::steady_clock::now();
    dcml_poll_t poll = c->poll;
    ob::PlannerTerminationCondition polled(
        [poll, &count]() { return poll != nullptr && poll(count.load(std::memory_order_relaxed)) != 0; },
        c->poll_period);
    ob::PlannerTerminationCondition ptc =
        ob::plannerOrTerminationCondition(ob::timedPlannerTerminationCondition(c->time_limit), polled);
    // asked to stop before it starts (the polling thread's first look may come after a quick solution)
    bool early = poll != nullptr && poll(0) != 0;
    ob::PlannerStatus status = early ? ob::PlannerStatus(ob::PlannerStatus::TIMEOUT) : setup.solve(ptc);
    polled.terminate();
    out.time = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
    out.status = status.asString();
    // Syclop reports its best approximate path as EXACT_SOLUTION too: the problem definition knows
    out.exact = status == ob::PlannerStatus::EXACT_SOLUTION && !setup.getProblemDefinition()->hasApproximateSolution();
    out.found = setup.haveSolutionPath();
    out.propagations = count.load();
    std::vector<double> z(c->nd);
    if (out.found) {
        oc::PathControl &path = setup.getSolutionPath();
        for (std::size_t i = 0; i < path.getControlCount(); i++) {
            const double *u = path.getControl(i)->as<oc::RealVectorControlSpace::ControlType>()->values;
            for (int j = 0; j < c->m; j++) out.controls.push_back(u[j]);
            out.durations.push_back(path.getControlDuration(i));
        }
        oc::PathControl dense(path);
        dense.interpolate();
        for (std::size_t i = 0; i < dense.getStateCount(); i++) {
            map.read(dense.getState(i), z.data());
            out.states.insert(out.states.end(), z.begin(), z.end());
        }
    }
    ob::PlannerData data(si);
    setup.getPlannerData(data);
    for (unsigned int i = 0; i < data.numVertices(); i++) {
        map.read(data.getVertex(i).getState(), z.data());
        out.vertices.insert(out.vertices.end(), z.begin(), z.end());
        std::vector<unsigned int> to;
        data.getEdges(i, to);
        for (unsigned int j : to) {
            out.edges.push_back(i);
            out.edges.push_back(j);
        }
    }
}

}  // namespace

extern "C" {

// Plan; NULL only when out of memory. An error (an exception of OMPL's) is the result's `error`.
void *dcml_cpp_plan(const dcml_cpp_problem_t *problem)
{
    Result *out = new (std::nothrow) Result();
    if (out == nullptr) return nullptr;
    try {
        plan(problem, *out);
    } catch (const std::exception &e) {
        out->error = e.what();
        if (out->error.empty()) out->error = "OMPL failed";
    } catch (...) {
        out->error = "OMPL failed";
    }
    return out;
}

// sizes: controls (count), states (count), vertices (count), edges (pairs), propagations, exact, found.
void dcml_cpp_sizes(const void *result, long *sizes, double *time)
{
    const Result *r = static_cast<const Result *>(result);
    sizes[0] = static_cast<long>(r->durations.size());
    sizes[1] = r->states.empty() ? 0 : static_cast<long>(r->states.size());
    sizes[2] = static_cast<long>(r->vertices.size());
    sizes[3] = static_cast<long>(r->edges.size() / 2);
    sizes[4] = r->propagations;
    sizes[5] = r->exact;
    sizes[6] = r->found;
    *time = r->time;
}

const char *dcml_cpp_status(const void *result) { return static_cast<const Result *>(result)->status.c_str(); }
const char *dcml_cpp_error(const void *result) { return static_cast<const Result *>(result)->error.c_str(); }

// Copy the numbers out (each buffer as long as dcml_cpp_sizes says; states and vertices: values, nd each).
void dcml_cpp_copy(const void *result, double *controls, double *durations, double *states, double *vertices,
                   int64_t *edges)
{
    const Result *r = static_cast<const Result *>(result);
    std::copy(r->controls.begin(), r->controls.end(), controls);
    std::copy(r->durations.begin(), r->durations.end(), durations);
    std::copy(r->states.begin(), r->states.end(), states);
    std::copy(r->vertices.begin(), r->vertices.end(), vertices);
    std::copy(r->edges.begin(), r->edges.end(), edges);
}

void dcml_cpp_free(void *result) { delete static_cast<Result *>(result); }

// The goal distance of a full configuration (for the tests' comparison with PlanningProblem.goal_distance).
double dcml_cpp_goal_distance(const dcml_cpp_problem_t *problem, const double *y) { return goal_distance(problem, y); }

// The planners' distance between the differential configurations a and b, through OMPL states of the
// engine's space (for the tests' comparison with the Python wheel's state space); -1 on an error.
double dcml_cpp_distance(const dcml_cpp_problem_t *problem, const double *a, const double *b)
{
    try {
        Mapping map(problem);
        ob::StateSpacePtr space = state_space(problem);
        ob::ScopedState<> first(space), second(space);
        map.write(a, first.get());
        map.write(b, second.get());
        return space->distance(first.get(), second.get());
    } catch (...) {
        return -1.0;
    }
}

// Whether the differential configurations z are allowed by the engine's validity checker (1) or not (0),
// through an OMPL state of its space (for the tests' comparison with PlanningProblem.valid).
int dcml_cpp_valid(const dcml_cpp_problem_t *problem, const double *z)
{
    try {
        Mapping map(problem);
        ob::StateSpacePtr space = state_space(problem);
        ob::ScopedState<> state(space);
        map.write(z, state.get());
        std::vector<double> back(problem->nd), y(problem->nx > 0 ? problem->nx : 1);
        map.read(state.get(), back.data());
        return allowed(map, back.data(), y.data()) ? 1 : 0;
    } catch (...) {
        return -1;
    }
}
}
