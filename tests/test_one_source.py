"""One source per fact: each fact of the language is written in one module, and every other place
reads it from there (or, where a file cannot import Python, a test here keeps its copy equal).

The rules read the package's source with `ast`, so a second spelling of a fact fails here before it
can drift from the first."""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

import pytest
from dcml.language.builtins import SECTION_ORDER
from hypothesis import given
from hypothesis import strategies as st

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "server" / "dcml"


def modules() -> Iterator[tuple[str, ast.Module]]:
    for path in sorted(PACKAGE.rglob("*.py")):
        yield path.relative_to(PACKAGE).as_posix(), ast.parse(path.read_text(encoding="utf-8"))


def literal_strings(node: ast.AST) -> set[str]:
    """The string constants that are direct elements of a tuple, list or set literal."""
    if isinstance(node, ast.Tuple | ast.List | ast.Set):
        return {e.value for e in node.elts if isinstance(e, ast.Constant) and isinstance(e.value, str)}
    return set()


def test_the_keywords_are_listed_only_in_builtins():
    """A tuple, list or set literal naming two section keywords or more, or `BEGIN` and `END`, is
    a second copy of the keyword table (`builtins.SECTIONS`, `MODEL_KEYWORDS`): read it instead."""
    sections = set(SECTION_ORDER)
    offenders = [
        f"{name}:{node.lineno}"
        for name, tree in modules()
        if name != "language/builtins.py"
        for node in ast.walk(tree)
        if len(literal_strings(node) & sections) >= 2 or {"BEGIN", "END"} <= literal_strings(node)
    ]
    assert offenders == []


def test_section_ranks_are_computed_only_in_builtins():
    """The paper's order gives each section its rank, and equations the rank after them: one
    table says it (`SectionDef.rank`, `EQUATIONS_RANK`); no module numbers the order again."""
    offenders = []
    for name, tree in modules():
        if name == "language/builtins.py":
            continue
        for node in ast.walk(tree):
            if (
                isinstance(node, ast.Call)
                and isinstance(node.func, ast.Name)
                and node.func.id in ("enumerate", "len")
                and any(isinstance(a, ast.Name) and a.id == "SECTION_ORDER" for a in node.args)
            ):
                offenders.append(f"{name}:{node.lineno}")
    assert offenders == []


def test_the_section_table():
    from dcml.language.builtins import EQUATIONS_RANK, KEYWORDS, REQUIRED_SECTIONS, SECTIONS, Kind, section_rank

    assert tuple(SECTIONS) == SECTION_ORDER == ("PACKAGE", "ACTION", "PARAM", "CONST", "CONFIG", "VAR")
    assert [s.rank for s in SECTIONS.values()] == list(range(len(SECTIONS)))
    assert len(SECTIONS) == EQUATIONS_RANK
    assert all(s.kind is None if k == "PACKAGE" else s.kind is Kind(k) for k, s in SECTIONS.items())
    assert {s.kind for s in SECTIONS.values()} - {None} == set(Kind)
    assert REQUIRED_SECTIONS == ("ACTION", "CONFIG")
    assert ("BEGIN", "END", *SECTION_ORDER) == KEYWORDS
    assert section_rank("CONFIG") == 4 and section_rank("NAME") == EQUATIONS_RANK


def test_per_section_texts_cover_exactly_the_sections():
    """Texts written per section (completion details, hover) exist for every section and no other word."""
    from dcml.language.builtins import KEYWORDS
    from dcml.language.services import completion, hover

    assert list(completion._SECTION_DOCS) == list(SECTION_ORDER)
    assert set(hover.KEYWORD_DOCS) == set(KEYWORDS)


def test_the_unused_codes_are_written_only_in_codes():
    """DCML501–504 (a declared name never used) mean one thing in several places: the checker
    reports them, a quick fix removes the name, the server tags them as unnecessary. All of them
    read `codes.UNUSED_BY_KIND`; no other module spells one of these codes."""
    import re

    unused = re.compile(r"DCML50[1-4]")
    offenders = [
        f"{name}:{node.lineno}"
        for name, tree in modules()
        if name != "language/codes.py"
        for node in ast.walk(tree)
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and unused.search(node.value)
    ]
    assert offenders == []


def test_the_unused_codes_table():
    from dcml.language.builtins import Kind
    from dcml.language.codes import CODES, UNUSED_BY_KIND, UNUSED_CODES

    assert UNUSED_BY_KIND == {
        Kind.ACTION: "DCML501",
        Kind.PARAM: "DCML502",
        Kind.CONST: "DCML503",
        Kind.VAR: "DCML504",
    }
    assert frozenset(UNUSED_BY_KIND.values()) == UNUSED_CODES
    assert all(CODES[code].title == f"unused {kind.noun}" for kind, code in UNUSED_BY_KIND.items())


# -- the prefix/suffix diff ---------------------------------------------------------------------


def test_the_prefix_suffix_diff_is_written_only_in_textdiff():
    """What two versions share at their start and end (re-splitting an edited document, the
    formatting edit, semantic token deltas) is computed by `textdiff.common_ends` alone: no other
    module scans two sequences side by side (`while … a[i] == b[i]`)."""

    def side_by_side(test: ast.expr) -> bool:
        return any(
            isinstance(node, ast.Compare)
            and isinstance(node.left, ast.Subscript)
            and len(node.comparators) == 1
            and isinstance(node.comparators[0], ast.Subscript)
            and ast.dump(node.left.slice) == ast.dump(node.comparators[0].slice)
            for node in ast.walk(test)
        )

    offenders = [
        f"{name}:{node.lineno}"
        for name, tree in modules()
        if name != "language/textdiff.py"
        for node in ast.walk(tree)
        if (isinstance(node, ast.While) and side_by_side(node.test))
        or (isinstance(node, ast.FunctionDef) and ("common_prefix" in node.name or "common_suffix" in node.name))
    ]
    assert offenders == []


def naive_ends(a, b) -> tuple[int, int]:
    prefix = 0
    limit = min(len(a), len(b))
    while prefix < limit and a[prefix] == b[prefix]:
        prefix += 1
    suffix = 0
    while suffix < limit - prefix and a[-1 - suffix] == b[-1 - suffix]:
        suffix += 1
    return prefix, suffix


@given(st.text("ab\r\n", max_size=12), st.text("ab\r\n", max_size=12))
def test_common_ends_of_texts(a: str, b: str):
    from dcml.language.textdiff import common_ends

    assert common_ends(a, b) == naive_ends(a, b)


@given(st.lists(st.integers(0, 2), max_size=12), st.lists(st.integers(0, 2), max_size=12))
def test_common_ends_of_integer_lists(a: list[int], b: list[int]):
    from dcml.language.textdiff import common_ends

    assert common_ends(a, b) == naive_ends(a, b)


# -- atomic writes --------------------------------------------------------------------------------


def test_files_are_replaced_only_by_the_atomic_module():
    """`dcml generate`, `dcml fmt` and the native simulation engine's build write through
    `dcml.atomic`: no other module makes temporary files or renames over a file. The one exception
    is the core's private cache of the parser table (`language/tablecache.py`), which must not
    import anything outside the core."""
    writers = {"atomic.py", "language/tablecache.py"}
    offenders = [
        f"{name}:{node.lineno}"
        for name, tree in modules()
        if name not in writers
        for node in ast.walk(tree)
        if isinstance(node, ast.Attribute)
        and node.attr in ("replace", "rename", "mkstemp", "NamedTemporaryFile")
        and isinstance(node.value, ast.Name)
        and node.value.id in ("os", "tempfile")
    ]
    assert offenders == []


def test_atomic_replace_sets_the_mode_and_leaves_no_temporary(tmp_path: Path):
    from dcml import atomic

    target = tmp_path / "a.txt"
    target.write_bytes(b"old")
    target.chmod(0o600)
    atomic.replace(target, b"new", 0o644)
    assert target.read_bytes() == b"new"
    assert target.stat().st_mode & 0o777 == 0o644
    assert [p.name for p in tmp_path.iterdir()] == ["a.txt"]


def test_atomic_replace_refused_at_the_last_moment_keeps_the_old_file(tmp_path: Path):
    from dcml import atomic

    target = tmp_path / "a.txt"
    target.write_bytes(b"old")

    def refuse() -> None:
        assert [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")], "the new text is written by now"
        raise RuntimeError("changed meanwhile")

    with pytest.raises(RuntimeError, match="changed meanwhile"):
        atomic.replace(target, b"new", 0o644, durable=True, before_replace=refuse)
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["a.txt"]


def test_atomic_replace_replaces_a_link_rather_than_following_it(tmp_path: Path):
    from dcml import atomic

    real = tmp_path / "real.txt"
    real.write_bytes(b"kept")
    link = tmp_path / "link.txt"
    link.symlink_to(real)
    atomic.replace(link, b"new", 0o644)
    assert not link.is_symlink() and link.read_bytes() == b"new"
    assert real.read_bytes() == b"kept"


# -- where statements begin and end ---------------------------------------------------------------


def cut(text: str) -> tuple[list[str], str]:
    from dcml.language.grammar import lexer
    from dcml.language.statements import split

    tokens, _ = lexer().tokenize(text)
    done, last = split(tokens, lambda t: t.type)
    return [" ".join(t.value for t in s) for s in done], " ".join(t.value for t in last)


@pytest.mark.parametrize(
    ("text", "done", "open_"),
    [
        ("ACTION : u; CONFIG : x;", ["ACTION : u ;", "CONFIG : x ;"], ""),
        ("ACTION : u CONFIG : x", ["ACTION : u"], "CONFIG : x"),  # a missing `;` before a keyword
        ("ACTION : u, CONFIG", [], "ACTION : u , CONFIG"),  # a keyword listed as a name
        ("ACTION : END", [], "ACTION : END"),
        ("BEGIN M ACTION", ["BEGIN M"], "ACTION"),  # `BEGIN Name` has no `;`
        ("BEGIN ; x", ["BEGIN", ";"], "x"),  # a BEGIN without its name stands alone
        ("d(x) = u END;", ["d ( x ) = u", "END ;"], ""),
        ("x = u BEGIN N", ["x = u", "BEGIN N"], ""),
    ],
)
def test_the_statement_rule(text: str, done: list[str], open_: str):
    assert cut(text) == (done, open_)


def test_the_parser_the_formatter_and_completion_cut_statements_by_one_rule():
    """Error recovery, the formatter and the editor context read one splitter (over terminal
    names), so a keyword misused as a name after `:` ends no statement for any of them."""
    from dcml.language import analyze
    from dcml.language.services.context import Place, context_at

    text = "BEGIN M\nACTION : BEGIN x, "
    ctx = context_at(analyze(text), len(text))
    assert (ctx.place, ctx.section) == (Place.DECLARATION, "ACTION")  # as the parser reads it: an ACTION list

    modules_using = {
        name
        for name, tree in modules()
        for node in ast.walk(tree)
        if isinstance(node, ast.ImportFrom) and (node.module or "").endswith("statements")
    }
    assert {"language/parser.py", "language/formatter.py", "language/services/context.py"} <= modules_using


# -- the editors' copies of the section keywords --------------------------------------------------


def test_the_editors_list_the_section_keywords_of_the_core():
    """Editor files cannot import the core's table: each copy of the section keywords (Neovim's
    syntax and indentation, Emacs's mode, the TextMate grammar) is kept equal to it here."""
    import json
    import re

    from dcml.language.builtins import MODEL_KEYWORDS

    editors = ROOT / "editors"
    syntax = (editors / "nvim" / "syntax" / "dcml.vim").read_text(encoding="utf-8")
    (line,) = re.findall(r"^syntax keyword dcmlSection (.*)$", syntax, re.M)
    assert line.split() == list(SECTION_ORDER)
    indent = (editors / "nvim" / "indent" / "dcml.vim").read_text(encoding="utf-8")
    (listed,) = re.findall(r"^let s:sections = \[(.*)\]$", indent, re.M)
    assert re.findall(r"'(\w+)'", listed) == list(SECTION_ORDER)
    mode = (editors / "emacs" / "dcml-mode.el").read_text(encoding="utf-8")

    def elisp(name: str) -> list[str]:
        (found,) = re.findall(rf"\(defconst {name}\s+'\(([^)]*)\)", mode)
        return re.findall(r'"(\w+)"', found)

    assert elisp("dcml-section-keywords") == list(SECTION_ORDER)
    assert elisp("dcml-model-keywords") == list(MODEL_KEYWORDS)
    grammar = json.loads((ROOT / "grammar" / "dcml.tmLanguage.json").read_text(encoding="utf-8"))
    words = re.search(r"\(([A-Z|]+)\)", grammar["repository"]["sections"]["match"])
    assert words is not None and set(words.group(1).split("|")) == set(SECTION_ORDER)


# -- the lists of code-generation targets --------------------------------------------------------


def target_lists(text: str) -> Iterator[tuple[int, set[str]]]:
    """Every run of three or more target names or titles written as a list (`java, python, c`,
    `Java, Python, C or C++`, `java|python|c`, `"java", "python"`…), by line, with the targets named."""
    import re

    from dcml.codegen.targets import ALL_TARGETS

    words = {w.lower(): t.name for t in ALL_TARGETS for w in (t.name, t.title)}
    name = "|".join(sorted((re.escape(w) for w in words), key=len, reverse=True))
    token = rf"""[`"']?(?:{name})[`"']?"""
    separator = r"""(?:\s*[,|/]\s*(?:or\s+|and\s+)?|\s+(?:or|and)\s+)"""
    run = re.compile(rf"(?<![\w+.-]){token}(?:{separator}{token}){{2,}}(?![\w+])", re.I)
    for found in run.finditer(text):
        named = {words[w.lower()] for w in re.findall(rf"(?<![\w+])(?:{name})(?![\w+])", found[0], re.I)}
        yield text.count("\n", 0, found.start()) + 1, named


def test_every_list_of_the_targets_names_every_target():
    """The CLI's help, the README and the docs, the editors' settings and READMEs listed "java,
    python, c, cpp" after casadi became a target. A list naming all targets but one is a list that
    forgot one (shorter ones compare a few targets and may stand)."""
    from dcml.codegen.targets import TARGETS

    places = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")), *sorted(PACKAGE.rglob("*.py"))]
    editors = ROOT / "editors"
    places += [p for p in sorted(editors.rglob("*")) if p.suffix in {".md", ".json", ".ts", ".el", ".lua", ".vim"}]
    places = [p for p in places if "node_modules" not in p.parts and p.is_file()]
    short = []
    seen = 0
    for path in places:
        for line, named in target_lists(path.read_text(encoding="utf-8")):
            seen += len(named) == len(TARGETS)
            if len(named) == len(TARGETS) - 1:
                missing = set(TARGETS) - named
                short.append(f"{path.relative_to(ROOT)}:{line}: lists every target but {missing.pop()}")
    assert not short, "\n".join(short)
    assert seen >= 8  # the scan finds the lists it checks (the README's, VS Code's settings, Neovim's…)


@pytest.mark.parametrize(
    ("text", "named"),
    [
        ("generate Java, Python, C or C++ code", {"java", "python", "c", "cpp"}),
        ("--target java|python|c|cpp|casadi|all", {"java", "python", "c", "cpp", "casadi"}),
        ('["java", "python", "c"]', {"java", "python", "c"}),
        ("in C and C++", None),  # two: no list
        ("a, b, c, d", None),
    ],
)
def test_the_scan_for_lists_of_targets(text: str, named: set[str] | None):
    found = list(target_lists(text))
    assert found == ([(1, named)] if named else [])
