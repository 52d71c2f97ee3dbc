"""The cpp target's OMPL adapter (`dcml generate --target cpp --with ompl`): `<stem>_ompl.hpp`.

Beside `<stem>.hpp`, one header that makes each model a system for OMPL's control-based planners
(OMPL 1.5's `ompl/control/ODESolver.h`, on Boost.Odeint). Per model class `M` it specialises
`dcml_ompl::Adapter<M>` (a template declared once, so the adapters of several documents go into one
program) with static members:

- `dimension`, `DIFFERENTIAL` (the OMPL state's i-th value is `y[DIFFERENTIAL[i]]`), `NAMES`;
- `state_space()`: a `RealVectorStateSpace` over the differential configurations with the model's
  limits (a periodic configuration's range) and their names; `control_space(space)`: a
  `RealVectorControlSpace` over the actions with the model's limits;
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

from . import GenerationError
from .cpp import header_stem, opening
from .doc_text import c_block
from .emitter import Generation, Unit, indent

ADAPTER = "ompl"


def emit(units: list[Unit], ctx: Generation) -> dict[str, str]:
    """{`<stem>_ompl.hpp`: text}; GenerationError when a model lacks a limit or anything to plan."""
    for unit in units:
        _check(unit)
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
        "#include <cstddef>",
        "#include <memory>",
        "#include <vector>",
        "",
        "#include <ompl/base/spaces/RealVectorStateSpace.h>",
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
        out += ["", *_adapter(unit)]
    out += ["", "}  // namespace dcml_ompl", "", f"#endif  // {guard}", ""]
    return {f"{stem}_ompl.hpp": "\n".join(out)}


def _check(unit: Unit) -> None:
    model = unit.model
    algebraic = set(unit.system.algebraic)
    unbounded = [a for a, (lo, hi) in zip(model.actions, unit.action_bounds, strict=True) if _infinite(lo, hi)]
    unbounded += [
        c
        for i, (c, (lo, hi)) in enumerate(zip(model.configs, unit.config_bounds, strict=True))
        if i not in algebraic and _infinite(lo, hi)
    ]
    if unbounded:
        names = ", ".join(f"`{d.name}`" for d in unbounded)
        first = unbounded[0]
        raise GenerationError(
            f"model `{model.name}`: --with {ADAPTER} needs limits on every action and differential "
            f"configuration (OMPL's state and control bounds); {names} {'has' if len(unbounded) == 1 else 'have'} "
            f"none: give {'it' if len(unbounded) == 1 else 'each'} `in [lo, hi]` in the model, "
            f"e.g. `{first.name} in [-10, 10]`",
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


def _adapter(unit: Unit) -> list[str]:
    algebraic = set(unit.system.algebraic)
    differential = [i for i in range(unit.n) if i not in algebraic]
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
        *indent(_BODY.format(cls=cls, n=len(differential), names=names, indices=indices).split("\n")),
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

// The differential configurations, within the model's limits (a periodic one's range), named.
static std::shared_ptr<ompl::base::RealVectorStateSpace> state_space() {{
    auto space = std::make_shared<ompl::base::RealVectorStateSpace>(dimension);
    Bounds bounds(dimension);
    for (std::size_t i = 0; i < dimension; ++i) {{
        bounds.setLow(i, Model::Y_LO[DIFFERENTIAL[i]]);
        bounds.setHigh(i, Model::Y_HI[DIFFERENTIAL[i]]);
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
        bounds.setLow(k, Model::U_LO[k]);
        bounds.setHigh(k, Model::U_HI[k]);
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
            q[i] = clamp && !Model::Y_PERIODIC[c] ? std::clamp(y[c], Model::Y_LO[c], Model::Y_HI[c]) : y[c];
        }}
    }};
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
