"""Names a target cannot take as they are: compiler-reserved names and header macros in C and C++,
Python's special names, Java's library classes. Each is mangled or refused with DCML601 at the
name, in every role (configuration, action, parameter, constant, variable, model, package
segment). The sweep generates every such name in every role for every target and builds the code
for real (gcc in strict C99 and in GNU mode, g++ in C++17 and GNU mode with Boost.Odeint, javac,
Python import): a name either compiles and computes the reference values, or is refused."""

from __future__ import annotations

import ctypes
import os
import re
import sys
from pathlib import Path

import dcml
import numpy as np
import pytest
from dcml import codegen
from dcml.codegen import macros, macros_table
from test_codegen_harness import (
    COMMONS_MATH,
    JAVA_HARNESS,
    STRICT_C,
    STRICT_CPP,
    Case,
    _arr,
    assert_close,
    have_gcc,
    have_gpp,
    have_java,
    identifier_of,
    python_module,
    reference_f,
    require,
    run,
)

#: Reserved by the compiler, macros of the headers, names of the generated code's members and
#: helpers, Python's special names, Java's library classes.
NAMES = [
    "__LINE__",
    "_Pragma",
    "__func__",
    "__x",
    "_X",
    "linux",
    "unix",
    "EOF",
    "errno",
    "RAND_MAX",
    "SIZE_MAX",
    "NULL",
    "M_PI",
    "INFINITY",
    "isnan",
    "stdin",
    "assert",
    "offsetof",
    "_mm_prefetch",
    "asm",
    "std",
    "project",
    "set_action",
    "jacobian_x",
    "dimension",
    "state_type",
    "State",
    "Matrix",
    "dcml_sign",
    "__builtins__",
    "__all__",
    "__getattr__",
    "__class__",
    "__name__",
    "__init__",
    "__debug__",
    "_blocks",
    "_ieee",
    "np",
    "self",
    "Object",
    "Math",
    "String",
    "System",
    "IFirstOrderModel",
    "java",
    "org",
]
ROLES = ("config", "action", "param", "const", "var", "model", "package_first", "package_inner")
TEMPLATE = """BEGIN {model}
PACKAGE : {package};
ACTION : {action};
PARAM : {param};
CONST : {const} = 3;
CONFIG : {config}, sw_w;
VAR : {var};
{var} = {action} * {param} + {const};
d({config}) = {var} - {config};
sw_w = 2 * {config};
END;
"""
#: (line, section keyword) where each role's name is declared in TEMPLATE
WHERE = {"config": 5, "action": 2, "param": 3, "const": 4, "var": 6, "model": 0, "package_first": 1}
WHERE["package_inner"] = 1


def sweep_text(i: int, role: str, name: str) -> str:
    slots = dict(
        model=f"Sweep{i}", package="sweep.models", action="sw_a", param="sw_k", const="sw_c", config="sw_x", var="sw_v"
    )
    if role == "package_first":
        slots["package"] = f"{name}.sweep"
    elif role == "package_inner":
        slots["package"] = f"sweep.{name}.models"
    else:
        slots[role] = name
    return TEMPLATE.format(**slots)


def sweep_documents() -> list[tuple[int, str, str, dcml.Document]]:
    out = []
    for role in ROLES:
        for name in NAMES:
            i = len(out)
            out.append((i, role, name, dcml.loads(sweep_text(i, role, name))))
    return out


SWEEP = sweep_documents()
POINT = (np.array([1.25]), np.array([0.5]), np.array([0.75, 0.1]))  # p, u, x


def generated(target: str) -> tuple[dict[int, dict[str, str]], list[str]]:
    """{sweep index: files} of the names the target takes; every refusal is checked on the way:
    only DCML601, at the line (and for a declared or model name, the column) of the name."""
    taken, problems = {}, []
    for i, role, name, document in SWEEP:
        try:
            taken[i] = codegen.generate(document, target, source=f"sweep_{i}.dcml")
        except codegen.GenerationError as e:
            line = sweep_text(i, role, name).splitlines()[WHERE[role]]
            for d in e.diagnostics or [None]:
                if d is None or d.code != "DCML601" or d.span.line != WHERE[role]:
                    problems.append(f"{target} {role} {name}: refused wrongly: {e} {d}")
                elif not role.startswith("package") and re.match(r"\w+", line[d.span.column :])[0] != name:
                    problems.append(f"{target} {role} {name}: DCML601 at column {d.span.column}: {line!r}")
    return taken, problems


def case(i: int) -> Case:
    _, _, _, document = SWEEP[i]
    return Case(Path(f"sweep_{i}.dcml"), document, document.models[0])


def check_values(target: str, i: int, rhs) -> None:
    p, u, x = POINT
    assert_close(rhs, reference_f(case(i).model, p, u, x), what=f"{target}: {SWEEP[i][1]} {SWEEP[i][2]}")


def write_all(taken: dict[int, dict[str, str]], out: Path) -> None:
    for files in taken.values():
        codegen.write(files, out)


# -- the tables and the rules -------------------------------------------------------------------
def test_macro_tables_are_what_the_headers_define():
    require(have_gpp(), "g++ with Boost (libboost-dev)")
    c, cpp = macros.recorded()
    hint = "the headers changed: run `python -m dcml.codegen.macros > server/dcml/codegen/macros_table.py`"
    assert c == macros_table.C_MACROS, hint
    assert cpp == macros_table.CPP_MACROS, hint
    assert {"linux", "unix", "M_PI", "isnan"} <= c
    assert {"EOF", "errno", "RAND_MAX", "SIZE_MAX", "NULL", "assert", "stdin"} <= cpp


@pytest.mark.parametrize("target", ["c", "cpp"])
@pytest.mark.parametrize("name", ["__LINE__", "_Pragma", "__func__", "__x", "_X"])
def test_reserved_names_are_refused_at_the_name_in_c_and_cpp(target, name):
    for role in ("config", "action", "param", "const", "var", "model"):
        text = sweep_text(0, role, name)
        with pytest.raises(codegen.GenerationError) as e:
            codegen.generate(dcml.loads(text), target)
        (d,) = e.value.diagnostics
        assert d.code == "DCML601" and name in d.message and "reserved" in d.message
        assert text.splitlines()[d.span.line][d.span.column :].startswith(name)


def test_cpp_namespace_segments():
    for package in ("robotics.std.models", "std.x", "robotics.EOF", "linux.x", "_robots.x", "a.__b"):
        doc = dcml.loads(sweep_text(0, "config", "x").replace("sweep.models", package))
        problems = codegen.target_diagnostics(doc.model(), "cpp")
        assert [d.code for d in problems] == ["DCML601"], package
        assert problems[0].span.line == 1
    ok = dcml.loads(sweep_text(0, "config", "x").replace("sweep.models", "robots._inner"))
    assert codegen.target_diagnostics(ok.model(), "cpp") == []


def test_c_model_names_beginning_with_an_underscore_are_refused():
    (d,) = codegen.target_diagnostics(dcml.loads(sweep_text(0, "model", "_robot")).model(), "c")
    assert d.code == "DCML601" and "file scope" in d.message and (d.span.line, d.span.column) == (0, 6)
    assert codegen.target_diagnostics(dcml.loads(sweep_text(0, "model", "_robot")).model(), "cpp") == []


@pytest.mark.parametrize("name", ["__builtins__", "__all__", "__getattr__", "__class__", "__name__", "__init__"])
def test_python_special_names_are_mangled(name):
    (source,) = codegen.generate(dcml.loads(sweep_text(0, "model", name)), "python").values()
    module: dict = {}
    exec(compile(source, "m.py", "exec"), module)
    cls = module[module["__all__"][0]]
    assert cls.__name__ == name + "_"
    assert module["__builtins__"] is not cls


def test_cpp_class_names_never_equal_a_member():
    for name in ("project", "set_action", "jacobian_x", "dimension", "State", "EOF", "linux"):
        (header,) = codegen.generate(dcml.loads(sweep_text(0, "model", name)), "cpp").values()
        assert f"class {name}_ {{" in header, name


# -- the sweep, built for real ------------------------------------------------------------------
def test_sweep_python(tmp_path):
    taken, problems = generated("python")
    assert not problems, "\n".join(problems)
    write_all(taken, tmp_path)
    for i in taken:
        module = python_module(tmp_path / f"sweep_{i}.py", f"dcml_sweep_{i}")
        p, u, x = POINT
        model = getattr(module, identifier_of(case(i), "python"))(parameters=list(p), action=list(u))
        check_values("python", i, model.rhs(0.0, list(x)))
        check_values("python batch", i, model.rhs_batch(x))


def test_sweep_c(tmp_path):
    require(have_gcc(), "gcc")
    taken, problems = generated("c")
    assert not problems, "\n".join(problems)
    assert {(SWEEP[i][1], SWEEP[i][2]) for i in range(len(SWEEP)) if i not in taken} >= {("config", "__LINE__")}
    write_all(taken, tmp_path)
    sources = [str(tmp_path / f"sweep_{i}.c") for i in taken]
    lib = tmp_path / "libsweep.so"
    run(["gcc", *STRICT_C, "-O0", "-shared", "-fPIC", *sources, "-o", str(lib), "-lm"])
    # GNU mode predefines `linux` and `unix`; each file is its own translation unit.
    for source in sources:
        run(["gcc", "-std=gnu17", "-Wall", "-Wextra", "-Werror", "-fsyntax-only", source])
    # the headers also compile as C++ (they may be included there)
    both = tmp_path / "headers.cpp"
    both.write_text("".join(f'#include "sweep_{i}.h"\n' for i in taken))
    run(["g++", *STRICT_CPP, "-fsyntax-only", str(both)])
    so = ctypes.CDLL(str(lib))
    p, u, x = POINT
    for i in taken:
        buf = _arr([0.0] * 2)
        getattr(so, f"{identifier_of(case(i), 'c')}_rhs")(_arr(x), _arr(u), _arr(p), buf)
        check_values("c", i, np.array(buf[:2]))


def test_sweep_cpp(tmp_path):
    require(have_gpp(), "g++ with Boost (libboost-dev)")
    taken, problems = generated("cpp")
    assert not problems, "\n".join(problems)
    write_all(taken, tmp_path)
    lines = [f'#include "sweep_{i}.hpp"' for i in taken]
    # Boost.Odeint and the standard library after the models (their macros are the user's to avoid)
    lines += ["#include <vector>", "#include <boost/numeric/odeint.hpp>", 'extern "C" {']
    for i in taken:
        _, _, _, document = SWEEP[i]
        cls = "::" + document.models[0].package.replace(".", "::") + "::" + identifier_of(case(i), "cpp")
        lines.append(
            f"void rhs_{i}(const double *p, const double *u, const double *x, double *f) {{ {cls} m; "
            "m.set_parameters({p[0]}); m.set_action({u[0]}); std::vector<double> y(x, x + 2), d(2); "
            "m(y, d, 0.0); f[0] = d[0]; f[1] = d[1]; "
            "boost::numeric::odeint::runge_kutta4<std::vector<double>> s; s.do_step(m, y, 0.0, 1e-3); }"
        )
    lines.append("}")
    source = tmp_path / "sweep.cpp"
    source.write_text("\n".join(lines) + "\n")
    lib = tmp_path / "libsweep.so"
    run(["g++", *STRICT_CPP, "-O0", "-shared", "-fPIC", str(source), "-o", str(lib)])
    run(["g++", "-std=gnu++17", "-Wall", "-Wextra", "-Werror", "-fsyntax-only", str(source)])
    so = ctypes.CDLL(str(lib))
    p, u, x = POINT
    for i in taken:
        f = _arr([0.0] * 2)
        getattr(so, f"rhs_{i}")(_arr(p), _arr(u), _arr(x), f)
        check_values("cpp", i, np.array(f[:2]))


def test_sweep_java(tmp_path):
    require(have_java(), "javac with Commons Math 3 (libcommons-math3-java)")
    taken, problems = generated("java")
    assert not problems, "\n".join(problems)
    src = tmp_path / "src"
    write_all(taken, src)
    (tmp_path / "Harness.java").write_text(JAVA_HARNESS)
    classes = tmp_path / "classes"
    sources = sorted(map(str, src.rglob("*.java")))
    cp = str(COMMONS_MATH)
    run(["javac", "-Xlint:all", "-Werror", "-encoding", "US-ASCII", "-cp", cp, "-d", str(classes), *sources])
    run(["javac", "-cp", f"{classes}{os.pathsep}{cp}", "-d", str(classes), str(tmp_path / "Harness.java")])
    p, u, x = POINT
    requests = []
    for i in taken:
        _, _, _, document = SWEEP[i]
        cls = f"{document.models[0].package}.{identifier_of(case(i), 'java')}"
        requests.append(" ".join(["E", cls, "1", "1", "2", *(repr(float(v)) for v in [*p, *u, *x])]))
    result = run(["java", "-cp", f"{classes}{os.pathsep}{cp}", "Harness"], input="\n".join(requests) + "\n")
    for i, row in zip(taken, result.stdout.splitlines(), strict=True):
        check_values("java", i, np.array([float(v) for v in row.split()[:2]]))


if __name__ == "__main__":  # the sweep's documents, to look at
    for i, role, name, _ in SWEEP:
        sys.stdout.write(f"// {i} {role} {name}\n{sweep_text(i, role, name)}\n")
