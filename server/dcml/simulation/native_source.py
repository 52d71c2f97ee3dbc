"""The native engine's translation unit for one model: the C runtime shipped with the package
(`runtime/dcml_sim.c`, which documents what it defines) and the two files it includes, written here
from the model's generated C (`dcml.codegen.c_library`):

* `dcml_model.h`: the model's header, its sizes and differential configurations, the names of the
  generated kernels the runtime calls (rhs, project, the RK4 and Euler steps), the method codes of
  `methods`, the run's bounds, and the action expressions (with any C a caller adds, such as the
  planner's validity rules; it may use everything above).
* `dcml_steps.h`: `fixed_rk4`, simulate's RK4 step printed from the registered tableau
  (`dcml.codegen.c.fixed_step`) over the differential configurations, each stage's rate from the
  runtime's `eval_f` (the actions at the stage's time and state).
"""

from __future__ import annotations

import functools
from importlib import resources

RUNTIME = "dcml_sim.c"


@functools.cache
def runtime() -> str:
    """The C runtime's text (package data)."""
    return resources.files(__package__).joinpath("runtime", RUNTIME).read_text(encoding="utf-8")


def sources(lib, n: int, m: int, differential: tuple[int, ...], actions_c: str) -> dict[str, str]:
    """The runtime's files for the model's C `lib` (`codegen.c.CLibrary`), by file name."""
    from ..codegen.c import fixed_step
    from . import methods
    from .inputs import MAX_OUTPUTS, MAX_STEPS

    names = lib.functions
    model_h = "\n".join(
        [
            "/* The model's part of the native runtime (written by dcml.simulation.native_source). */",
            f'#include "{lib.header_name}"',
            "",
            f"#define NX {n}",
            f"#define NU_ {m}",
            f"#define ND_ {len(differential)}",
            f"#define RHS {names['rhs']}",
            f"#define PROJECT {names['project']}",
            f"#define STEP_RK4 {names['step_rk4']}",
            f"#define STEP_EULER {names['step_euler']}",
            methods.defines(),
            f"#define MAX_ROWS {MAX_OUTPUTS + 1}L",  # the start and MAX_OUTPUTS outputs
            f"#define MAX_STEPS {MAX_STEPS}L",
            "",
            f"static const int DIFF[{max(1, len(differential))}] = {{{', '.join(map(str, differential)) or '0'}}};",
            "",
            actions_c,
            "",
        ]
    )
    steps_h = fixed_step(
        "step_rk4",
        "static int fixed_rk4(ctx_t *c, double t, double *z, double h)",
        len(differential),
        "if (eval_f(c, {t}, {at}, {out})) return NONFINITE;",
    )
    return {
        lib.header_name: lib.header,
        lib.source_name: lib.source,
        "dcml_model.h": model_h,
        "dcml_steps.h": steps_h,
        RUNTIME: runtime(),
    }
