"""What the editor tests share: finding the real editors and the language server, running them with a
time limit, and the example with an error that they open.

With ``DCML_REQUIRE_TOOLCHAINS=1`` (set by ``.ci/run``) a missing editor, Node/npm or language server
fails the test instead of skipping it.
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
EDITORS = REPO / "editors"
EXAMPLES = REPO / "examples"
REQUIRED = os.environ.get("DCML_REQUIRE_TOOLCHAINS") == "1"


def missing(what: str) -> None:
    """Fail (toolchains required) or skip: `what` is not available."""
    if REQUIRED:
        pytest.fail(f"{what} (DCML_REQUIRE_TOOLCHAINS=1: .ci/run installs it)")
    pytest.skip(what)


def require_tool(name: str, hint: str = "") -> str:
    found = shutil.which(name)
    if not found:
        missing(f"`{name}` is not installed{': ' + hint if hint else ''}")
    return found


def server_command() -> list[str]:
    """The language server's command line: the `dcml-lsp` console script of the environment running the
    tests, else the module."""
    script = Path(sys.executable).parent / "dcml-lsp"
    if script.is_file() and os.access(script, os.X_OK):
        return [str(script), "--stdio"]
    return [sys.executable, "-m", "dcml.lsp", "--stdio"]


def require_server() -> list[str]:
    for module in ("pygls", "lsprotocol", "dcml.lsp"):
        if importlib.util.find_spec(module) is None:
            missing(f"the language server cannot run: `{module}` is not importable (pip install -e '.[lsp]')")
    return server_command()


def require_codegen() -> None:
    """Code generation is another layer (SymPy): without it the preview tests skip, even in CI."""
    for module in ("sympy", "dcml.codegen"):
        if importlib.util.find_spec(module) is None:
            pytest.skip(f"code generation is not installed (`{module}` is not importable)")


def valid_example(folder: Path) -> Path:
    """examples/unicycle.dcml, unchanged, in `folder`."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / ".git").mkdir(exist_ok=True)
    path = folder / "valid.dcml"
    path.write_text((EXAMPLES / "unicycle.dcml").read_text(encoding="utf-8"), encoding="utf-8")
    return path


def motion_example(folder: Path) -> Path:
    """examples/differential-drive.dcml with its circle scenario beside it, in `folder` (a root): the
    model that the Simulate command finds a scenario for."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / ".git").mkdir(exist_ok=True)
    path = folder / "differential-drive.dcml"
    path.write_text((EXAMPLES / "differential-drive.dcml").read_text(encoding="utf-8"), encoding="utf-8")
    for name in ("differential-drive-circle.toml", "differential-drive-plan.toml"):
        (folder / name).write_text((EXAMPLES / name).read_text(encoding="utf-8"), encoding="utf-8")
    return path


def tight_plan(folder: Path) -> Path:
    """The room plan of examples/differential-drive-plan.toml with a goal too tight to reach and a time limit of
    10 minutes, beside `motion_example`'s model: a plan that runs until it is cancelled (then its best path)."""
    text = (EXAMPLES / "differential-drive-plan.toml").read_text(encoding="utf-8")
    assert "time_limit = 3 " in text and "tolerance = 0.15" in text, "the plan example changed: update tight_plan"
    path = folder / "tight-plan.toml"
    text = text.replace("time_limit = 3 ", "time_limit = 600 ").replace("tolerance = 0.15", "tolerance = 1e-4")
    path.write_text(text, encoding="utf-8")
    return path


def track_scenario(folder: Path) -> Path:
    """The circle scenario of `motion_example` tracked (a [track] table: its schedule is the reference, the
    loop starts off it): the scenario the Track lens offers, quick to run."""
    text = (EXAMPLES / "differential-drive-circle.toml").read_text(encoding="utf-8")
    path = folder / "track-circle.toml"
    path.write_text(text + "\n[track]\noffset = { x = 0.1, y = -0.05, theta = 0.3 }\nsettle = 2\n", encoding="utf-8")
    return path


def typo_scenario(folder: Path) -> Path:
    """The circle scenario of `motion_example` with a misspelt key (`t_edn`): the server refuses it."""
    text = (EXAMPLES / "differential-drive-circle.toml").read_text(encoding="utf-8")
    assert "t_end = " in text, "the circle example changed: update typo_scenario"
    path = folder / "typo.toml"
    path.write_text(text.replace("t_end = ", "t_edn = "), encoding="utf-8")
    return path


#: A steering angle with limits (`delta in [-0.6, 0.6]`: no DCML707, no "Mark `delta` periodic") and the same
#: car without them (both: the control that shows the editor would offer the quick fix).
STEERING = """BEGIN Car
ACTION : v in [-1, 1], w;
PARAM : L = 2.7;
CONFIG : x, y, theta periodic, delta in [-0.6, 0.6];
d(x) = v * cos(theta);
d(y) = v * sin(theta);
d(theta) = v / L * tan(delta);
d(delta) = w;
END;

BEGIN FreeCar
ACTION : v in [-1, 1], w;
PARAM : L = 2.7;
CONFIG : x, y, theta periodic, delta;
d(x) = v * cos(theta);
d(y) = v * sin(theta);
d(theta) = v / L * tan(delta);
d(delta) = w;
END;
"""


def steering_example(folder: Path) -> tuple[Path, list[tuple[int, int]]]:
    """STEERING in `folder` (a root), and where `delta` is declared in each model (0-based line, column)."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / ".git").mkdir(exist_ok=True)
    path = folder / "steering.dcml"
    path.write_text(STEERING, encoding="utf-8")
    lines = STEERING.split("\n")
    return path, [(i, line.index("delta")) for i, line in enumerate(lines) if line.startswith("CONFIG")]


def planning_installed() -> bool:
    """OMPL's Python bindings (the `plan` extra): the Plan commands are tried only with them."""
    return importlib.util.find_spec("ompl") is not None


def require_motion() -> None:
    """The motion commands need the simulation and analysis layers (NumPy, SciPy, SymPy, matplotlib)."""
    for module in ("numpy", "scipy", "sympy", "matplotlib"):
        if importlib.util.find_spec(module) is None:
            pytest.skip(f"the sim extra is not installed (`{module}` is not importable)")


@dataclass
class Ran:
    returncode: int
    output: str
    report: dict


def run_editor(cmd: list[str], out: Path, env: dict[str, str] | None = None, timeout: float = 300) -> Ran:
    """Runs a headless editor that writes a JSON report to `out`; fails with everything it printed.
    `timeout`: a guard against a hung editor, not a bound of the work (a plan with its optimization
    in the editor took over 60 s on a machine at load 10)."""
    full_env = {k: v for k, v in os.environ.items() if not k.startswith(("GIT_", "NVIM", "VIM"))}
    full_env.update({"HOME": str(out.parent / "home"), "XDG_CONFIG_HOME": str(out.parent / "config")})
    full_env.update({"XDG_DATA_HOME": str(out.parent / "data"), "XDG_STATE_HOME": str(out.parent / "state")})
    full_env.update(env or {})
    (out.parent / "home").mkdir(exist_ok=True)
    try:
        proc = subprocess.run(
            cmd,
            cwd=REPO,
            env=full_env,
            stdin=subprocess.DEVNULL,
            capture_output=True,
            text=True,
            timeout=timeout,
        )
    except subprocess.TimeoutExpired as e:
        pytest.fail(f"{cmd[0]} did not finish in {timeout} s: {e.stdout!r} {e.stderr!r}")
    output = proc.stdout + proc.stderr
    report = json.loads(out.read_text(encoding="utf-8")) if out.is_file() else {}
    assert out.is_file(), f"{' '.join(cmd)} wrote no report (exit {proc.returncode}):\n{output}"
    assert "lua_error" not in report and "lisp_error" not in report, f"{report}\n{output}"
    assert proc.returncode == 0, f"{' '.join(cmd)} exited {proc.returncode}:\n{output}\n{report}"
    return Ran(proc.returncode, output, report)


#: Indentation the editors must give, in `dcml fmt`'s layout (a test keeps it so): none inside a model; a
#: list's continuation lines under its first name, an equation's four spaces in; `//` lines continuing a
#: trailing comment under it; block comments as written. The editor tests also re-indent every example.
INDENT_SAMPLE = """\
/** A model.
    Its doc comment goes on, indented as the user wrote it. */
BEGIN M
PACKAGE : a.b;
ACTION : u in [-1, 1],  // first input
         w;  // second input
             // continued below the trailing comment
// an own-line comment after a trailing one
PARAM : L = 2 * (1 + 0.5) in [1, 3],  // a default and limits
        r;
CONST : /** gravity */ g = 9.81,
        /** drag */ c = 0.1;
CONFIG : x, y;
d(x) = u
    * 2  // a trailing comment
    + w * g * c;
d(y) = (x
    + /* inside */ u);
END;

BEGIN N
ACTION : u;
CONFIG : x;
d(x) = u;
END;
"""


def indent_files(folder: Path) -> list[Path]:
    """The formatted examples and INDENT_SAMPLE, as files in `folder`."""
    from dcml.language.formatter import format_text

    files = []
    for example in sorted(EXAMPLES.glob("*.dcml")):
        target = folder / example.name
        target.write_text(format_text(example.read_text(encoding="utf-8")), encoding="utf-8")
        files.append(target)
    sample = folder / "indent-sample.dcml"
    sample.write_text(INDENT_SAMPLE, encoding="utf-8")
    files.append(sample)
    return files


#: `in` and `periodic` are keywords in a declaration, after a declared name, its default or its limits, and
#: names everywhere else (listed, assigned, read in an equation). The parser agrees (a test checks it).
VALUES_SAMPLE = """\
BEGIN K
ACTION : in in [-1, 1], v;
PARAM : periodic = 2 * pi in [0, 7], L;
CONFIG : theta periodic, psi periodic in [0, 2 * pi);
d(theta) = in * periodic;
d(psi) = v * L;
END;
"""
#: (0-based line, word, which occurrence of it as a whole word on that line, keyword there?)
VALUES_PROBES = (
    (1, "in", 0, False),
    (1, "in", 1, True),
    (2, "periodic", 0, False),
    (2, "in", 0, True),
    (3, "periodic", 0, True),
    (3, "periodic", 1, True),
    (3, "in", 0, True),
    (4, "in", 0, False),
    (4, "periodic", 0, False),
)


def word_column(line: str, word: str, nth: int = 0) -> int:
    """The 0-based column of the `nth` occurrence of `word` as a whole word (brackets as themselves)."""
    pattern = re.escape(word) if not word[0].isalnum() else rf"(?<![A-Za-z0-9_]){re.escape(word)}(?![A-Za-z0-9_])"
    return [m.start() for m in re.finditer(pattern, line)][nth]


#: The error the editor tests introduce: an undeclared name, with a suggestion.
TYPO = ("d(theta) = omega;", "d(theta) = omegaa;")


@dataclass
class ErrorExample:
    path: Path
    text: str
    #: 0-based line of the typo and the columns of `omegaa`.
    error_line: int
    error_columns: tuple[int, int]
    #: 0-based (line, character) of `theta` in `cos(theta)`, and of `cos` in the same line.
    hover: tuple[int, int]
    completion: tuple[int, int]


def error_example(folder: Path) -> ErrorExample:
    """examples/unicycle.dcml with `omega` misspelt in one equation, in `folder` (a root with a .git marker)."""
    text = (EXAMPLES / "unicycle.dcml").read_text(encoding="utf-8")
    assert TYPO[0] in text, "examples/unicycle.dcml changed: update TYPO"
    text = text.replace(*TYPO)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / ".git").mkdir(exist_ok=True)  # a root marker, as a project would have
    path = folder / "unicycle.dcml"
    path.write_text(text, encoding="utf-8")
    lines = text.split("\n")
    error_line = next(i for i, line in enumerate(lines) if TYPO[1] in line)
    start = lines[error_line].index("omegaa")
    eq_line = next(i for i, line in enumerate(lines) if line.startswith("d(x) = ") and "cos(theta)" in line)
    hover = (eq_line, lines[eq_line].index("cos(theta)") + len("cos(") + 1)
    completion = (eq_line, lines[eq_line].index("cos("))
    return ErrorExample(path, text, error_line, (start, start + len("omegaa")), hover, completion)


def test_required_toolchains_are_present():
    """In CI every editor test must run: the editors, Node/npm and the server are all there."""
    if not REQUIRED:
        pytest.skip("DCML_REQUIRE_TOOLCHAINS is not set")
    for name in ("nvim", "emacs", "node", "npm"):
        assert shutil.which(name), f"`{name}` is missing"
    require_server()


def test_values_sample_is_what_the_parser_reads():
    """The sample is valid, and the probes' keywords are where the parser took `in` and `periodic`."""
    from dcml.language import analyze

    document = analyze(VALUES_SAMPLE)
    assert [d.code for d in document.diagnostics if d.is_error] == []
    model = document.models[0]
    keywords = {model.absolute(d.periodic_span).offset for d in model.declarations if d.periodic_span}
    keywords |= {model.absolute(d.bounds.span).offset for d in model.declarations if d.bounds}
    lines = VALUES_SAMPLE.split("\n")
    starts = [sum(len(line) + 1 for line in lines[:i]) for i in range(len(lines))]
    probed = {starts[line] + word_column(lines[line], word, nth): keyword for line, word, nth, keyword in VALUES_PROBES}
    assert {offset for offset, keyword in probed.items() if keyword} == keywords


def test_indent_sample_is_in_the_formatters_layout():
    """If `dcml fmt` changes its layout, the editors' indentation must follow: this fails first."""
    from dcml.language.formatter import format_text

    assert format_text(INDENT_SAMPLE) == INDENT_SAMPLE
