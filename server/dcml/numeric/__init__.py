"""Numeric evaluation of a model (the README's "Python API"): f, its Jacobians and the projection, on NumPy arrays.

    import dcml, dcml.numeric
    bart = dcml.load("examples/listing4-bart.dcml").model("Bart")
    sys = dcml.numeric.compile(bart, params={"tt_wheel_half_axis": 0.2, "tt_wheel_radius": 0.05,
                                             "tt_steer_offset": 0.03})
    x = sys.project(np.zeros(9))               # a consistent state (algebraic x, y, theta recomputed)
    sys.f(x, [1, 2, 1, 2])                      # dx/dt, shape (9,)
    sys.f(X, U)                                 # batched: X (N, 9), U (N, 4) or (4,) -> (N, 9)
    sys.jac_x(x, u), sys.jac_u(x, u)            # (9, 9) and (9, 4); batched (N, 9, 9), (N, 9, 4)
    fun, jac = sys.ode(u)                       # for scipy.integrate.solve_ivp(fun, ..., jac=jac)

Layouts: states x have shape (..., n) with n = len(sys.configurations) (the CONFIG list in order),
actions u shape (..., m) (the ACTION list), and leading dimensions broadcast; results are float64
arrays of shape (..., n), (..., n, n) with J[..., i, j] = ∂f_i/∂x_j, and (..., n, m). A single state
and action (1-D arrays) take the scalar path on `math`, N states the vectorized NumPy path.
Parameters are given by name (a mapping; the model's defaults fill the others, and
`compile(model)` takes the defaults alone) or in PARAM order (a sequence); a parameter with neither
a value nor a default is a ValueError naming it. `with_params` makes a copy with other values
without recompiling. `defaults`, `action_bounds`, `config_bounds` and `periodic` are the model's
values, limits and angles; `project` also wraps the periodic configurations into their ranges.

The evaluator is the Python backend's generated code for the model (built from checked
identifiers and numbers only, never from DCML text), executed in memory once per model text: it
is the model's "python-class" stage in the shared cache of facts (`dcml.language.facts`), built on
the same "lowered" stage as code generation.
"""

from .compiled import NumericModel, compile

__all__ = ["NumericModel", "compile"]
