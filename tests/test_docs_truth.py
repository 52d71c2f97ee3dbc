"""The lists that docs/architecture.md and the README state are the code's: the stages registered in
the cache of facts, the modules that write files, the code-generation targets, the README's map of
the layers. (The Layers table's rules are read by tests/test_layers.py itself.)"""

from __future__ import annotations

import ast
import json
import re
import subprocess
import sys
from pathlib import Path

from dcml.codegen.targets import ALL_TARGETS, PACKAGED, TARGETS, TITLES
from dcml_test_helpers import clean_env
from test_layers import MAY_IMPORT

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "server" / "dcml"
ARCHITECTURE = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
README = (ROOT / "README.md").read_text(encoding="utf-8")


def section(text: str, title: str) -> str:
    return text.split(f"\n## {title}\n", 1)[1].split("\n## ", 1)[0]


def table(text: str) -> list[list[str]]:
    """The rows of the first Markdown table in `text` (header and rule left out), as cells."""
    rows = [line for line in text.splitlines() if line.startswith("|")]
    return [[c.strip() for c in row.strip().strip("|").split("|")] for row in rows[2:]]


# -- the stages of a model ----------------------------------------------------------------------------

_REGISTERED = """
import importlib, json, pkgutil, dcml
from dcml.language import facts
for info in pkgutil.walk_packages(dcml.__path__, "dcml."):
    if not info.name.endswith("__main__"):
        importlib.import_module(info.name)
print(json.dumps({name: compute.__module__ for name, compute in facts.FACTS._stages.items()}))
"""


def registered_stages() -> dict[str, str]:
    """Every stage registered once each module of the package is imported (in a process of its own:
    this one's cache holds the tests' stages too), with the module that registers it."""
    done = subprocess.run(
        [sys.executable, "-c", _REGISTERED], capture_output=True, text=True, env=clean_env(), timeout=300, check=True
    )
    return json.loads(done.stdout.splitlines()[-1])


def test_the_stage_table_is_the_registered_stages():
    documented = {}
    for stage, _, who, _ in table(section(ARCHITECTURE, "A model's lifecycle")):
        registered_by = re.fullmatch(r"registered by `([\w.]+)`.*", who)
        if registered_by:  # parsed and checked are the core's, kept by Analyzer
            documented[stage] = registered_by[1]
    assert {"lowered", "analysed"} <= set(documented)
    assert documented == registered_stages()


# -- who writes files ---------------------------------------------------------------------------------

_OS = {"replace", "rename", "renames", "link", "symlink", "unlink", "remove", "rmdir", "removedirs", "mkdir"}
_OS |= {"makedirs", "truncate", "chmod", "fchmod", "chown", "fchown", "setxattr", "utime", "mkfifo"}
_SHUTIL = {"rmtree", "copy", "copy2", "copyfile", "copytree", "move"}
_TEMPFILE = {"mkstemp", "mkdtemp", "NamedTemporaryFile", "TemporaryFile", "TemporaryDirectory", "SpooledTemporaryFile"}
_METHODS = {"write_text", "write_bytes", "mkdir", "touch", "unlink", "rmdir", "symlink_to", "hardlink_to"}
_WRITE_FLAGS = ("O_WRONLY", "O_RDWR", "O_CREAT", "O_TRUNC", "O_APPEND")


def writes(source: str) -> list[tuple[int, str]]:
    """(line, call) of every call in `source` that creates, replaces or removes a file or folder:
    `open` for writing, `os.open` with a write flag, `os.replace`, `Path.write_bytes`, a temporary
    file or folder, `mkdir`, `shutil.rmtree`…"""
    tree = ast.parse(source)
    assigned: dict[str, str] = {}  # a name → what was assigned to it (for `flags = os.O_WRONLY | …`)
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign | ast.AugAssign):
            for target in node.targets if isinstance(node, ast.Assign) else [node.target]:
                if isinstance(target, ast.Name):
                    assigned[target.id] = assigned.get(target.id, "") + ast.unparse(node.value)
    found: list[tuple[int, int, str]] = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call) or not isinstance(node.func, ast.Attribute | ast.Name):
            continue
        f = node.func
        name = f.attr if isinstance(f, ast.Attribute) else f.id
        owner = f.value.id if isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name) else None
        if name == "open" and owner == "os":
            flags = node.args[1] if len(node.args) > 1 else None
            text = "" if flags is None else ast.unparse(flags)
            text += "".join(assigned.get(n.id, "") for n in ast.walk(flags) if isinstance(n, ast.Name)) if flags else ""
            if any(flag in text for flag in _WRITE_FLAGS) and ast.unparse(node.args[0]) != "os.devnull":
                found.append((node.lineno, node.col_offset, "os.open"))
        elif name == "open":
            builtin = isinstance(f, ast.Name) or owner == "io"  # open(path, mode); else path.open(mode)
            index = 1 if builtin else 0
            mode = node.args[index] if len(node.args) > index else None
            mode = next((k.value for k in node.keywords if k.arg == "mode"), mode)
            constant = isinstance(mode, ast.Constant)
            unknown = builtin and mode is not None and not constant  # a mode computed at run time: counted
            if (constant and any(c in str(mode.value) for c in "wax+")) or unknown:
                found.append((node.lineno, node.col_offset, "open"))
        elif (owner, name) in {("os", n) for n in _OS} | {("shutil", n) for n in _SHUTIL}:
            found.append((node.lineno, node.col_offset, f"{owner}.{name}"))
        elif owner == "tempfile" and name in _TEMPFILE:
            found.append((node.lineno, node.col_offset, f"tempfile.{name}"))
        elif isinstance(f, ast.Attribute) and name in _METHODS and owner != "os":
            found.append((node.lineno, node.col_offset, f".{name}"))
    return [(line, call) for line, _, call in sorted(found)]


def test_the_scan_finds_every_kind_of_write():
    source = (
        "import os, shutil, tempfile\n"
        "flags = os.O_WRONLY | os.O_CREAT\n"
        "open(p, 'wb'); open(p); open(p, mode); path.open('a'); docs.open(item)\n"
        "os.open(p, flags); os.open(p, os.O_RDONLY); os.open(os.devnull, os.O_WRONLY)\n"
        "os.replace(a, b); shutil.rmtree(d); tempfile.mkdtemp()\n"
        "p.write_bytes(b''); p.mkdir(); text.replace('a', 'b')\n"
    )
    assert [call for _, call in writes(source)] == [
        "open",
        "open",
        "open",
        "os.open",
        "os.replace",
        "shutil.rmtree",
        "tempfile.mkdtemp",
        ".write_bytes",
        ".mkdir",
    ]


def test_the_writers_table_is_the_modules_that_write():
    documented = {re.fullmatch(r"`([\w/.]+)`", row[0])[1] for row in table(section(ARCHITECTURE, "Who writes files"))}
    found = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        calls = writes(path.read_text(encoding="utf-8"))
        if calls:
            found[path.relative_to(PACKAGE).as_posix()] = calls
    assert sorted(documented) == sorted(found), f"the modules that write files, and how: {found}"


# -- the targets --------------------------------------------------------------------------------------

_NAME = r"`?(?:java|python|c|cpp|casadi)`?"
_TITLE = r"(?:Java|Python|C|C\+\+|CasADi)(?![\w+])"
_SEPARATOR = r"(?:\s*,\s*(?:(?:and|or)\s+)?|\s+(?:and|or)\s+|\||/)"
#: Three or more targets in a row, by their names or their titles: a list of the targets.
_LISTS = [re.compile(rf"(?<![\w`-]){item}(?:{_SEPARATOR}{item}){{2,}}(?![\w+])") for item in (_NAME, _TITLE)]
_IN_LIST = re.compile(r"java|python|c\+\+|cpp|casadi|c", re.IGNORECASE)


def target_lists(text: str) -> list[list[str]]:
    """Every list of three or more targets in `text`, as registry names."""
    by_title = {title.lower(): name for name, title in TITLES.items()}
    found = []
    for pattern in _LISTS:
        for match in pattern.finditer(text):
            words = _IN_LIST.findall(match.group())
            found.append([by_title.get(w.lower(), w.lower()) for w in words])
    return found


def documents() -> dict[str, str]:
    paths = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")), *sorted((ROOT / "editors").glob("*/README.md"))]
    return {p.relative_to(ROOT).as_posix(): p.read_text(encoding="utf-8") for p in paths}


def test_the_reader_of_target_lists():
    text = "targets java, python, c, cpp, casadi; `java`|`python`|`c`; Java, Python, C and C++; C and C++; a c, b"
    assert target_lists(text) == [list(TARGETS), ["java", "python", "c"], ["java", "python", "c", "cpp"]]


def test_every_list_of_targets_names_every_target():
    assert [t.name for t in ALL_TARGETS] == list(TARGETS)
    found = [(name, names) for name, text in documents().items() for names in target_lists(text)]
    assert [(name, names) for name, names in found if names != list(TARGETS)] == []
    assert len(found) >= 5


def test_every_paragraph_naming_the_c_family_and_java_names_casadi():
    """Prose that names Java, Python, C and C++ (the targets before CasADi) names CasADi too."""
    words = {"Java": r"\bJava\b", "Python": r"\bPython\b", "C": r"(?<![\w+-])C(?:99)?(?![\w+])", "C++": r"\bC\+\+"}
    missing = []
    for name, text in documents().items():
        for paragraph in re.split(r"\n\s*\n|\n(?=\s*[-|])", text):
            if all(re.search(w, paragraph) for w in words.values()) and "CasADi" not in paragraph:
                missing.append(f"{name}: {' '.join(paragraph.split())[:120]}")
    assert missing == []


def test_the_cli_help_lists_every_target():
    done = subprocess.run(
        [sys.executable, "-m", "dcml.cli.main", "generate", "--help"],
        capture_output=True,
        text=True,
        env=clean_env(COLUMNS="200"),
        timeout=60,
        check=True,
    )
    assert "{" + ",".join([*TARGETS, "all", *PACKAGED]) + "}" in done.stdout
    assert "Java, Python, C, C++ or CasADi" in done.stdout


# -- the README's map of the layers -------------------------------------------------------------------


def test_the_readme_maps_every_layer():
    """The README's layout map names every row of the Layers table (a folder or a top-level module)."""
    block = section(README, "Architecture").split("```", 2)[1]
    mapped = {m[1] for m in re.finditer(r"^server/dcml/([\w.]+)/?\s", block, re.MULTILINE)}
    assert sorted(mapped) == sorted(MAY_IMPORT)
