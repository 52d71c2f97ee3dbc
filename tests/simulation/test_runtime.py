"""The native runtime (issue 21, steps 2 and 5): its C is package data, a changed runtime is a new
library, the model's function names come from the code generator, and one table of methods gives
every entry point its names and the runtime its codes."""

from __future__ import annotations

import re

import pytest
from dcml.codegen import c_library
from dcml.codegen.kernels import STEPS
from dcml.simulation import methods, native, native_source, propagate, simulate

from .models import BART, DIFF_DRIVE, model

HAS_CC = native.unavailable() is None


def test_the_code_generator_names_the_functions_it_defines():
    lib = c_library(model(BART))
    assert lib.header_name == "Bart.h" and lib.source_name == "Bart.c" and lib.prefix == "Bart"
    assert set(lib.functions) >= {"rhs", "project", "step_rk4", "step_euler"}
    for name in lib.functions.values():  # declared in the header, defined in the source
        assert re.search(rf"\bvoid {name}\(", lib.header) and re.search(rf"^void {name}\(", lib.source, re.M)


def test_the_runtime_is_a_c_file_of_the_package_and_part_of_the_library_s_name(monkeypatch):
    m = model(DIFF_DRIVE)
    text = native_source.runtime()
    assert "int dcml_simulate(" in text and "@" not in text  # a C file, no template left
    key, sources, _, _ = native._sources(m, (0, 1, 2), "", ["cc"])
    assert sources[native_source.RUNTIME] == text
    assert "#define STEP_RK4 DifferentialDrive_step_rk4" in sources["dcml_model.h"]
    monkeypatch.setattr(native_source, "runtime", lambda: text + "\n/* changed */\n")
    assert native._sources(m, (0, 1, 2), "", ["cc"])[0] != key  # a changed runtime is a new library


def test_one_table_of_methods():
    assert methods.SIMULATE == ("RK45", "DOP853", "LSODA", "Radau", "BDF", "RK23", "RK4")
    assert methods.NATIVE == ("RK45", "DOP853", "RK4") and methods.BATCH == ("rk4", "euler")
    codes = [m.native for m in methods.METHODS if m.native is not None]
    assert len(codes) == len(set(codes))
    steps = {s.name for s in STEPS}
    assert all((m.kernel in steps) == m.fixed for m in methods.METHODS)
    defines = methods.defines()
    for line in ("#define METHOD_RK45 0", "#define METHOD_RK4 1", "#define METHOD_EULER 2", "#define METHOD_DOP853 3"):
        assert line in defines
    runtime = native_source.runtime()  # the runtime compares with the table's names, never with a number
    assert not re.search(r"method\s*==\s*\d", runtime)


@pytest.mark.skipif(not HAS_CC, reason="no working C compiler")
def test_euler_and_rk4_are_told_apart_by_the_native_batch_and_simulate():
    m = model(DIFF_DRIVE)
    rk4 = propagate(m, [0.0, 0.0, 0.0], [2.0, 30.0], 0.1, 10, method="rk4", engine="native")
    euler = propagate(m, [0.0, 0.0, 0.0], [2.0, 30.0], 0.1, 10, method="euler", engine="native")
    assert abs(rk4 - euler).max() > 1e-3  # the two codes are two methods
    tr = simulate(m, [0, 0, 0], {"u_l": 2, "u_r": 30}, 1.0, method="RK4", outputs=0.1, engine="native")
    assert tr.method == "RK4" and abs(tr.y[-1] - rk4[0]).max() < 1e-12  # simulate's RK4 is the same step
