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
    assert out.strip() == "['cbrt', 'java.lang.Math.cbrt', 'math.cbrt', 'np.cbrt', 'std::cbrt']"
