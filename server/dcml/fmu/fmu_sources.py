"""The C sources of an FMU, by file name: the model's generated C (`dcml.codegen.c_library`), the native
runtime with its two model files (`dcml.simulation.native_source`: the Dormand–Prince integrator and the
generated RK4 step; its action expressions here are none, the inputs being the actions), the FMU's model
header `dcml_fmu_model.h` (value references, starts, limits and names, from the variable table), and the
FMI layer shipped with the package (`runtime/`: the shared part, the FMI 3 or FMI 2 functions, and the
declarations of the FMI interface, written from the standard)."""

from __future__ import annotations

import functools
import json
from importlib import resources

from ..codegen.c import CLibrary
from .variables import CS_ATOL, CS_RTOL, Table

#: Files of runtime/ for each FMI version (the shared part, the version's functions and declarations).
RUNTIME = {3: ("dcml_fmu_core.c", "dcml_fmi3.c", "dcml_fmi3.h"), 2: ("dcml_fmu_core.c", "dcml_fmi2.c", "dcml_fmi2.h")}
#: What the native runtime's `dcml_actions` is in an FMU: nothing (u holds the inputs as they were set).
NO_ACTIONS = (
    "static void dcml_actions(int seg, double t, const double *y_raw, const double *p, double *u)\n"
    "{\n    (void)seg; (void)t; (void)y_raw; (void)p; (void)u;\n}\n"
)


@functools.cache
def runtime(name: str) -> str:
    return resources.files(__package__).joinpath("runtime", name).read_text(encoding="utf-8")


def sources(
    lib: CLibrary, table: Table, system, *, fmi: int, me: bool, cs: bool, token: str, names: dict[str, list[str]]
) -> dict[str, str]:
    """Every file of `sources/` (the FMU's binary is built from the same)."""
    from ..simulation import native_source

    n, m = len(system.configs), len(system.actions)
    algebraic = set(system.algebraic)
    differential = tuple(i for i in range(n) if i not in algebraic)
    files = native_source.sources(lib, n, m, differential, NO_ACTIONS)
    files["dcml_fmu_model.h"] = _model_h(lib, table, system, me=me, cs=cs, token=token, names=names)
    for name in RUNTIME[fmi]:
        files[name] = runtime(name)
    return files


def _model_h(lib: CLibrary, table: Table, system, *, me: bool, cs: bool, token: str, names) -> str:
    f = lib.functions
    lay = table.layout
    algebraic = set(system.algebraic)
    n, np_ = len(system.configs), len(system.params)
    lows, highs = zip(*_param_bounds(table, lay), strict=True) if np_ else ((), ())
    prefix = lib.prefix

    def doubles(values) -> str:
        return ", ".join(_c_double(v) for v in values) or "0.0"

    def strings(values) -> str:
        return ", ".join(json.dumps(v) for v in values) or '""'

    return "\n".join(
        [
            "/* The FMU's model: value references, starts, limits and names (written by dcml.fmu). */",
            f"#define FMU_TOKEN {json.dumps(token)}",
            f"#define HAS_ME {int(me)}",
            f"#define HAS_CS {int(cs)}",
            f"#define DIRECTIONAL {int(table.directional)}",
            f"#define NP_ {np_}",
            "#define NPP (NP_ > 0 ? NP_ : 1)",
            "#define VR_TIME 0u",
            f"#define VR_Y {lay.y}u",
            f"#define VR_DER {lay.der}u",
            f"#define VR_WRAP {lay.wrap}u",
            f"#define VR_U {lay.u}u",
            f"#define VR_P {lay.p}u",
            f"#define VR_CS_SOLVER {lay.cs}u",
            f"#define VR_CS_RTOL {lay.cs + 1}u",
            f"#define VR_CS_ATOL {lay.cs + 2}u",
            f"#define VR_CS_STEP {lay.cs + 3}u",
            f"#define CS_RTOL {CS_RTOL!r}",
            f"#define CS_ATOL {CS_ATOL!r}",
            f"#define JAC_X {f['jac_x']}",
            f"#define JAC_U {f['jac_u']}",
            f"#define JAC_PROJECT {f['jac_project']}",
            f"#define P_DEFAULT {prefix}_P_DEFAULT",
            f"#define U_LO {prefix}_U_LO",
            f"#define U_HI {prefix}_U_HI",
            f"#define Y_PERIODIC {prefix}_Y_PERIODIC",
            "",
            f"static const int IS_DIFF[NX] = {{{', '.join('0' if i in algebraic else '1' for i in range(n))}}};",
            f"static const double Y_START[NX] = {{{doubles(table.y_start)}}};",
            f"static const double U_START[NU] = {{{doubles(table.u_start)}}};",
            f"static const double P_LO[NPP] = {{{doubles(lows)}}};",
            f"static const double P_HI[NPP] = {{{doubles(highs)}}};",
            f"static const char *const Y_NAMES[NX] = {{{strings(names['configs'])}}};",
            f"static const char *const U_NAMES[NU] = {{{strings(names['actions'])}}};",
            f"static const char *const P_NAMES[NPP] = {{{strings(names['params'])}}};",
            "",
        ]
    )


def _param_bounds(table: Table, lay):
    by_vr = {v.vr: v for v in table.variables}
    inf = float("inf")
    for j in range(lay.np):
        v = by_vr[lay.p + j]
        yield (-inf if v.low is None else v.low, inf if v.high is None else v.high)


def _c_double(value: float) -> str:
    if value == float("inf"):
        return "HUGE_VAL"
    if value == -float("inf"):
        return "-HUGE_VAL"
    return repr(float(value))
