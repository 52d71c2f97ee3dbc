"""The code generators' contracts: one list of targets (read by the CLI, the language server and
every editor), one table of builtins (every function has a SymPy meaning and a printing in every
dialect), and backends that satisfy `dcml.codegen.backend.Backend` and print every kernel of the
registry."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EDITORS = ROOT / "editors"


# -- the list of targets -----------------------------------------------------------------------
def _words(text: str) -> list[str]:
    return re.findall(r"\"([^\"]+)\"", text)


def editor_target_lists() -> dict[str, list[str]]:
    manifest = json.loads((EDITORS / "vscode" / "package.json").read_text(encoding="utf-8"))
    setting = manifest["contributes"]["configuration"]["properties"]["dcml.targets"]
    ts = (EDITORS / "vscode" / "src" / "generated.ts").read_text(encoding="utf-8")
    lua = (EDITORS / "nvim" / "lua" / "dcml" / "init.lua").read_text(encoding="utf-8")
    el = (EDITORS / "emacs" / "dcml-mode.el").read_text(encoding="utf-8")
    return {
        "vscode package.json enum": setting["items"]["enum"],
        "vscode package.json default": setting["default"],
        "vscode src/generated.ts": _words(re.search(r"export const TARGETS = \[([^\]]*)\]", ts).group(1)),
        "nvim init.lua": _words(re.search(r"local TARGETS = \{([^}]*)\}", lua).group(1)),
        "emacs dcml-mode.el": _words(re.search(r"\(defconst dcml-targets '\(([^)]*)\)", el).group(1)),
    }


def test_editors_list_the_targets_of_the_one_table():
    from dcml.codegen.targets import TARGETS

    for where, names in editor_target_lists().items():
        assert names == list(TARGETS), where


def test_every_reader_of_the_targets_uses_the_one_table():
    from dcml.cli import generate as cli
    from dcml.codegen import targets
    from dcml.lsp import lenses, settings

    assert cli.TARGETS is settings.TARGETS is targets.TARGETS
    assert settings.Settings().targets == targets.TARGETS
    assert set(targets.TITLES) == set(targets.TARGETS)
    assert not hasattr(lenses, "TARGET_NAMES")  # titles come from the table too
    for name in ("generate.py", "settings.py", "lenses.py", "commands.py"):
        folder = "cli" if name == "generate.py" else "lsp"
        source = (ROOT / "server" / "dcml" / folder / name).read_text(encoding="utf-8")
        assert '"java", "python"' not in source, name


def test_the_documented_target_lists_are_the_one_table():
    """The README's `dcml generate` heading and the command's docstring spell the list out: it is
    the table's (a new target must be added there too)."""
    from dcml.cli import generate as cli
    from dcml.codegen.targets import TARGETS

    spelled = "|".join([*TARGETS, "all"])
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert f"### `dcml generate FILE… --target {spelled} " in readme
    assert f"--target {spelled} " in cli.__doc__


def test_the_targets_are_read_without_sympy():
    probe = (
        "import sys\n"
        "import dcml.codegen.targets, dcml.cli.generate, dcml.lsp.settings\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('sympy', 'numpy')))\n"
    )
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


# -- the builtin functions -----------------------------------------------------------------------
def test_every_builtin_has_a_printing_in_every_dialect_and_nothing_else():
    from dcml.language.builtins import FUNCTIONS
    from dcml.symbolic import DIALECTS

    for dialect, printer in DIALECTS.items():
        assert not set(printer.functions) & printer.inline, dialect
        assert set(printer.functions) | printer.inline == set(FUNCTIONS), dialect


def test_every_builtin_prints_in_every_dialect():
    import dcml
    from dcml.language.builtins import FUNCTIONS
    from dcml.symbolic import DIALECTS, lower, render

    for name, function in FUNCTIONS.items():
        args = ", ".join(["x", "u"][: function.arity])
        model = dcml.loads(f"BEGIN M\nACTION : u;\nCONFIG : x;\nd(x) = {name}({args});\nEND;\n").model()
        rhs = lower(model).rhs
        for dialect, printer in DIALECTS.items():
            code = render(rhs, dialect, {"x": "X", "u": "U"}, lambda i: f"t{i}")
            printed = "\n".join([*(e for _, e in code.temporaries), *code.outputs])
            assert "X" in printed, (name, dialect, printed)
            if name in printer.functions:
                assert printer.functions[name] + "(" in printed, (name, dialect, printed)


def test_a_new_builtin_reaches_the_symbolic_layer_and_every_printer():
    """The symbolic layer and the printers derive their tables from the language's: a function
    added there (SymPy's cbrt, here) is known to both without another edit."""
    probe = (
        "from dcml.language import builtins\n"
        "builtins.FUNCTIONS['cbrt'] = builtins.Function('cbrt', ('x',), 'Cube root.')\n"
        "from dcml.symbolic import DIALECTS\n"
        "from dcml.symbolic.functions import FUNCTIONS\n"
        "import sympy\n"
        "assert FUNCTIONS['cbrt'] is sympy.cbrt\n"
        "print(sorted(p.functions['cbrt'] for p in DIALECTS.values()))\n"
    )
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "['ca.cbrt', 'cbrt', 'java.lang.Math.cbrt', 'math.cbrt', 'np.cbrt', 'std::cbrt']"


# -- the backends and the kernel registry --------------------------------------------------------
BART = ROOT / "examples" / "listing4-bart.dcml"


def test_every_target_has_a_backend_that_satisfies_the_contract():
    from dcml import codegen
    from dcml.codegen.backend import Backend
    from dcml.codegen.kernels import KERNELS
    from dcml.symbolic import DIALECTS

    for target in codegen.TARGETS:
        backend = codegen.backend(target)
        assert isinstance(backend, Backend), target
        assert backend.name == target
        assert backend.dialect in DIALECTS
        assert list(backend.kernels) == [spec.name for spec in KERNELS], target


def test_the_symbolic_system_computes_exactly_the_registered_kernels():
    import dcml
    from dcml.codegen.kernels import KERNELS, Layout
    from dcml.symbolic import lower

    system = lower(dcml.load(BART).model("Bart"))
    assert tuple(k.name for k in system.kernels) == tuple(spec.name for spec in KERNELS)
    n = len(system.configs)
    for spec in KERNELS:
        kernel = system.kernel(spec.name)
        assert kernel.rows == (n if spec.layout is not Layout.STATE else len(system.algebraic))
        if spec.layout is Layout.STATE:
            assert kernel.indices == system.algebraic


def test_a_backend_that_misses_a_kernel_is_refused_when_defined():
    import pytest
    from dcml.codegen.backend import Backend

    with pytest.raises(TypeError, match="add jac_u, project"):

        class Partial(Backend):
            name = dialect = "c"
            model_reserved = frozenset()
            kernels = {"rhs": None, "jac_x": None}  # noqa: RUF012

            def emit(self, units, ctx):
                return {}

    with pytest.raises(TypeError, match="remove bounds"):

        class Extra(Backend):
            name = dialect = "c"
            model_reserved = frozenset()
            kernels = dict.fromkeys(["rhs", "jac_x", "jac_u", "project", "bounds"])

            def emit(self, units, ctx):
                return {}


def codegen_targets() -> tuple[str, ...]:
    from dcml.codegen.targets import TARGETS

    return TARGETS


def test_a_new_kernel_in_the_registry_tells_every_backend():
    """Registering a kernel is the one edit that reaches every target: each backend's module then
    refuses to load until it prints the kernel."""
    probe = (
        "from dcml.codegen import kernels\n"
        "kernels.KERNELS += (kernels.KernelSpec('rk4', 'one RK4 step', kernels.Layout.VECTOR),)\n"
        "from dcml import codegen\n"
        "for target in codegen.TARGETS:\n"
        "    try:\n"
        "        codegen.backend(target)\n"
        "    except TypeError as e:\n"
        "        print(target, 'refused:', e)\n"
    )
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout
    lines = out.splitlines()
    assert [line.split()[0] for line in lines] == list(codegen_targets())
    assert all("add rk4 to its `kernels`" in line for line in lines), out


def test_numpy_statement_order_comes_from_the_operation_graph():
    """The batched path schedules its statements by what each reads: the graph's answer, which
    is what the printed text reads too (every temporary named in an expression, no other)."""
    import dcml
    from dcml.codegen.emitter import build_units
    from dcml.codegen.python import BACKEND

    source = (ROOT / "server" / "dcml" / "codegen" / "python.py").read_text(encoding="utf-8")
    assert "import re" not in source and "re.findall" not in source
    (unit,) = build_units([dcml.load(BART).model("Bart")], BACKEND)
    for kernel in ("rhs", "jac_x", "jac_u", "project"):
        code = unit.code(kernel, unit.access(), dialect="numpy")
        names = [name for name, _ in code.temporaries]
        assert len(code.temporary_reads) == len(names) and len(code.output_reads) == len(code.outputs)

        def words(text: str, names: list[str] = names) -> frozenset[int]:
            found = set(re.findall(r"[A-Za-z_][A-Za-z0-9_]*", text))
            return frozenset(i for i, name in enumerate(names) if name in found)

        for i, (_, expr) in enumerate(code.temporaries):
            assert code.temporary_reads[i] == words(expr)
            assert all(j < i for j in code.temporary_reads[i])  # defined before use
        for o, expr in enumerate(code.outputs):
            assert code.output_reads[o] == words(expr)
        assert any(code.temporary_reads) or kernel == "project"


# -- the PACKAGE lookup -------------------------------------------------------------------------
def test_package_problems_are_located_at_the_one_package_accessor():
    import dcml
    from dcml import codegen

    model = dcml.loads("BEGIN M\nPACKAGE : java.int.std;\nACTION : u;\nCONFIG : x;\nd(x) = u;\nEND;\n").model()
    assert model.package == "java.int.std" and model.package_section.package == model.package
    span = model.absolute(model.package_section.span)
    java = codegen.target_diagnostics(model, "java")
    cpp = codegen.target_diagnostics(model, "cpp")
    assert [d.message.split(": ", 1)[1] for d in java] == [
        "`int` is a Java keyword; rename that segment",
        "packages under `java` are reserved for the JDK",
    ]
    assert [d.message.split(": ", 1)[1] for d in cpp] == [
        "`int` is a C++ keyword; rename that segment",
        "a namespace `std` inside it hides the standard library from the generated code; rename that segment",
    ]
    assert all(d.span == span for d in java + cpp)
    for name in ("java.py", "cpp.py", "c.py", "python.py", "emitter.py", "naming.py"):
        text = (ROOT / "server" / "dcml" / "codegen" / name).read_text(encoding="utf-8")
        assert '"PACKAGE"' not in text and "syntax.items" not in text, name


def test_target_diagnostics_need_no_sympy():
    """DCML601 is the backends' own business (names and packages): asking for it loads no SymPy."""
    probe = (
        "import sys, dcml\n"
        "from dcml import codegen\n"
        "model = dcml.loads('BEGIN M\\nPACKAGE : a.int;\\nACTION : u;\\nCONFIG : x;\\nd(x) = u;\\nEND;\\n').model()\n"
        "found = [len(codegen.target_diagnostics(model, t)) for t in codegen.TARGETS]\n"
        "print(found, sorted(m for m in sys.modules if m.split('.')[0] == 'sympy')[:1])\n"
    )
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout
    # the package segment `int` is a Java keyword and a C++ one; C and CasADi have no packages
    assert out.strip() == "[1, 0, 0, 1, 0] []"
