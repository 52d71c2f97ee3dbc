"""`dcml fmt` (issue 2, item 7): the canonical layout, comment preservation, idempotence, meaning
preservation, refusal on syntax errors, and the command line."""

from __future__ import annotations

import dataclasses
import io
import stat
import subprocess
import sys
from pathlib import Path

import pytest
from dcml.cli.main import main
from dcml.language import Kind, analyze
from dcml.language.formatter import FormatError, format_text
from dcml.language.grammar import lark_parser
from dcml_test_helpers import clean_env, example_paths, seed_paths
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

# -- helpers --------------------------------------------------------------------------------


def _plain(node):
    """A syntax node as nested tuples, without positions (spans differ after formatting)."""
    if dataclasses.is_dataclass(node):
        fields = [f.name for f in dataclasses.fields(node) if not f.name.endswith("span")]
        return (type(node).__name__, *(_plain(getattr(node, name)) for name in fields))
    if isinstance(node, tuple):
        return tuple(_plain(n) for n in node)
    return node


def structure(text: str) -> tuple[list, list[str]]:
    """What a document means: its models (names, package, docs, declarations by kind, equations
    with expression trees, evaluation order) and its diagnostic codes. DCML207 (sections out of
    order) is left out: fixing the order is the formatter's job."""
    doc = analyze(text)
    models = [
        (
            m.name,
            m.package,
            m.doc,
            {kind: [(d.name, d.doc, d.value, d.value_text) for d in m.of_kind(kind)] for kind in Kind},
            [(e.label, _plain(e.expr)) for e in m.equations],
            [e.label for e in m.order],
        )
        for m in doc.models
    ]
    return models, sorted(d.code for d in doc.diagnostics if d.code != "DCML207")


def comments(text: str) -> list[str]:
    """Every comment, in order (line comments without trailing white space)."""
    found = []
    for tok in lark_parser().lex(text, dont_ignore=True):
        if tok.type == "LINE_COMMENT":
            found.append(str(tok).rstrip(" \t\r"))
        elif tok.type == "BLOCK_COMMENT":
            found.append(str(tok))
    return found


def tokens(text: str) -> list[str]:
    """Every token but comments, in order (lark's own lexer: independent of the core's)."""
    found = lark_parser().lex(text, dont_ignore=True)
    return [str(t) for t in found if t.type not in ("LINE_COMMENT", "BLOCK_COMMENT") and not t.isspace()]


def assert_formats_well(text: str) -> str:
    """Formatting is idempotent and keeps every comment, every token and the meaning."""
    out = format_text(text)
    assert format_text(out) == out, "not idempotent"
    assert out.endswith("\n") and not out.endswith("\n\n")
    assert structure(out) == structure(text)
    assert not any(d.code == "DCML207" for d in analyze(out).diagnostics), "sections still out of order"
    assert sorted(comments(out)) == sorted(comments(text))
    assert sorted(tokens(out)) == sorted(tokens(text))
    if not any(d.code == "DCML207" for d in analyze(text).diagnostics):  # nothing moved
        assert comments(out) == comments(text)
        assert tokens(out) == tokens(text)
    return out


def corpus() -> list[Path]:
    return example_paths()


# -- the paper's listings -------------------------------------------------------------------

BART = """\
BEGIN Bart
PACKAGE : robotics.models;
ACTION : left_f_s, right_f_s, left_r_s, right_r_s;
PARAM : tt_wheel_half_axis, tt_wheel_radius, tt_steer_offset;
CONFIG : x, y, theta, x_front, y_front, phi_front, x_rear, y_rear, phi_rear;
VAR : k;
k = tt_steer_offset / tt_wheel_half_axis;
d(x_front) = (tt_wheel_radius / 2) * (((cos(phi_front) - k * sin(phi_front)) * right_f_s) + ((cos(phi_front) + k * sin(phi_front)) * left_f_s));
d(y_front) = (tt_wheel_radius / 2) * (((sin(phi_front) + k * cos(phi_front)) * right_f_s) + ((sin(phi_front) - k * cos(phi_front)) * left_f_s));
d(phi_front) = (tt_wheel_radius / (2 * tt_wheel_half_axis)) * (right_f_s - left_f_s);
d(x_rear) = (tt_wheel_radius / 2) * (((cos(phi_rear) - k * sin(phi_rear)) * right_r_s) + ((cos(phi_rear) + k * sin(phi_rear)) * left_r_s));
d(y_rear) = (tt_wheel_radius / 2) * (((sin(phi_rear) + k * cos(phi_rear)) * right_r_s) + ((sin(phi_rear) - k * cos(phi_rear)) * left_r_s));
d(phi_rear) = (tt_wheel_radius / (2 * tt_wheel_half_axis)) * (right_r_s - left_r_s);
x = (x_front + x_rear) / 2;
y = (y_front + y_rear) / 2;
theta = atan2((y_front - y_rear), (x_front - x_rear)) + (pi / 4);
END;
"""  # noqa: E501 — the paper's lines


DIFFERENTIAL_DRIVE = """\
BEGIN DifferentialDrive
PACKAGE : robotics.models;
ACTION : u_l, u_r;
PARAM : L, r;
CONFIG : x, y, theta;
d(x) = r / 2 * (u_l + u_r) * cos(theta);
d(y) = r / 2 * (u_l + u_r) * sin(theta);
d(theta) = (r / L) * (u_r - u_l);
END;
"""


def test_listing1_is_canonical_already():
    text = seed_paths()[0].read_text(encoding="utf-8")
    assert text == DIFFERENTIAL_DRIVE
    assert format_text(text) == DIFFERENTIAL_DRIVE


def test_listing4_only_gets_spaces_around_operators_and_after_commas():
    assert format_text(seed_paths()[1].read_text(encoding="utf-8")) == BART


@pytest.mark.parametrize("path", corpus(), ids=lambda p: f"{p.parent.name}/{p.name}")
def test_every_example_formats_idempotently_keeping_comments_and_meaning(path: Path):
    assert_formats_well(path.read_text(encoding="utf-8"))


# -- layout ---------------------------------------------------------------------------------


def test_canonical_spacing():
    messy = (
        "BEGIN   Robot ACTION:u,w ;PARAM :r,L;CONST: g=9.81 ,k= -2,h = +.5;\n"
        "PACKAGE:robotics . models;CONFIG :x ,y;VAR:v;\n"
        "v=r*u/ 2;d( x )=v*cos ( w )-- x;d(y)=atan2 ( y ,x )+(( L ))^-2*-g^k;END ;"
    )
    assert format_text(messy) == (
        "BEGIN Robot\n"
        "PACKAGE : robotics.models;\n"
        "ACTION : u, w;\n"
        "PARAM : r, L;\n"
        "CONST : g = 9.81, k = -2, h = +.5;\n"
        "CONFIG : x, y;\n"
        "VAR : v;\n"
        "v = r * u / 2;\n"
        "d(x) = v * cos(w) - -x;\n"
        "d(y) = atan2(y, x) + ((L)) ^ -2 * -g ^ k;\n"
        "END;\n"
    )


def test_numbers_parentheses_and_signs_are_kept_as_written():
    text = "BEGIN M\nACTION : u;\nCONFIG : x;\nd(x) = ((1e-3)) * (-(u)) + 2.5E+4 - .5 * 3. + +u - -u;\nEND;\n"
    assert format_text(text) == text


def test_blank_lines():
    text = (
        "\n\n\nBEGIN A\n\n\nACTION : u;\n\n\n\nCONFIG : x;\nd(x) = u;\n\n\nEND;\n\n\n\n"
        "BEGIN B\nACTION : u;\nCONFIG : x;\nd(x) = u;\n\nEND;\nBEGIN C\nACTION : u;\nCONFIG : x;\nd(x) = u;\nEND;"
    )
    assert format_text(text) == (
        "BEGIN A\nACTION : u;\n\nCONFIG : x;\nd(x) = u;\nEND;\n\n"
        "BEGIN B\nACTION : u;\nCONFIG : x;\nd(x) = u;\nEND;\n\n"
        "BEGIN C\nACTION : u;\nCONFIG : x;\nd(x) = u;\nEND;\n"
    )


def test_a_statement_without_comments_goes_on_one_line():
    text = "BEGIN M\nACTION :\n  u,\n  w;\nCONFIG : x;\nd(x) =\n    u\n    + w;\nEND;\n"
    assert format_text(text) == "BEGIN M\nACTION : u, w;\nCONFIG : x;\nd(x) = u + w;\nEND;\n"


def test_line_endings():
    crlf = "BEGIN M\r\nACTION : u;\r\nCONFIG : x;\r\nd(x) = u;  /* two\r\nlines */\r\nEND;\r\n"
    assert format_text(crlf) == crlf
    mixed = "BEGIN M\r\nACTION : u;\nCONFIG : x;  // c\r\nd(x) = u;\nEND;"
    assert format_text(mixed) == "BEGIN M\nACTION : u;\nCONFIG : x;  // c\nd(x) = u;\nEND;\n"


# -- comments -------------------------------------------------------------------------------


def test_comments_stay_where_they_were():
    text = (
        "// file header\n\n"
        "/** The robot. */\n\n"
        "BEGIN M   // the model\n"
        "// leading, on its own line\n"
        "ACTION : /** speed [m/s] */ v , /* turn */w;   // trailing\n"
        "CONFIG : x;/* first */ /* second */\n"
        "d(x) = v * /* inline */ cos( w ) ;\n"
        "/* a block\n"
        "   over   two lines */\n"
        "END;   // done\n"
        "// file footer\n"
    )
    assert format_text(text) == (
        "// file header\n\n"
        "/** The robot. */\n"
        "BEGIN M  // the model\n"
        "// leading, on its own line\n"
        "ACTION : /** speed [m/s] */ v, /* turn */ w;  // trailing\n"
        "CONFIG : x;  /* first */ /* second */\n"
        "d(x) = v * /* inline */ cos(w);\n"
        "/* a block\n"
        "   over   two lines */\n"
        "END;  // done\n"
        "// file footer\n"
    )
    out = assert_formats_well(text)
    assert analyze(out).model().doc == "The robot."
    assert analyze(out).model().actions[0].doc == "speed [m/s]"


def test_a_line_comment_inside_a_statement_breaks_the_line():
    text = "BEGIN M\nACTION : u, w;\nCONFIG : x;\nd(x) = u // the speed\n + w // the turn\n;\nEND;\n"
    assert format_text(text) == (
        "BEGIN M\nACTION : u, w;\nCONFIG : x;\nd(x) = u  // the speed\n    + w  // the turn\n    ;\nEND;\n"
    )


def test_a_statement_with_comments_keeps_its_line_breaks():
    """A list's continuation lines line up under its first name, an equation's are indented by four."""
    text = (
        "BEGIN M\n"
        "ACTION : /** speed */ v,\n"
        "         /** turn rate, over\n"
        "             two lines */ w;\n"
        "CONFIG : x;\n"
        "d(x) = v /* forward */\n"
        "       + w;\n"
        "END;\n"
    )
    assert format_text(text) == (
        "BEGIN M\n"
        "ACTION : /** speed */ v,\n"
        "         /** turn rate, over\n"
        "             two lines */ w;\n"
        "CONFIG : x;\n"
        "d(x) = v /* forward */\n"
        "    + w;\n"
        "END;\n"
    )
    assert [d.doc for d in analyze(format_text(text)).model().actions] == ["speed", "turn rate, over\ntwo lines"]


def test_aligned_line_comments_continue_a_trailing_comment():
    text = (
        "BEGIN M\nACTION : u;\nCONFIG : x;\n"
        "d(x) = u;      // first line of a long remark\n"
        "               // and its second line\n"
        "// about END\n"
        "END;\n"
    )
    assert format_text(text) == (
        "BEGIN M\nACTION : u;\nCONFIG : x;\n"
        "d(x) = u;  // first line of a long remark\n"
        "           // and its second line\n"
        "// about END\n"
        "END;\n"
    )


def test_the_next_models_doc_comment_moves_above_its_begin():
    text = (
        "BEGIN A ACTION : u; CONFIG : x; d(x) = u; END; /** doc of B */ BEGIN B ACTION : u; CONFIG : x; d(x) = u; END;"
    )
    out = format_text(text)
    assert "END;\n\n/** doc of B */\nBEGIN B\n" in out
    assert analyze(out).model("B").doc == "doc of B"


def test_comments_between_models_are_kept():
    text = (
        "BEGIN A ACTION : u; CONFIG : x; d(x) = u; END;\n"
        "// between A and B\n\n\n"
        "// more\n"
        "/** B */\n\n"
        "BEGIN B ACTION : u; CONFIG : x; d(x) = u; END;\n"
    )
    out = format_text(text)
    assert "END;\n\n// between A and B\n\n// more\n/** B */\nBEGIN B\n" in out
    assert_formats_well(text)


def test_sections_move_into_the_papers_order_with_their_comments():
    text = (
        "BEGIN M\n"
        "// the state\n"
        "CONFIG : x, y;  // planar\n"
        "d(x) = k;\n"
        "\n"
        "// temporaries\n"
        "VAR : k;\n"
        "k = u * /* gain */ g;\n"
        "CONST : /** gain */ g = 2;\n"
        "/* inputs */\n"
        "ACTION : u;\n"
        "d(y) = 0;\n"
        "PACKAGE : a.b;  // where the code goes\n"
        "END;\n"
    )
    assert format_text(text) == (
        "BEGIN M\n"
        "PACKAGE : a.b;  // where the code goes\n"
        "/* inputs */\n"
        "ACTION : u;\n"
        "CONST : /** gain */ g = 2;\n"
        "// the state\n"
        "CONFIG : x, y;  // planar\n"
        "\n"
        "// temporaries\n"
        "VAR : k;\n"
        "d(x) = k;\n"
        "k = u * /* gain */ g;\n"
        "d(y) = 0;\n"
        "END;\n"
    )
    assert_formats_well(text)


# -- refusal and semantic errors ------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "code"),
    [
        ("BEGIN M ACTION : u; CONFIG : x; d(x) = u END;", "DCML104"),
        ("BEGIN M ACTION : u; CONFIG : x; d(x) = (u; END;", "DCML101"),
        ("BEGIN M ACTION : u; CONFIG : x; d(x) = u; END; /* never closed", "DCML102"),
        ("BEGIN M ACTION : u; CONFIG : x; d(x) = u;", "DCML103"),
        ("BEGIN M ACTION : u; CONFIG : x; d(x) = u $ 2; END;", "DCML105"),
        ("BEGIN M ACTION : u; CONFIG : x; d(x) = u; END; stray", "DCML106"),
        ("// nothing but a comment\n", "DCML108"),
        ("BEGIN M ACTION : ; CONFIG : x; d(x) = u; END;", "DCML206"),  # only error recovery parses it
        ("BEGIN M ACTION : END, u; CONFIG : x; d(x) = u; END;", "DCML305"),
    ],
)
def test_a_document_with_syntax_errors_is_refused(text: str, code: str):
    with pytest.raises(FormatError) as raised:
        format_text(text)
    assert code in [d.code for d in raised.value.diagnostics]
    assert all(d.is_error for d in raised.value.diagnostics)


def test_semantic_errors_do_not_block_formatting():
    text = "BEGIN M ACTION:u;CONFIG:x,x;d(x)=undeclared+sin(u,u);END;"
    out = format_text(text)
    assert out == "BEGIN M\nACTION : u;\nCONFIG : x, x;\nd(x) = undeclared + sin(u, u);\nEND;\n"
    assert structure(out) == structure(text)


# -- the command line -----------------------------------------------------------------------

UGLY = "BEGIN M ACTION:u;CONFIG:x;d(x)=u;END;"
PRETTY = "BEGIN M\nACTION : u;\nCONFIG : x;\nd(x) = u;\nEND;\n"
BROKEN = "BEGIN M ACTION : u; CONFIG : x; d(x) = u END;"


def fmt(*args: str) -> int:
    return main(["fmt", *args])


@pytest.fixture
def files(tmp_path: Path) -> dict[str, Path]:
    paths = {"ugly": tmp_path / "ugly.dcml", "pretty": tmp_path / "sub" / "pretty.dcml"}
    paths["pretty"].parent.mkdir()
    paths["ugly"].write_text(UGLY, encoding="utf-8")
    paths["pretty"].write_text(PRETTY, encoding="utf-8")
    return paths


def test_check_reports_files_that_would_change_and_writes_nothing(files, tmp_path, capsys):
    assert fmt("--check", str(files["pretty"])) == 0
    assert fmt("--check", str(tmp_path)) == 1
    err = capsys.readouterr().err
    assert f"would reformat {files['ugly']}" in err
    assert f"would reformat {files['pretty']}" not in err
    assert "1 file would be reformatted, 1 file already formatted" in err
    assert files["ugly"].read_text(encoding="utf-8") == UGLY


def test_diff_prints_a_unified_diff_and_writes_nothing(files, capsys):
    assert fmt("--diff", str(files["ugly"]), str(files["pretty"])) == 1
    out = capsys.readouterr().out
    path = str(files["ugly"])
    assert out.startswith(f"--- {path}\n+++ {path}\n@@ ")
    assert f"-{UGLY}\n\\ No newline at end of file\n" in out
    assert "+ACTION : u;\n" in out
    assert "pretty.dcml" not in out
    assert files["ugly"].read_text(encoding="utf-8") == UGLY
    assert fmt("--diff", str(files["pretty"])) == 0


def test_rewrites_in_place_keeping_the_mode(files, tmp_path, capsys):
    files["ugly"].chmod(0o640)
    assert fmt(str(tmp_path)) == 0
    assert files["ugly"].read_text(encoding="utf-8") == PRETTY
    assert stat.S_IMODE(files["ugly"].stat().st_mode) == 0o640
    err = capsys.readouterr().err
    assert f"reformatted {files['ugly']}" in err and "1 file reformatted, 1 file left unchanged" in err
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["pretty.dcml", "sub", "ugly.dcml"]  # no temporaries
    assert fmt("--check", str(tmp_path)) == 0


def test_keeps_crlf_files_crlf(tmp_path):
    path = tmp_path / "crlf.dcml"
    path.write_bytes(UGLY.encode() + b"\r\n// end\r\n")
    assert fmt(str(path)) == 0
    assert path.read_bytes() == PRETTY.replace("\n", "\r\n").encode() + b"// end\r\n"


def test_refuses_to_rewrite_a_read_only_file(files, capsys):
    files["ugly"].chmod(0o444)
    assert fmt(str(files["ugly"])) == 2
    assert "cannot write: the file is read-only" in capsys.readouterr().err
    assert files["ugly"].read_text(encoding="utf-8") == UGLY


def test_never_rewrites_a_file_with_syntax_errors(files, tmp_path, capsys):
    broken = tmp_path / "broken.dcml"
    broken.write_text(BROKEN, encoding="utf-8")
    assert fmt(str(broken), str(files["ugly"])) == 1
    err = capsys.readouterr().err
    assert f"{broken}:1:41: error DCML104 expected `;`" in err
    assert broken.read_text(encoding="utf-8") == BROKEN
    assert files["ugly"].read_text(encoding="utf-8") == PRETTY  # the good file is still formatted


def test_never_rewrites_a_file_that_is_not_utf8(tmp_path, capsys):
    path = tmp_path / "latin1.dcml"
    data = UGLY.replace("u;", "u; // caf\xe9\n", 1).encode("latin-1")
    path.write_bytes(data)
    assert fmt(str(path)) == 1
    assert "error DCML109" in capsys.readouterr().err
    assert path.read_bytes() == data


def test_usage_and_io_errors_exit_2(tmp_path, capsys):
    assert fmt(str(tmp_path / "missing.dcml")) == 2
    assert fmt(str(tmp_path)) == 2  # an empty folder: no .dcml files
    assert "no such file" in capsys.readouterr().err


def test_stdin_to_stdout(monkeypatch, capsys):
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(UGLY.encode())))
    assert fmt("-") == 0
    assert capsys.readouterr().out == PRETTY
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(UGLY.encode())))
    assert fmt("--check", "-") == 1
    captured = capsys.readouterr()
    assert captured.out == "" and "would reformat <stdin>" in captured.err
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(BROKEN.encode())))
    assert fmt("-") == 1
    captured = capsys.readouterr()
    assert captured.out == "" and "<stdin>:1:41: error DCML104" in captured.err


def test_dcml_fmt_as_a_process():
    result = subprocess.run(
        [sys.executable, "-m", "dcml.cli.main", "fmt", "-"],
        input=UGLY.encode(),
        capture_output=True,
        env=clean_env(),
        timeout=60,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.decode() == PRETTY


# -- random models ----------------------------------------------------------------------------

#: Names that are no keyword, no function and no predefined constant, some close to those.
POOL = ["a", "b", "x", "y", "theta", "u_l", "v2", "Lx", "k", "dx", "e1", "pi2", "BEGIN_1", "ENDx", "q"]
NUMBERS = ["2", "0.5", ".5", "1e-3", "2.5E+4", "10", "3."]
FUNCTIONS_1 = ["sin", "cos", "sqrt", "exp", "abs", "foo"]  # foo: unknown, a semantic error only
FUNCTIONS_2 = ["atan2", "pow", "min", "hypot"]
_COMMENT_CHARS = ["a", " ", ";", "BEGIN", "END;", "*", "/", "é", "θ", "(", "\t", "d(x) = 1;"]

_body = st.lists(st.sampled_from(_COMMENT_CHARS), max_size=5).map("".join)
_block = st.lists(st.sampled_from([*_COMMENT_CHARS, "\n", "*"]), max_size=6).map("".join)
COMMENTS = st.one_of(
    _body.map(lambda t: f"//{t}\n"),
    _block.filter(lambda t: "*/" not in t).map(lambda t: f"/*{t}*/"),
    _body.filter(lambda t: "*/" not in t).map(lambda t: f"/** {t}*/"),
)
SPACES = st.sampled_from(["", "", " ", "  ", "\t", "\n", "\n\n\n", " \n   ", "\r\n"])
SEPARATORS = st.one_of(SPACES, SPACES, st.tuples(SPACES, COMMENTS, SPACES).map("".join))


def expressions(names: list[str], configs: list[str]) -> st.SearchStrategy[list[str]]:
    """Token lists of valid expressions: any sign* atom (op sign* atom)* parses."""
    leaves = [st.sampled_from(names).map(lambda n: [n]), st.sampled_from(NUMBERS).map(lambda n: [n])]
    leaves.append(st.sampled_from(["pi", "e"]).map(lambda n: [n]))
    if configs:
        leaves.append(st.sampled_from(configs).map(lambda n: ["d", "(", n, ")"]))

    def extend(inner: st.SearchStrategy[list[str]]) -> st.SearchStrategy[list[str]]:
        return st.one_of(
            st.tuples(inner, st.sampled_from("+-*/^"), inner).map(lambda t: [*t[0], t[1], *t[2]]),
            inner.map(lambda t: ["(", *t, ")"]),
            st.tuples(st.sampled_from("-+"), inner).map(lambda t: [t[0], *t[1]]),
            st.tuples(st.sampled_from(FUNCTIONS_1), inner).map(lambda t: [t[0], "(", *t[1], ")"]),
            st.tuples(st.sampled_from(FUNCTIONS_2), inner, inner).map(lambda t: [t[0], "(", *t[1], ",", *t[2], ")"]),
        )

    return st.recursive(st.one_of(leaves), extend, max_leaves=8)


@st.composite
def models(draw: st.DrawFn, name: str) -> list[str]:
    names = draw(st.lists(st.sampled_from(POOL), min_size=1, max_size=7, unique=True))
    kinds = [draw(st.sampled_from(list(Kind))) for _ in names]
    by_kind = {kind: [n for n, k in zip(names, kinds, strict=True) if k is kind] for kind in Kind}
    statements: list[list[str]] = []
    if draw(st.booleans()):
        statements.append(["PACKAGE", ":", *" . ".join(draw(st.lists(st.sampled_from(POOL), min_size=1))).split()])
        statements[-1].append(";")
    for kind, declared in by_kind.items():
        if not declared:
            continue
        items: list[str] = []
        for n in declared:
            items += [",", n] if kind is not Kind.CONST else [",", n, "=", *draw(_signed_number()).split()]
        statements.append([kind.value, ":", *items[1:], ";"])
    expr = expressions(names, by_kind[Kind.CONFIG])
    for config in by_kind[Kind.CONFIG]:
        target = ["d", "(", config, ")"] if draw(st.booleans()) else [config]
        statements.append([*target, "=", *draw(expr), ";"])
    for var in by_kind[Kind.VAR]:
        statements.append([var, "=", *draw(expr), ";"])
    statements = draw(st.permutations(statements))  # sections out of order, after equations, …
    return ["BEGIN", name, *(t for s in statements for t in s), "END", ";"]


def _signed_number() -> st.SearchStrategy[str]:
    return st.tuples(st.sampled_from(["", "- ", "+ "]), st.sampled_from(NUMBERS)).map("".join)


@st.composite
def documents(draw: st.DrawFn) -> str:
    """Random valid documents, with random white space and comments between all tokens."""
    count = draw(st.integers(1, 3))
    toks = [t for i in range(count) for t in draw(models(f"Model{i}"))]
    separators = draw(st.sampled_from([SPACES, SEPARATORS]))  # without comments, statements are joined
    out = [draw(separators)]
    for tok in toks:
        out.append(_join(out[-1], tok, draw(separators)))
    return "".join(out) + draw(separators)


def _join(before: str, token: str, separator: str) -> str:
    """`separator + token`, with a space where the pieces would glue into other tokens."""
    pieces = [separator, token] if separator else [token]
    text, last = "", before[-1:] if before else ""
    for piece in pieces:
        first = piece[0]
        glue = (last.isalnum() or last in "_.") and (first.isalnum() or first in "_.")
        if glue or (last == "/" and first in "/*"):
            text += " "
        text += piece
        last = piece[-1]
    return text


# The example counts of this module's properties were cut by about 2/3 (300, 150, 200) to keep
# `make test` short: hypothesis keeps every failure it finds in .hypothesis/ and tries it first.
@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(documents())
def test_random_documents_format_idempotently_and_keep_their_meaning(text: str):
    assert not [d for d in analyze(text).errors if d.code.startswith("DCML1")], "the generator made a syntax error"
    assert_formats_well(text)


@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(corpus()), st.data())
def test_respaced_examples_format_idempotently_and_keep_their_meaning(path: Path, data: st.DataObject):
    """The examples' tokens and comments, with random white space and more comments between them."""
    lexemes = [t for t in lark_parser().lex(path.read_text(encoding="utf-8"), dont_ignore=True) if not t.isspace()]
    text, after_line_comment = "", False
    for lexeme in lexemes:
        separator = data.draw(SEPARATORS)
        text += _join(text, str(lexeme), "\n" + separator if after_line_comment else separator)
        after_line_comment = lexeme.type == "LINE_COMMENT"
    assert_formats_well(text)


def test_random_document_generator_reaches_the_interesting_cases():
    """A guard against a degenerate generator: it makes comments, out-of-order sections and several models."""
    seen = {"comment": False, "reordered": False, "several": False}

    @settings(max_examples=60, deadline=None)
    @given(documents())
    def probe(text: str) -> None:
        seen["comment"] |= bool(comments(text))
        seen["reordered"] |= any(d.code == "DCML207" for d in analyze(text).diagnostics)
        seen["several"] |= len(analyze(text).models) > 1

    probe()
    assert all(seen.values()), seen
