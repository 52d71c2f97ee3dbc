"""The cpp target's OMPL adapter (`dcml generate --target cpp --with ompl`): `<stem>_ompl.hpp`.

Beside `<stem>.hpp`, one header that makes each model a system for OMPL's control-based planners
(OMPL 1.5's `ompl/control/ODESolver.h`, on Boost.Odeint). Per model class `M` it specialises
`dcml_ompl::Adapter<M>` (a template declared once, so the adapters of several documents go into one
program) with static members:

- `dimension`, `DIFFERENTIAL` (the OMPL state's i-th value is `y[DIFFERENTIAL[i]]`), `NAMES`;
- `LOW`/`HIGH` (per differential configuration), `U_LOW`/`U_HIGH` (per action): the planner's limits,
  the model's unless a scenario gives others (`--scenario S.toml`: its `[plan.bounds]`, `[plan.actions]`
  and `workspace`, which bounds the plot's x and y), so a model without limits on its positions plans
  in the scenario's world; `PERIODIC`, `CENTRE`, `SCALE`: an angle's place in SO(2);
- `state_space()`: a `RealVectorStateSpace` over the differential configurations within `LOW`/`HIGH`
  (a periodic configuration's range) and their names; `control_space(space)`: a
  `RealVectorControlSpace` over the actions within `U_LOW`/`U_HIGH`;
- `so2_state_space()`: a compound space instead, a periodic configuration as an `SO2StateSpace`
  (its value `remainder((y - CENTRE) * SCALE, 2 pi)`), each other one a bounded real line;
  `read(state, values)` / `write(values, state)` between its states and the configurations' values,
  `so2_state_propagator<Solver>(si, model, step)` its propagator (the same ODE, through SO(2));
- `configurations(model, state)`: the whole configuration vector of a state, the algebraic
  configurations computed by the model's `project`;
- `ode(model)`: an `ODESolver::ODE` (the control's values are the actions; the model, copied into
  the function, carries the parameters); `post_propagation(model, clamp)`: wraps the periodic
  configurations by the model's own formula and, with `clamp`, clamps the others into their limits;
  `state_propagator<Solver>(si, model, step, clamp)`: both, through `ODESolver::getStatePropagator`,
  with `ompl::control::ODEBasicSolver<>` (RK4) unless another solver is named
  (`ODEAdaptiveSolver<>`).

Clamping is off by default: a clamped state is one the model cannot reach, so a planner's path
would no longer be a trajectory of the model; a validity checker calling `si->satisfiesBounds`
rejects states outside the limits instead. Every action and differential configuration needs
limits: generation refuses, naming each one without, before anything is written.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING

from . import GenerationError
from .cpp import header_stem, opening
from .doc_text import c_block
from .emitter import Generation, Unit, indent

if TYPE_CHECKING:
    from ..language.syntax import Decl

ADAPTER = "ompl"


def emit(units: list[Unit], ctx: Generation, limits: dict[str, tuple[float, float]] | None = None) -> dict[str, str]:
    """{`<stem>_ompl.hpp`: text}; GenerationError when a model lacks a limit (`limits`: a scenario's, by
    the name of a configuration or action, over the model's) or anything to plan."""
    limits = limits or {}
    for unit in units:
        _check(unit, limits)
    stem = header_stem(units, ctx)
    guard = f"DCML_{stem.upper()}_OMPL_HPP"
    out = opening(
        ctx,
        guard,
        *c_block([f"OMPL adapters of the models of {stem}.hpp (see dcml_ompl::Adapter below)."]),
        f'#include "{stem}.hpp"',
        "",
        "#include <algorithm>",
        "#include <array>",
        "#include <cmath>",
        "#include <cstddef>",
        "#include <memory>",
        "#include <vector>",
        "",
        "#include <ompl/base/spaces/RealVectorStateSpace.h>",
        "#include <ompl/base/spaces/SO2StateSpace.h>",
        "#include <ompl/control/ODESolver.h>",
        "#include <ompl/control/spaces/RealVectorControlSpace.h>",
        "",
        "namespace dcml_ompl {",
        "",
        "#ifndef DCML_OMPL_ADAPTER",
        "#define DCML_OMPL_ADAPTER",
        "// The OMPL adapter of a generated model class, specialised for each model.",
        "template <class Model>",
        "struct Adapter;",
        "#endif",
    )
    for unit in units:
        out += ["", *_adapter(unit, limits)]
    out += ["", "}  // namespace dcml_ompl", "", f"#endif  // {guard}", ""]
    return {f"{stem}_ompl.hpp": "\n".join(out)}


def _check(unit: Unit, limits: dict[str, tuple[float, float]]) -> None:
    model = unit.model
    algebraic = set(unit.system.algebraic)
    actions = _bounds(model.actions, unit.action_bounds, limits)
    configs = _bounds(model.configs, unit.config_bounds, limits)
    unbounded = [a for a, (lo, hi) in zip(model.actions, actions, strict=True) if _infinite(lo, hi)]
    unbounded += [
        c
        for i, (c, (lo, hi)) in enumerate(zip(model.configs, configs, strict=True))
        if i not in algebraic and _infinite(lo, hi)
    ]
    if unbounded:
        names = ", ".join(f"`{d.name}`" for d in unbounded)
        first = unbounded[0]
        raise GenerationError(
            f"model `{model.name}`: --with {ADAPTER} needs limits on every action and differential "
            f"configuration (OMPL's state and control bounds); {names} {'has' if len(unbounded) == 1 else 'have'} "
            f"none: give {'it' if len(unbounded) == 1 else 'each'} `in [lo, hi]` in the model, "
            f"e.g. `{first.name} in [-10, 10]`, or plan bounds in a scenario (--scenario S.toml)",
            span=model.absolute(first.span),
        )
    if not unit.m or len(algebraic) == unit.n:
        what = "an action" if not unit.m else "a differential configuration"
        raise GenerationError(
            f"model `{model.name}`: --with {ADAPTER} needs {what} to plan with",
            span=model.absolute(model.syntax.name_span),
        )


def _infinite(lo: float, hi: float) -> bool:
    return math.isinf(lo) or math.isinf(hi)


def _bounds(
    declarations: Sequence[Decl], bounds: Sequence[tuple[float, float]], limits: dict[str, tuple[float, float]]
) -> list[tuple[float, float]]:
    """Each declaration's limits: the scenario's when it gives them, else the model's."""
    return [limits.get(d.name, b) for d, b in zip(declarations, bounds, strict=True)]


def _numbers(values: Iterable[float]) -> str:
    return ", ".join(repr(float(v)) for v in values)


def _adapter(unit: Unit, limits: dict[str, tuple[float, float]]) -> list[str]:
    algebraic = set(unit.system.algebraic)
    differential = [i for i in range(unit.n) if i not in algebraic]
    configs = _bounds(unit.model.configs, unit.config_bounds, limits)
    actions = _bounds(unit.model.actions, unit.action_bounds, limits)
    periodic = [bool(unit.model.configs[i].periodic) for i in differential]
    low, high = [configs[i][0] for i in differential], [configs[i][1] for i in differential]
    centre = [(lo + hi) / 2 if p else 0.0 for lo, hi, p in zip(low, high, periodic, strict=True)]
    scale = [2 * math.pi / (hi - lo) if p else 1.0 for lo, hi, p in zip(low, high, periodic, strict=True)]
    arrays = {
        "low": _numbers(low),
        "high": _numbers(high),
        "u_low": _numbers(lo for lo, _ in actions),
        "u_high": _numbers(hi for _, hi in actions),
        "periodic": ", ".join("true" if p else "false" for p in periodic),
        "centre": _numbers(centre),
        "scale": _numbers(scale),
    }
    cls = f"::{unit.package.replace('.', '::')}::{unit.ident}"
    names = ", ".join(f'"{unit.system.configs[i]}"' for i in differential)
    indices = ", ".join(str(i) for i in differential)
    doc = [
        f"OMPL adapter of {cls}: the planner's state is its differential configurations,",
        f"{', '.join(unit.system.configs[i] for i in differential)}; the control is its actions,",
        f"{', '.join(unit.system.actions)}.",
    ]
    return [
        *c_block(doc),
        "template <>",
        f"struct Adapter<{cls}> {{",
        *indent(_BODY.format(cls=cls, n=len(differential), names=names, indices=indices, **arrays).split("\n")),
        "};",
    ]


# The members of every model's adapter; {cls}, {n}, {indices} and {names} vary (braces doubled).
_BODY = """\
using Model = {cls};
using StateType = ompl::control::ODESolver::StateType;
using Bounds = ompl::base::RealVectorBounds;

// The OMPL state's i-th value is the configuration y[DIFFERENTIAL[i]], named NAMES[i].
static constexpr std::size_t dimension = {n};
static constexpr std::array<std::size_t, dimension> DIFFERENTIAL = {{{{{indices}}}}};
static constexpr std::array<const char *, dimension> NAMES = {{{{{names}}}}};
// The planner's limits: the model's, or a scenario's where it gives them (a periodic one's range).
static constexpr std::array<double, dimension> LOW = {{{{{low}}}}};
static constexpr std::array<double, dimension> HIGH = {{{{{high}}}}};
static constexpr std::array<double, Model::action_dimension> U_LOW = {{{{{u_low}}}}};
static constexpr std::array<double, Model::action_dimension> U_HIGH = {{{{{u_high}}}}};
// A periodic configuration y in SO(2): remainder((y - CENTRE) * SCALE, 2 pi).
static constexpr std::array<bool, dimension> PERIODIC = {{{{{periodic}}}}};
static constexpr std::array<double, dimension> CENTRE = {{{{{centre}}}}};
static constexpr std::array<double, dimension> SCALE = {{{{{scale}}}}};

// The differential configurations, within LOW and HIGH, named.
static std::shared_ptr<ompl::base::RealVectorStateSpace> state_space() {{
    auto space = std::make_shared<ompl::base::RealVectorStateSpace>(dimension);
    Bounds bounds(dimension);
    for (std::size_t i = 0; i < dimension; ++i) {{
        bounds.setLow(i, LOW[i]);
        bounds.setHigh(i, HIGH[i]);
        space->setDimensionName(static_cast<unsigned int>(i), NAMES[i]);
    }}
    space->setBounds(bounds);
    return space;
}}

// The actions, in declaration order, within the model's limits.
static std::shared_ptr<ompl::control::RealVectorControlSpace> control_space(const ompl::base::StateSpacePtr &space) {{
    auto controls = std::make_shared<ompl::control::RealVectorControlSpace>(
        space, static_cast<unsigned int>(Model::action_dimension));
    Bounds bounds(Model::action_dimension);
    for (std::size_t k = 0; k < Model::action_dimension; ++k) {{
        bounds.setLow(k, U_LOW[k]);
        bounds.setHigh(k, U_HIGH[k]);
    }}
    controls->setBounds(bounds);
    return controls;
}}

// Every configuration of an OMPL state (or of its values): the algebraic ones computed by project.
static Model::state_type configurations(const Model &model, const double *values) {{
    Model::state_type y{{}};
    for (std::size_t i = 0; i < dimension; ++i)
        y[DIFFERENTIAL[i]] = values[i];
    model.project(y);
    for (std::size_t i = 0; i < dimension; ++i)  // as given, not wrapped: f is evaluated where OMPL asks
        y[DIFFERENTIAL[i]] = values[i];
    return y;
}}
static Model::state_type configurations(const Model &model, const ompl::base::State *state) {{
    return configurations(model, state->as<ompl::base::RealVectorStateSpace::StateType>()->values);
}}

// dq/dt for the differential configurations q under the control's values (an ODESolver::ODE);
// the model is copied into it, with its parameters.
static ompl::control::ODESolver::ODE ode(const Model &model = Model()) {{
    return [model](const StateType &q, const ompl::control::Control *control, StateType &dq) {{
        const double *u = control->as<ompl::control::RealVectorControlSpace::ControlType>()->values;
        Model::action_type actions{{}};
        std::copy(u, u + Model::action_dimension, actions.begin());
        Model at = model;
        at.set_action(actions);
        const Model::state_type y = configurations(at, q.data());
        Model::state_type dydt{{}};
        at(y, dydt, 0.0);
        dq.resize(dimension);
        for (std::size_t i = 0; i < dimension; ++i)
            dq[i] = dydt[DIFFERENTIAL[i]];
    }};
}}

// After each propagation: the periodic configurations wrapped into their ranges (project's formula);
// with clamp, the others clamped into their limits (then a path is no longer the model's trajectory).
static ompl::control::ODESolver::PostPropagationEvent post_propagation(const Model &model = Model(),
                                                                       bool clamp = false) {{
    return [model, clamp](const ompl::base::State *, const ompl::control::Control *, double,
                          ompl::base::State *result) {{
        double *q = result->as<ompl::base::RealVectorStateSpace::StateType>()->values;
        Model::state_type y{{}};
        for (std::size_t i = 0; i < dimension; ++i)
            y[DIFFERENTIAL[i]] = q[i];
        model.project(y);
        for (std::size_t i = 0; i < dimension; ++i) {{
            const std::size_t c = DIFFERENTIAL[i];
            q[i] = clamp && !Model::Y_PERIODIC[c] ? std::clamp(y[c], LOW[i], HIGH[i]) : y[c];
        }}
    }};
}}

// The same configurations as a compound space: each periodic one an SO2StateSpace, each other one a
// real line within LOW and HIGH (subspace i is configuration DIFFERENTIAL[i], named NAMES[i]).
static std::shared_ptr<ompl::base::CompoundStateSpace> so2_state_space() {{
    auto space = std::make_shared<ompl::base::CompoundStateSpace>();
    for (std::size_t i = 0; i < dimension; ++i) {{
        ompl::base::StateSpacePtr sub;
        if (PERIODIC[i]) {{
            sub = std::make_shared<ompl::base::SO2StateSpace>();
        }} else {{
            auto line = std::make_shared<ompl::base::RealVectorStateSpace>(1);
            line->setBounds(LOW[i], HIGH[i]);
            sub = line;
        }}
        sub->setName(NAMES[i]);
        space->addSubspace(sub, 1.0);
    }}
    space->lock();
    return space;
}}

// The configurations' values of an so2_state_space() state, and back.
static void read(const ompl::base::State *state, double *values) {{
    const auto *s = state->as<ompl::base::CompoundState>();
    for (std::size_t i = 0; i < dimension; ++i)
        values[i] = PERIODIC[i] ? CENTRE[i] + s->as<ompl::base::SO2StateSpace::StateType>(i)->value / SCALE[i]
                                : s->as<ompl::base::RealVectorStateSpace::StateType>(i)->values[0];
}}
static void write(const double *values, ompl::base::State *state) {{
    auto *s = state->as<ompl::base::CompoundState>();
    for (std::size_t i = 0; i < dimension; ++i) {{
        if (PERIODIC[i])
            s->as<ompl::base::SO2StateSpace::StateType>(i)->value =
                std::remainder((values[i] - CENTRE[i]) * SCALE[i], 6.283185307179586);
        else
            s->as<ompl::base::RealVectorStateSpace::StateType>(i)->values[0] = values[i];
    }}
}}

// A ready state propagator for so2_state_space(): ode(model) through SO(2) (ODESolver integrates the
// space's reals, an angle's SO2 value among them), each step's end wrapped by the model's project.
template <class Solver = ompl::control::ODEBasicSolver<>>
static ompl::control::StatePropagatorPtr so2_state_propagator(const ompl::control::SpaceInformationPtr &si,
                                                              const Model &model = Model(), double step = 0.01) {{
    auto f = ode(model);
    ompl::control::ODESolver::ODE through = [f](const StateType &q, const ompl::control::Control *control,
                                                StateType &dq) {{
        StateType y(dimension);
        for (std::size_t i = 0; i < dimension; ++i)
            y[i] = PERIODIC[i] ? CENTRE[i] + q[i] / SCALE[i] : q[i];
        f(y, control, dq);
        for (std::size_t i = 0; i < dimension; ++i)
            dq[i] *= SCALE[i];
    }};
    auto solver = std::make_shared<Solver>(si, through, step);
    auto wrap = [model](const ompl::base::State *, const ompl::control::Control *, double,
                        ompl::base::State *result) {{
        double values[dimension];
        read(result, values);
        Model::state_type y{{}};
        for (std::size_t i = 0; i < dimension; ++i)
            y[DIFFERENTIAL[i]] = values[i];
        model.project(y);
        for (std::size_t i = 0; i < dimension; ++i)
            values[i] = y[DIFFERENTIAL[i]];
        write(values, result);
    }};
    return ompl::control::ODESolver::getStatePropagator(solver, wrap);
}}

// A ready state propagator: Solver (ODEBasicSolver<>: RK4 with a fixed step; or ODEAdaptiveSolver<>)
// integrating ode(model) with the given step, then post_propagation(model, clamp).
template <class Solver = ompl::control::ODEBasicSolver<>>
static ompl::control::StatePropagatorPtr state_propagator(const ompl::control::SpaceInformationPtr &si,
                                                          const Model &model = Model(), double step = 0.01,
                                                          bool clamp = false) {{
    auto solver = std::make_shared<Solver>(si, ode(model), step);
    return ompl::control::ODESolver::getStatePropagator(solver, post_propagation(model, clamp));
}}"""
