"""The architecture's rules (docs/architecture.md, "Layers"): which layer may import which, and which
third-party libraries each may import; the language core is pure Python on lark, and `dcml-check`
runs without the heavy libraries. The rules are read from the table in docs/architecture.md: it is
their one source, and a folder or top-level module without a row fails here."""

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
ARCHITECTURE = ROOT / "docs" / "architecture.md"
#: The package itself: its top-level modules (`__init__.py`'s `__version__`, `atomic`, `outputs`…).
PACKAGE_LAYER = "dcml"


def _names(cell: str) -> set[str]:
    """The `backticked` names of a table cell, leaving out the notes in parentheses."""
    return set(re.findall(r"`([^`]+)`", re.sub(r"\([^()]*\)", "", cell)))


def layer_table(text: str | None = None) -> list[tuple[str, set[str], set[str]]]:
    """docs/architecture.md's Layers table, in its order: (row, dcml layers, libraries) of each row,
    a row being a folder (`cli`) or a top-level module (`atomic.py`); the one source of the rules."""
    text = ARCHITECTURE.read_text(encoding="utf-8") if text is None else text
    section = text.split("\n## Layers\n", 1)[1].split("\n## ", 1)[0]
    rows = []
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if not line.startswith("| `") or len(cells) != 4:
            continue
        named = re.fullmatch(r"`([\w.]+?)/?`", cells[0])
        assert named, f"a row of the Layers table names no folder nor module: {cells[0]}"
        rows.append((named[1], _names(cells[2]), _names(cells[3])))
    return rows


TABLE = layer_table()
#: row → the other dcml layers its modules may import (docs/architecture.md, "Layers"), with the
#: package itself (PACKAGE_LAYER) for every row but the core's.
MAY_IMPORT: dict[str, set[str]] = {
    name: layers | ({PACKAGE_LAYER} if name != "language" else set()) for name, layers, _ in TABLE
}
#: row → the libraries beyond the standard library it may import.
LIBRARIES: dict[str, set[str]] = {name: libraries for name, _, libraries in TABLE}
FOLDERS = {name for name in MAY_IMPORT if not name.endswith(".py")}


def layer_of(path: Path) -> str:
    """The row of a module: its folder, or its own name for a top-level module."""
    parts = path.relative_to(PACKAGE).parts
    return parts[0]


def imports(path: Path, text: str | None = None) -> list[tuple[str, int, bool]]:
    """(absolute module name, line, at module level) of every import in `path` (or in `text`, as if
    it were that file's), relative ones resolved; imports by string too (`dynamic_imports`)."""
    package = ["dcml", *path.relative_to(PACKAGE).parts[:-1]]
    tree = ast.parse(path.read_text(encoding="utf-8") if text is None else text)
    top = {id(node) for node in tree.body}
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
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
    return found + [(module, line, False) for module, line in dynamic_imports(path, tree)]


#: A string that is a dotted module name, maybe with `:function` (an entry point's spelling).
MODULE_TEXT = re.compile(r"dcml(\.[A-Za-z_]\w*)+(:[A-Za-z_]\w*)?")


def is_module(name: str) -> bool:
    """Whether `name` (dcml.x.y) is a module or a package of server/dcml."""
    where = PACKAGE.joinpath(*name.split(".")[1:])
    return where.with_suffix(".py").is_file() or (where / "__init__.py").is_file()


def dynamic_imports(path: Path, tree: ast.Module) -> list[tuple[str, int]]:
    """(module, line) of the modules `path` imports by string, so that a string cannot hide a step
    down the ladder: `importlib.import_module` or `__import__` of a literal, of an f-string (its
    literal beginning: `f"dcml.cli.{name}"` is dcml.cli; `import_module(f".{name}", __name__)` the
    module's own package), and any other string naming a dcml module (a table of
    `"dcml.x.y:function"` entries that a variable later imports). Docstrings are prose, not imports."""
    parts = path.relative_to(PACKAGE).with_suffix("").parts
    own = ["dcml", *(parts[:-1] if parts[-1] == "__init__" else parts)]  # what `__name__` names

    def absolute(text: str) -> str:
        level = len(text) - len(text.lstrip("."))
        if not level:
            return text
        return ".".join([*own[: len(own) - level + 1], text[level:]]).rstrip(".")

    docstrings = {
        id(node.body[0].value)
        for node in ast.walk(tree)
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef)
        and node.body
        and isinstance(node.body[0], ast.Expr)
        and isinstance(node.body[0].value, ast.Constant)
    }
    found, seen = [], set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and node.args:
            function = node.func.attr if isinstance(node.func, ast.Attribute) else getattr(node.func, "id", None)
            argument = node.args[0]
            if function in ("import_module", "__import__"):
                if isinstance(argument, ast.JoinedStr):  # its literal beginning
                    first = argument.values[0] if argument.values else None
                    text = first.value if isinstance(first, ast.Constant) else ""
                    seen.update(id(v) for v in argument.values)
                else:
                    text = argument.value if isinstance(argument, ast.Constant) else ""
                    seen.add(id(argument))
                if isinstance(text, str) and text:
                    found.append((absolute(text.rstrip(".") if text.strip(".") else text), node.lineno))
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Constant)
            and isinstance(node.value, str)
            and id(node) not in docstrings | seen
            and MODULE_TEXT.fullmatch(node.value)
        ):
            module = node.value.partition(":")[0]
            if is_module(module):
                found.append((module, node.lineno))
    return found


def imported_layer(module: str) -> str | None:
    """The dcml layer a module name belongs to: a folder, or PACKAGE_LAYER for the package itself and
    its top-level modules (None for a module outside dcml)."""
    parts = module.split(".")
    if parts[0] != "dcml":
        return None
    return parts[1] if len(parts) > 1 and parts[1] in FOLDERS else PACKAGE_LAYER


def test_the_layer_table_covers_every_folder():
    """Every folder of the package and every top-level module has its row, and every row its folder
    or module: a new layer fails here until docs/architecture.md's table has its row."""
    folders = {p.name for p in PACKAGE.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    modules = {p.name for p in PACKAGE.glob("*.py")}
    missing, gone = sorted((folders | modules) - set(MAY_IMPORT)), sorted(set(MAY_IMPORT) - folders - modules)
    assert not missing, f"no row in docs/architecture.md's Layers table for {missing}: add one (and its rules)"
    assert not gone, f"rows of docs/architecture.md's Layers table for nothing in server/dcml: {gone}"
    assert len(TABLE) == len(MAY_IMPORT), "a row is written twice"


def test_the_layers_form_a_ladder():
    """Each folder imports only folders above it in the table; the names in the table are rows."""
    above: set[str] = set()
    for name, layers, _ in TABLE:
        assert layers <= set(MAY_IMPORT), f"{name}: no row for {sorted(layers - set(MAY_IMPORT))}"
        if not name.endswith(".py"):
            assert layers <= above, f"{name} may import {sorted(layers - above)}, which are not above it"
        above.add(name)
    assert not {"lsp", "cli"} & (MAY_IMPORT["lsp"] | MAY_IMPORT["cli"]), "the front ends never import each other"


def test_the_table_is_read_as_written():
    """The reader of the table itself: names in backticks, notes in parentheses left out."""
    text = (
        "# Architecture\n\n## Layers\n\n"
        "| folder | what | may import (dcml) | may import (libraries) |\n|---|---|---|---|\n"
        "| `planning/` | plans (a `[plan]` table) | `language`, `simulation` | `ompl` (inside `f`), `numpy` |\n"
        "| `__init__.py` | the API | `language`, `codegen` (inside `generate` only) | none |\n\n## Next\n"
        "| `ignored/` | after the section | `x` | `y` |\n"
    )
    assert layer_table(text) == [
        ("planning", {"language", "simulation"}, {"ompl", "numpy"}),
        ("__init__.py", {"language", "codegen"}, set()),
    ]


def test_each_layer_imports_only_the_layers_and_libraries_it_may():
    stdlib = set(sys.stdlib_module_names)
    problems = []
    for path in sorted(PACKAGE.rglob("*.py")):
        layer = layer_of(path)
        for module, line, _ in imports(path):
            where = f"{path.relative_to(ROOT)}:{line}"
            other = imported_layer(module)
            if other is None:
                library = module.split(".")[0]
                if library not in stdlib and library not in LIBRARIES[layer]:
                    problems.append(f"{where}: the {layer} layer imports {library}")
            elif other == PACKAGE_LAYER and layer.endswith(".py"):
                continue  # the top-level modules may import each other
            elif other != layer and other not in MAY_IMPORT[layer]:
                problems.append(f"{where}: the {layer} layer imports dcml.{other} ({module})")
    assert problems == []


def test_the_package_itself_loads_only_the_core():
    """`import dcml` costs the core only: the package's other imports are inside the functions that need them."""
    eager = [m for m, _, top in imports(PACKAGE / "__init__.py") if top and imported_layer(m) not in (None, "language")]
    assert "codegen" in MAY_IMPORT["__init__.py"]  # (inside `generate` only)
    assert eager == []


def test_the_rules_catch_a_forbidden_import():
    """The checker of the rules itself: imports that break them are resolved like real ones and found."""
    text = (
        "from ..lsp import server\nfrom ..cli.main import main\n\ndef f():\n    import sympy.core\n"
        'READERS = {"plan": "dcml.planning.solve:ompl"}\n'
    )
    found = [(m, imported_layer(m), top) for m, _, top in imports(PACKAGE / "codegen" / "probe.py", text)]
    assert found == [
        ("dcml.lsp", "lsp", True),
        ("dcml.cli.main", "cli", True),
        ("sympy.core", None, False),
        ("dcml.planning.solve", "planning", False),
    ]
    assert not {"lsp", "cli"} & MAY_IMPORT["codegen"] and "sympy" not in LIBRARIES["codegen"]


def test_the_rules_see_imports_by_string():
    """A module imported by string is an import too: a literal, an f-string's literal beginning, the
    codegen's relative `import_module(f".{target}", __name__)`, and a table of "module:function"
    entries; a docstring naming a module is not."""
    text = (
        '"""Mentions dcml.cli.main in prose."""\n'
        "import importlib\n"
        "from importlib import import_module\n"
        'TABLE = {"plan": "dcml.lsp.server:create_server"}\n'
        "def f(name):\n"
        '    importlib.import_module("dcml.planning.table")\n'
        '    import_module(f"dcml.cli.{name}")\n'
        '    return import_module(f".{name}", __name__)\n'
    )
    found = [(m, line) for m, line, _ in imports(PACKAGE / "codegen" / "probe.py", text) if m.startswith("dcml")]
    assert sorted(found) == [
        ("dcml.cli", 7),
        ("dcml.codegen.probe", 8),
        ("dcml.lsp.server", 4),
        ("dcml.planning.table", 6),
    ]
    assert [imported_layer(m) for m, _ in sorted(found)] == ["cli", "codegen", "lsp", "planning"]


def private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


#: (file, name) of private names another module may use, each with its reason: none (what another
#: module needs is public); an entry here is a debt to pay, not a pattern.
PRIVATE_USES: dict[tuple[str, str], str] = {}


def private_uses(path: Path, text: str | None = None) -> list[tuple[int, str, str]]:
    """(line, the use, the name) of every private name of another dcml module that `path` (or `text`,
    as if it were that file's) uses: `from x import _name`, or `_name` of a module it imported."""
    package = ["dcml", *path.relative_to(PACKAGE).parts[:-1]]
    tree = ast.parse(path.read_text(encoding="utf-8") if text is None else text)
    modules: dict[str, str] = {}  # local name → the dcml module it is bound to
    uses = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level == 0:
                base = node.module or ""
            else:
                base = ".".join(package[: len(package) - node.level + 1] + ([node.module] if node.module else []))
            if not base.startswith("dcml"):
                continue
            for alias in node.names:
                if is_module(f"{base}.{alias.name}"):
                    modules[alias.asname or alias.name] = f"{base}.{alias.name}"
                if private(alias.name):
                    uses.append((node.lineno, f"from {base} import {alias.name}", alias.name))
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("dcml") and alias.asname:
                    modules[alias.asname] = alias.name
    for node in ast.walk(tree):
        attribute = isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and private(node.attr)
        if attribute and node.value.id in modules:
            uses.append((node.lineno, f"{modules[node.value.id]}.{node.attr}", node.attr))
    return sorted(uses)


def test_no_module_uses_another_modules_private_names():
    """`from x import _name` and `module._name` across modules hide a module's real interface: what
    another module needs is public (a name without the underscore), so a change to it is seen."""
    problems = []
    for path in sorted(PACKAGE.rglob("*.py")):
        where = str(path.relative_to(ROOT))
        problems += [
            f"{where}:{line}: {use}" for line, use, name in private_uses(path) if (where, name) not in PRIVATE_USES
        ]
    assert problems == []


def test_every_listed_private_use_still_occurs():
    """A listed private use whose module no longer uses that name is dropped from PRIVATE_USES."""
    stale = [
        (where, name)
        for where, name in sorted(PRIVATE_USES)
        if not (ROOT / where).is_file() or name not in {n for _, _, n in private_uses(ROOT / where)}
    ]
    assert stale == [], "drop these entries of PRIVATE_USES"


def test_the_private_name_rule_catches_both_spellings():
    """The rule itself: another module's private names, imported or reached through the module, are
    found; its public names, a private name of a library, and a module's own are not."""
    text = (
        "import os\n"
        "from . import input_files\n"
        "from .input_files import _raise, read\n"
        "from ..language import facts as v\n"
        "_mine = os._exit\n"
        "input_files._search, v._cache, input_files.read, _mine\n"
    )
    found = [use for _, use, _ in private_uses(PACKAGE / "cli" / "probe.py", text)]
    assert found == [
        "from dcml.cli.input_files import _raise",
        "dcml.cli.input_files._search",
        "dcml.language.facts._cache",
    ]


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
    loads none of the planner but its plain data, the accepted options and what a plan is asked
    (`request`, which the reader builds; it loaded eight planning modules by name through importlib)."""
    code = "from dcml import scenario\nassert scenario.read('examples/bart-plan.toml').tables['plan'].goal"
    loaded = _loaded_after(code, ("dcml.planning",))
    assert loaded == ["dcml.planning", "dcml.planning.planners", "dcml.planning.request"]


def test_binding_a_scenario_generates_no_code():
    """BART's algebraic start is computed by walking its equations: binding a scenario, for a
    simulation or for the planner, generates and compiles no code (it generated the Python class)."""
    code = (
        "import dcml\nfrom dcml import scenario\nfrom dcml.scenario.plan_binding import bind_plan\n"
        "s = scenario.read('examples/bart-s-curve.toml')\npath = scenario.locate_model(s)\n"
        "model = scenario.choose_model(s, list(dcml.load(path).models), str(path))\n"
        "assert scenario.bind_simulation(s, model).algebraic['theta'] == 0.7853981633974492\n"
        "assert bind_plan(scenario.read('examples/bart-plan.toml'), model).start\n"
    )
    assert _loaded_after(code, ("dcml.codegen", "dcml.numeric", "dcml.symbolic", "sympy")) == []
