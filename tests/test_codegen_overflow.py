"""A constant SymPy folds in a derived expression may overflow a double: the Jacobian of
`atan2(x, 1e300 * u)` holds (1e300 * u)^2, folded to 1e600 * u^2 = inf. Every target must then
spell infinity its own way (it printed `inf`, a name no target knows: C, C++ and Java did not
compile, Python raised NameError) and compute what the same double arithmetic gives."""

from __future__ import annotations

import subprocess
from pathlib import Path

import dcml
import pytest
from dcml import codegen
from test_codegen_harness import COMMONS_MATH, STRICT_C, STRICT_CPP, have_gcc, have_gpp, have_java, require

OVERFLOW = """
BEGIN Overflow
ACTION : u;
CONFIG : x, y;
d(x) = atan2(x, 1e300 * u);
d(y) = (atan2(hypot(1e+300, x), 1e300 * u) + y) * u;
END;
"""


def files(target: str) -> dict[str, str]:
    return codegen.generate(dcml.loads(OVERFLOW, strict=True), target)


def write(folder: Path, target: str) -> list[Path]:
    written = []
    for name, text in files(target).items():
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
        written.append(path)
    return written


@pytest.mark.parametrize("target", ["python", "c", "cpp", "java", "casadi"])
def test_no_target_prints_a_bare_inf(target):
    for name, text in files(target).items():
        assert "inf*" not in text.replace("math.inf*", "").replace("np.inf*", "").replace("ca.inf*", ""), name


def test_python_evaluates_the_overflow_as_doubles_do():
    import numpy as np

    namespace: dict = {}
    (text,) = [t for n, t in files("python").items() if n.endswith(".py")]
    exec(compile(text, "overflow.py", "exec"), namespace)
    model = namespace["Overflow"]()
    model.set_action([2.0])
    jac = model.jac(0.0, [0.5, 0.1])  # d(atan2(x, 1e300 u))/dx: 1e300 u / (x^2 + (1e300 u)^2), about 5e-301
    assert jac == [[0.0, 0.0], [0.0, 2.0]]  # the overflow makes the tiny rate 0, as doubles do
    with np.errstate(over="ignore"):
        batch = model.jac_batch(np.array([[0.5, 0.1]]), np.array([[2.0]]))
    assert batch.tolist() == [jac]


def test_c_and_cpp_compile_strictly(tmp_path):
    require(have_gcc(), "gcc")
    sources = [p for p in write(tmp_path / "c", "c") if p.suffix == ".c"]
    subprocess.run(["gcc", *STRICT_C, "-c", *map(str, sources), "-o", str(tmp_path / "c.o")], check=True)
    require(have_gpp(), "g++ with Boost")
    (header,) = [p for p in write(tmp_path / "cpp", "cpp") if p.suffix == ".hpp"]
    probe = tmp_path / "probe.cpp"
    probe.write_text(f'#include "{header}"\nint main() {{ return 0; }}\n', encoding="utf-8")
    subprocess.run(["g++", *STRICT_CPP, str(probe), "-o", str(tmp_path / "probe")], check=True)


def test_java_compiles(tmp_path):
    require(have_java(), "javac and Commons Math 3")
    sources = [p for p in write(tmp_path / "java", "java") if p.suffix == ".java"]
    javac = ["javac", "-Xlint:all", "-Werror", "-encoding", "US-ASCII", "-cp", str(COMMONS_MATH)]
    subprocess.run([*javac, "-d", str(tmp_path / "classes"), *map(str, sources)], check=True)
