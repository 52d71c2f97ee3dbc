"""The architecture's rules (docs/architecture.md, "Layers"): which layer may import which, and which
third-party libraries each may import; the language core is pure Python on lark, and `dcml-check`
runs without the heavy libraries."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CORE = ROOT / "server" / "dcml" / "language"
HEAVY = {"pygls", "lsprotocol", "sympy", "mpmath", "numpy", "scipy", "matplotlib"}
BART = ROOT / "examples" / "listing4-bart.dcml"


def imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


PACKAGE = ROOT / "server" / "dcml"

#: layer → the other dcml layers its modules may import (docs/architecture.md, "Layers"). "dcml" is the
#: package's own `__init__.py` (the Python API, `__version__`); every layer but the core may import it.
MAY_IMPORT: dict[str, set[str]] = {
    "language": set(),
    "symbolic": {"dcml", "language"},
    "analysis": {"dcml", "language", "symbolic"},
    "codegen": {"dcml", "language", "symbolic"},
    "numeric": {"dcml", "language", "symbolic", "codegen"},
    "simulation": {"dcml", "language", "symbolic", "codegen", "numeric"},
    "planning": {"dcml", "language", "symbolic", "codegen", "numeric", "simulation"},
    "scenario": {"dcml", "language", "symbolic", "codegen", "numeric", "simulation", "planning"},
    "lsp": {"dcml", "language", "symbolic", "analysis", "codegen", "numeric"},
    "cli": {"dcml", "language", "symbolic", "analysis", "codegen", "numeric", "simulation", "planning", "scenario"},
    "dcml": {"language", "codegen"},
}
#: layer → the libraries beyond the standard library it may import.
LIBRARIES: dict[str, set[str]] = {
    "language": {"lark"},
    "symbolic": {"sympy"},
    "analysis": {"sympy", "mpmath"},
    "codegen": set(),
    "numeric": {"numpy"},
    "simulation": {"numpy", "scipy", "matplotlib", "tqdm"},
    "planning": {"numpy", "matplotlib", "ompl", "tqdm"},
    "scenario": set(),
    "lsp": {"pygls", "lsprotocol"},
    "cli": set(),
    "dcml": set(),
}


def layer_of(path: Path) -> str:
    parts = path.relative_to(PACKAGE).parts
    return parts[0] if len(parts) > 1 else "dcml"


#: A string that names a dcml module (`"dcml.planning.table"`, `"dcml.planning.table:read"`): an import
#: made at run time (importlib), which the ladder rules as any other.
DYNAMIC = re.compile(r"dcml(\.\w+)+(:\w+)?")


def _names_a_module(text: str) -> bool:
    return DYNAMIC.fullmatch(text) is not None and text.split(":")[0].split(".")[1] in MAY_IMPORT


def imports(path: Path, text: str | None = None) -> list[tuple[str, int, bool]]:
    """(absolute module name, line, at module level) of every import in `path` (or in `text`, as if
    it were that file's), relative ones resolved; a string naming a dcml module counts as one."""
    package = ["dcml", *path.relative_to(PACKAGE).parts[:-1]]
    tree = ast.parse(path.read_text(encoding="utf-8") if text is None else text)
    top = {id(node) for node in tree.body}
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and _names_a_module(node.value):
            found.append((node.value.split(":")[0], node.lineno, False))
        elif isinstance(node, ast.Import):
            found += [(alias.name, node.lineno, id(node) in top) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level == 0:
                found.append((node.module or "", node.lineno, id(node) in top))
                continue
            base = package[: len(package) - node.level + 1]
            if node.module:
                found.append((".".join([*base, node.module]), node.lineno, id(node) in top))
            else:  # `from .. import x`: x is a module or a name of the package
                found += [(".".join([*base, alias.name]), node.lineno, id(node) in top) for alias in node.names]
    return found


def imported_layer(module: str) -> str | None:
    """The dcml layer a module name belongs to (None for a module outside dcml)."""
    parts = module.split(".")
    if parts[0] != "dcml":
        return None
    return parts[1] if len(parts) > 1 and parts[1] in MAY_IMPORT else "dcml"


def test_the_layer_table_covers_every_folder():
    folders = {p.name for p in PACKAGE.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    assert folders | {"dcml"} == set(MAY_IMPORT) == set(LIBRARIES)


#: Imports the ladder forbids that another step of issue 21 removes: `planning/run.py` reads and
#: binds a scenario until `planning.plan(problem)` takes a bound problem (the jobs layer reads it).
PENDING = {("planning/run.py", "scenario")}


def test_each_layer_imports_only_the_layers_and_libraries_it_may():
    stdlib = set(sys.stdlib_module_names)
    problems = []
    for path in sorted(PACKAGE.rglob("*.py")):
        layer = layer_of(path)
        for module, line, _ in imports(path):
            where = f"{path.relative_to(ROOT)}:{line}"
            other = imported_layer(module)
            if (path.relative_to(PACKAGE).as_posix(), other) in PENDING:
                continue
            if other is None:
                library = module.split(".")[0]
                if library not in stdlib and library not in LIBRARIES[layer]:
                    problems.append(f"{where}: the {layer} layer imports {library}")
            elif other != layer and other not in MAY_IMPORT[layer]:
                problems.append(f"{where}: the {layer} layer imports dcml.{other} ({module})")
    assert problems == []


def test_the_package_itself_loads_only_the_core():
    """`import dcml` costs the core only: the package's other imports are inside the functions that need them."""
    eager = [m for m, _, top in imports(PACKAGE / "__init__.py") if top and imported_layer(m) not in (None, "language")]
    assert eager == []


def test_the_rules_catch_a_forbidden_import():
    """The checker of the rules itself: imports that break them are resolved like real ones and found."""
    text = (
        "from ..lsp import server\nfrom ..cli.main import main\n\ndef f():\n    import sympy.core\n"
        'READERS = {"plan": "dcml.planning.table:read"}\n'
    )
    found = [(m, imported_layer(m), top) for m, _, top in imports(PACKAGE / "codegen" / "probe.py", text)]
    assert found == [
        ("dcml.lsp", "lsp", True),
        ("dcml.cli.main", "cli", True),
        ("sympy.core", None, False),
        ("dcml.planning.table", "planning", False),
    ]
    assert not {"lsp", "cli"} & MAY_IMPORT["codegen"] and "sympy" not in LIBRARIES["codegen"]


def test_dcml_check_imports_no_other_subcommand():
    """`dcml check` imports the module of `check` only, not those of fmt, info or generate."""
    probe = (
        "import sys\n"
        "from dcml.cli.main import main\n"
        f"code = main(['check', {str(BART)!r}])\n"
        "print('CLI', sorted(m for m in sys.modules if m.startswith('dcml.cli.')), 'CODE', code)\n"
    )
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout
    loaded = out.split("CLI ")[1]
    assert "'dcml.cli.check'" in loaded and "CODE 0" in loaded
    for other in ("fmt", "info", "generate"):
        assert f"'dcml.cli.{other}'" not in loaded, out


def test_core_imports_only_the_standard_library_and_lark():
    allowed = set(sys.stdlib_module_names) | {"lark"}
    for path in sorted(CORE.rglob("*.py")):
        foreign = imported_modules(path) - allowed
        assert not foreign, f"{path.relative_to(ROOT)} imports {sorted(foreign)}"


def test_dcml_check_process_does_not_load_heavy_libraries():
    probe = (
        "import sys\n"
        "from dcml.cli.check import main\n"
        f"code = main([{str(BART)!r}])\n"
        f"heavy = sorted(m for m in sys.modules if m.split('.')[0] in {sorted(HEAVY)!r})\n"
        "print('HEAVY', heavy, 'CODE', code)\n"
    )
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout
    assert "HEAVY [] CODE 0" in out, out


def test_grammar_is_the_only_source_of_terminals():
    """The fast lexer takes its terminals from grammar/dcml.lark: every keyword of the builtins
    table is a terminal of the grammar, and no other module spells out a token regex."""
    from dcml.language.builtins import KEYWORDS
    from dcml.language.grammar import grammar_text, lexer

    text = grammar_text()
    for keyword in KEYWORDS:
        assert f'"{keyword}"' in text
    assert set(lexer().keywords) == set(KEYWORDS) | {"d"}


def test_the_project_reads_nothing_outside_the_repository():
    """A user's plain clone has nothing beside it: no test, benchmark, Makefile rule or CI script
    may reach the developers' reference folder beside the repository. This file is the one
    exception, for the optional comparison below, which skips where the folder is absent."""
    import re

    reaches_out = re.compile(r"""\.\./shared|["']shared["']\s*[,/)]|parents?\[\d\]\s*/\s*["']\.\.["']""")
    files = [
        ROOT / "Makefile",
        *(ROOT / ".ci").iterdir(),
        *(ROOT / "tests").rglob("*.py"),
        *(ROOT / "bench").rglob("*.py"),
    ]
    offenders = [
        f"{path.relative_to(ROOT)}:{number}"
        for path in files
        if path.resolve() != Path(__file__).resolve()
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
        if reaches_out.search(line)
    ]
    assert offenders == []


def test_listings_match_the_paper():
    """`examples/` keeps the paper's two listings verbatim. Where the developers' reference copy
    exists beside the repository, compare; a user's clone has none, and the test says so."""
    import pytest

    reference = ROOT.parent.joinpath("shared", "seed")
    if not reference.is_dir():
        pytest.skip("no reference copy of the paper's listings beside this clone (normal for a user's clone)")
    for name in ("listing1-differential-drive.dcml", "listing4-bart.dcml"):
        assert (ROOT / "examples" / name).read_bytes() == (reference / name).read_bytes(), name


def _loaded_after(code: str, prefixes: tuple[str, ...]) -> list[str]:
    """The modules starting with one of `prefixes` that a fresh interpreter has loaded after `code`."""
    probe = f"import sys\n{code}\nprint('LOADED', sorted(m for m in sys.modules if m.startswith({prefixes!r})))\n"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True, cwd=ROOT).stdout
    return ast.literal_eval(out.split("LOADED ", 1)[1].strip())


def test_reading_a_plan_scenario_imports_no_planning_module():
    """The `[plan]` table's reader is imported directly by the scenario layer: reading a plan scenario
    loads none of the planner (it loaded eight planning modules by name through importlib)."""
    code = "from dcml import scenario\nassert scenario.read('examples/bart-plan.toml').tables['plan'].goal"
    assert _loaded_after(code, ("dcml.planning",)) == []


def test_binding_a_scenario_generates_no_code():
    """BART's algebraic start is computed by walking its equations: binding a scenario, for a
    simulation or for the planner, generates and compiles no code (it generated the Python class)."""
    code = (
        "import dcml\nfrom dcml import scenario\nfrom dcml.scenario.plan import bind_plan\n"
        "s = scenario.read('examples/bart-s-curve.toml')\npath = scenario.locate_model(s)\n"
        "model = scenario.choose_model(s, list(dcml.load(path).models), str(path))\n"
        "assert scenario.bind_simulation(s, model).algebraic['theta'] == 0.7853981633974492\n"
        "assert bind_plan(scenario.read('examples/bart-plan.toml'), model).start\n"
    )
    assert _loaded_after(code, ("dcml.codegen", "dcml.numeric", "dcml.symbolic", "sympy")) == []
