"""The Emacs mode (editors/emacs/dcml-mode.el), with Debian's Emacs in batch mode: its word lists equal
the core's tables, font-lock gives each the right face, indentation keeps `dcml fmt`'s layout, and eglot
(Debian's elpa-eglot) connects to dcml-lsp and gets its diagnostics."""

from __future__ import annotations

import json
import os
import re
import shlex
import shutil
import subprocess
from pathlib import Path

import pytest
import test_editors_support as editors_support
from dcml.language.builtins import CONSTANTS, FUNCTIONS, KEYWORDS
from dcml.language.grammar import driver
from dcml.lsp.install import INSTALL_HINT
from test_editors_support import (
    EDITORS,
    VALUES_PROBES,
    VALUES_SAMPLE,
    error_example,
    motion_example,
    planning_installed,
    require_codegen,
    require_motion,
    require_server,
    require_tool,
    run_editor,
    steering_example,
    tight_plan,
    track_scenario,
    typo_scenario,
    valid_example,
    word_column,
)

EMACS_DIR = EDITORS / "emacs"
MODE = EMACS_DIR / "dcml-mode.el"
#: what the test scripts share (the report, finishing, waiting), loaded before each
HARNESS = EMACS_DIR / "test" / "dcml-test-harness.el"


def batch(script: str, tmp_path: Path, env: dict[str, str], terminal: bool = False):
    """Emacs in batch mode; `terminal`: in a terminal frame instead (`script` gives it a pseudo-terminal), where
    the mode line is drawn (in batch mode `format-mode-line` is always empty)."""
    emacs = require_tool("emacs", "apt-get install emacs-gtk elpa-eglot")
    out = tmp_path / f"{Path(script).stem}.json"
    cmd = [emacs, "--batch", "-Q", "-l", str(MODE), "-l", str(HARNESS), "-l", str(EMACS_DIR / "test" / script)]
    if terminal:
        pty = require_tool("script", "apt-get install util-linux")
        cmd = [pty, "-qec", shlex.join([emacs, "-nw", *cmd[2:]]), "/dev/null"]
        env = {"TERM": "xterm", **env}
    return run_editor(cmd, out, {"DCML_TEST_OUT": str(out), **env})


def elisp_list(name: str) -> list[str]:
    """The strings of `(defconst NAME '(...))` in dcml-mode.el."""
    text = MODE.read_text(encoding="utf-8")
    found = re.search(rf"\(defconst {name}\s+'\(([^)]*)\)", text)
    assert found, name
    return re.findall(r'"([^"]+)"', found.group(1))


def test_mode_file_lists_equal_the_core_tables():
    assert sorted(elisp_list("dcml-model-keywords") + elisp_list("dcml-section-keywords")) == sorted(KEYWORDS)
    assert sorted(elisp_list("dcml-functions")) == sorted(FUNCTIONS)
    assert sorted(elisp_list("dcml-constants")) == sorted(CONSTANTS)
    text = MODE.read_text(encoding="utf-8")
    assert "(define-derived-mode dcml-mode prog-mode" in text
    assert """(add-to-list 'auto-mode-alist '("\\\\.dcml\\\\'" . dcml-mode))""" in text
    assert "(with-eval-after-load 'eglot" in text


def test_mode_declaration_keywords_are_the_grammars():
    assert sorted(elisp_list("dcml-declaration-keywords")) == sorted(driver().contextual)


def test_batch_in_and_periodic_are_keywords_only_in_declarations(tmp_path):
    sample = tmp_path / "values.dcml"
    sample.write_text(VALUES_SAMPLE, encoding="utf-8")
    report = batch("mode-test.el", tmp_path, {"DCML_TEST_COLUMNS": str(sample)}).report
    columns = report["columns"]
    lines = VALUES_SAMPLE.split("\n")
    faces = [
        (columns[line][word_column(lines[line], word, nth)], keyword) for line, word, nth, keyword in VALUES_PROBES
    ]
    assert faces == [("font-lock-keyword-face" if keyword else "nil", keyword) for _, keyword in faces]
    assert report["brackets"] == "()"  # `[` and `]` are brackets (matched, as `(` and `)`)


def word_sample() -> tuple[str, dict[str, str]]:
    """One table word (or other token) at the start of each line, and the face expected there."""
    expected: dict[str, str] = {"BEGIN Sample": "font-lock-keyword-face"}
    for keyword in KEYWORDS:
        if keyword != "BEGIN":
            expected[f"{keyword} : x;"] = "font-lock-keyword-face"
    for name in FUNCTIONS:
        expected[f"{name}(x)"] = "font-lock-builtin-face"
    for name in CONSTANTS:
        expected[f"{name} + x"] = "font-lock-constant-face"
    expected.update(
        {
            "d(theta) = omega;": "font-lock-keyword-face",
            "1e-3 * x": "font-lock-constant-face",
            ".5 * x": "font-lock-constant-face",
            "sin_x = cosine;": "nil",
            "x1 = d_x;": "nil",
            "// a line comment": "font-lock-comment-delimiter-face",
            "/* a block comment */": "font-lock-comment-delimiter-face",
            "/** a doc comment */": "font-lock-doc-face",
            "/**/ x": "font-lock-comment-delimiter-face",
        }
    )
    return "\n".join(expected) + "\n", expected


def test_batch_font_lock_comments_and_indentation(tmp_path):
    text, expected = word_sample()
    sample = tmp_path / "words.dcml"
    sample.write_text(text, encoding="utf-8")
    indent_files = [str(path) for path in editors_support.indent_files(tmp_path)]
    env = {"DCML_TEST_FONTLOCK": str(sample), "DCML_TEST_INDENT": ":".join(indent_files)}
    report = batch("mode-test.el", tmp_path, env).report

    assert report["major_mode"] == "dcml-mode" and report["auto_mode"]
    assert sorted(report["keywords"]) == sorted(KEYWORDS)
    assert sorted(report["functions"]) == sorted(FUNCTIONS)
    assert sorted(report["constants"]) == sorted(CONSTANTS)
    assert report["comment_start"] == "// "
    faces = dict(report["faces"][: len(expected)])
    wrong = {line: (faces.get(line), face) for line, face in expected.items() if faces.get(line) != face}
    assert not wrong, f"(found, expected) faces: {wrong}"
    for path in indent_files:
        formatted = Path(path).read_text(encoding="utf-8")
        reindented = Path(path + ".out").read_text(encoding="utf-8")
        assert reindented == formatted, f"{Path(path).name}: indent-region does not keep the formatter's layout"


def eglot_env(example, server: list[str], **extra: str) -> dict[str, str]:
    """The environment of eglot-test.el: the file with an error, where to hover, the server, and more."""
    return {
        "DCML_TEST_FILE": str(example.path),
        "DCML_TEST_HOVER": f"{example.hover[0]}:{example.hover[1]}",
        "DCML_LSP_CMD": json.dumps(server),
        **extra,
    }


def test_batch_eglot_diagnostics_from_the_server(tmp_path):
    server = require_server()
    example = error_example(tmp_path / "project")
    ran = batch("eglot-test.el", tmp_path, eglot_env(example, server))
    report = ran.report

    assert report["major_mode"] == "dcml-mode"
    assert report["server_program"] == ["dcml-eglot-server", *server], "dcml-lsp as eglot's dcml-eglot-server class"
    assert report["connected"] and report["managed"], ran.output
    errors = [d for d in report["diagnostics"] if d["type"] == "eglot-error"]
    assert [(d["line"], d["column"]) for d in errors] == [(example.error_line + 1, example.error_columns[0])], report
    assert "DCML302" in errors[0]["text"] and "did you mean `omega`" in errors[0]["text"]
    assert "y[2]" in report["hover"] and "theta" in report["hover"], report["hover"]
    assert {"cos", "omega", "theta"} <= set(report["completion"]), report["completion"]
    # eglot asks for Markdown only when markdown-mode is there (gfm-view-mode); without it, it lists
    # plaintext alone, and the hover then has no Markdown markup on screen
    if not report["markdown_mode"]:
        assert report["hover_formats"] == ["plaintext"] and report["hover_kind"] == "plaintext"
        assert "**" not in report["hover"] and "`" not in report["hover"], report["hover"]


def test_batch_preview_command_shows_generated_code(tmp_path):
    server = require_server()
    require_codegen()
    example = error_example(tmp_path / "project")
    preview = str(valid_example(tmp_path / "project"))
    report = batch("eglot-test.el", tmp_path, eglot_env(example, server, DCML_TEST_PREVIEW_FILE=preview)).report
    assert report["preview_managed"]
    assert report["preview_mode"] == "python-mode"
    assert "Unicycle" in report["preview_text"] and "def " in report["preview_text"]


def test_batch_generate_lens_asks_for_the_target(tmp_path):
    """Eglot shows no code lenses: `dcml-lens' offers the model's, and the one "Generate…" asks for one of the
    targets the server offers and generates it (C, not the lens's first target, Java)."""
    server = require_server()
    require_codegen()
    from dcml.codegen.targets import TARGETS

    example = error_example(tmp_path / "project")
    lens = str(valid_example(tmp_path / "project"))
    env = eglot_env(example, server, DCML_TEST_LENS_FILE=lens, DCML_TEST_LENS_TARGET="c")
    ran = batch("eglot-test.el", tmp_path, env)
    report = ran.report
    assert report.get("lens_managed"), ran.output + str(report.get("lisp_error"))
    asked = {pick["prompt"]: pick["items"] for pick in report["lens_asked"]}
    assert asked.get("DCML: ") == ["Generate…", "Show generated code"], asked
    assert asked.get("DCML: generate code for which target? ") == list(TARGETS), asked
    assert TARGETS[0] != "c", "the pick is not the lens's own target"
    generated = tmp_path / "project" / "generated"
    names = sorted(path.name for path in generated.iterdir())
    assert names and all(name.endswith((".c", ".h")) for name in names), names
    assert sorted(report["lens_written"]) == sorted(str(generated / name) for name in names)


def test_batch_no_periodic_quick_fix_for_a_bounded_steering_angle(tmp_path):
    """`delta in [-0.6, 0.6]` (a steering angle with limits): `eglot-code-actions' on it offers no "Mark `delta`
    periodic" (the server gives no DCML707); on the same car without the limits it does."""
    server = require_server()
    example = error_example(tmp_path / "project")
    path, deltas = steering_example(tmp_path / "project")
    at = ";".join(f"{line}:{column}" for line, column in deltas)
    env = eglot_env(example, server, DCML_TEST_ACTIONS_FILE=str(path), DCML_TEST_ACTIONS_AT=at)
    ran = batch("eglot-test.el", tmp_path, env)
    report = ran.report
    hints = [d["line"] for d in report.get("actions_diagnostics", []) if "DCML707" in d["text"]]
    assert hints == [deltas[1][0]], ran.output + str(report.get("lisp_error") or report.get("actions_diagnostics"))
    bounded, free = report["actions"]
    assert not [t for t in bounded if "periodic" in t], bounded
    assert [t for t in free if "Mark `delta` periodic" in t], free


def test_batch_simulate_and_analyze_show_the_summary(tmp_path):
    server = require_server()
    require_motion()
    example = error_example(tmp_path / "project")
    env = eglot_env(
        example,
        server,
        DCML_TEST_MOTION_FILE=str(motion_example(tmp_path / "project")),
        DCML_TEST_TIMEOUT="60",
        **({"DCML_TEST_PLAN": "1"} if planning_installed() else {}),
    )
    ran = batch("eglot-test.el", tmp_path, env)
    report = ran.report
    assert report.get("motion_managed"), ran.output
    plot = tmp_path / "project" / "generated" / "DifferentialDrive.simulation.svg"
    text = report.get("simulate_text", "")
    assert text.startswith("DifferentialDrive ("), ran.output + str(report.get("lisp_error"))
    assert "final configuration" in text and f"plot: {plot}" in text
    assert plot.read_text(encoding="utf-8").lstrip().startswith("<?xml")
    assert not report["graphic"] and report["svg_buffers"] == [], "no image buffer without a graphical frame"
    untimed = [re.sub(r"[\d.]+ ms", "… ms", t) for t in (report["lens_simulate_text"], text)]
    assert untimed[0] == untimed[1], "the Simulate lens (`dcml-lens'): the same run"
    assert report["analyze_text"].startswith("model DifferentialDrive: ") and "theta=0.5" in report["analyze_text"]
    if planning_installed():
        assert report["plan_text"].startswith("DifferentialDrive: solved with rrt"), report["plan_text"]
        assert "DifferentialDrive.plan.svg" in report["plan_text"]


def test_motion_commands_are_the_servers():
    from dcml.motion_contract import COMMANDS

    mode = MODE.read_text(encoding="utf-8")
    block = re.search(r"\(defconst dcml-motion-commands\s+'\((.*?)\)\n", mode, re.S).group(1)
    assert dict(re.findall(r'\("([\w.]+)" \. "(\w+)"\)', block)) == COMMANDS
    for command in ("dcml-simulate", "dcml-plan", "dcml-track", "dcml-analyze"):
        assert f"(defun {command} " in mode


def test_default_eglot_registration_is_dcml_lsp_stdio(tmp_path):
    """Without DCML_LSP_CMD the mode registers `dcml-lsp --stdio` (the README's promise)."""
    emacs = require_tool("emacs", "apt-get install emacs-gtk elpa-eglot")
    out = tmp_path / "registration.json"
    probe = (
        '(progn (unless (locate-library "eglot") (dolist (d (file-expand-wildcards '
        '"/usr/share/emacs/site-lisp/elpa/*")) (add-to-list (quote load-path) d))) (require (quote eglot)) '
        '(require (quote json)) (with-temp-file (getenv "DCML_TEST_OUT") (insert (json-encode '
        "(list (cons (quote program) (funcall (cdr (assq (quote dcml-mode) eglot-server-programs)) nil)))))))"
    )
    bin_dir = tmp_path / "bin"  # a `dcml-lsp` on PATH: the contact function checks that it exists
    bin_dir.mkdir()
    (bin_dir / "dcml-lsp").write_text("#!/bin/sh\n", encoding="utf-8")
    (bin_dir / "dcml-lsp").chmod(0o755)
    env = {"DCML_TEST_OUT": str(out), "PATH": f"{bin_dir}{os.pathsep}{os.environ.get('PATH', '')}"}
    ran = run_editor([emacs, "--batch", "-Q", "-l", str(MODE), "--eval", probe], out, env)
    assert ran.report["program"] == ["dcml-eglot-server", "dcml-lsp", "--stdio"]


def test_mode_byte_compiles_without_warnings(tmp_path):
    emacs = require_tool("emacs", "apt-get install emacs-gtk elpa-eglot")
    copy = tmp_path / "dcml-mode.el"
    copy.write_text(MODE.read_text(encoding="utf-8"), encoding="utf-8")
    strict = "(setq byte-compile-error-on-warn t)"
    proc = subprocess.run(
        [emacs, "--batch", "-Q", "--eval", strict, "-f", "batch-byte-compile", str(copy)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 0 and (tmp_path / "dcml-mode.elc").is_file(), proc.stdout + proc.stderr


def test_missing_server_gives_a_clear_error(tmp_path):
    emacs = require_tool("emacs", "apt-get install emacs-gtk elpa-eglot")
    out = tmp_path / "missing.json"
    probe = (
        '(progn (require (quote json)) (setq dcml-lsp-command (list "/nonexistent/bin/dcml-lsp" "--stdio")) '
        '(with-temp-file (getenv "DCML_TEST_OUT") (insert (json-encode (list (cons (quote error) '
        "(condition-case e (dcml-eglot-contact) (user-error (error-message-string e)))))))))"
    )
    ran = run_editor([emacs, "--batch", "-Q", "-l", str(MODE), "--eval", probe], out, {"DCML_TEST_OUT": str(out)})
    assert re.search(r"[`‘]/nonexistent/bin/dcml-lsp['’] was not found", ran.report["error"]), ran.report
    assert f"({INSTALL_HINT})" in ran.report["error"]
    assert "dcml-lsp-command" in ran.report["error"]


def motion_env(tmp_path: Path, server: list[str], **extra: str) -> tuple[dict[str, str], Path]:
    """The environment of motion-test.el: the differential drive with its scenarios in a project."""
    model = motion_example(tmp_path / "project")
    env = {"DCML_TEST_FILE": str(model), "DCML_LSP_CMD": json.dumps(server), "DCML_TEST_TIMEOUT": "60", **extra}
    return env, model.parent


def test_batch_plan_progress_in_the_mode_line_and_cancel_keeps_the_best_path(tmp_path):
    """A plan that would run for ten minutes: its progress is in the mode line (eglot 1.9 shows none of its
    own), C-g while `dcml-plan' waits stops it with the best path so far, and so does `dcml-cancel' on a plan
    running in the background; each request is answered."""
    server = require_server()
    require_motion()
    if not planning_installed():
        pytest.skip("OMPL's Python bindings (the plan extra) are not installed")
    project = tmp_path / "project"
    project.mkdir()
    env, project = motion_env(tmp_path, server, DCML_TEST_PLAN_CANCEL=str(tight_plan(project)))
    ran = batch("motion-test.el", tmp_path, env, terminal=True)
    report = ran.report
    assert report["managed"], report
    assert re.search(r"\[Plan DifferentialDrive \d+% rrt: \d+ propagations\]", report["mode_line"]), report["mode_line"]
    assert "DCML: Plan DifferentialDrive... (C-g stops it)" in report["messages"], report["messages"]
    assert "stopping Plan DifferentialDrive: the best path so far follows" in report["messages"]
    for key in ("quit_text", "cancel_text"):
        text = report[key] or ""
        assert text.startswith("(stopped early: the best result so far)\nDifferentialDrive: "), (key, text)
        assert "stopped early: the best path found so far" in text and "DifferentialDrive.plan.svg" in text, text
    assert report["running_after_quit"] == 0 and report["progress_after_quit"] is None
    assert report["background_returned"] and report["running_in_background"] == 1
    assert report["planning"] and report["cancelled"] == 1
    assert report["progress_after_cancel"] is None, "the progress ended"
    assert "jsonrpc" not in report["messages"] and "rror" not in report["messages"], report["messages"]


def test_batch_dcml_track_shows_the_summary_with_the_plot(tmp_path):
    """`dcml-track' (C-c C-t, beside `dcml-plan') takes the scenario of the server's Track lens and shows the
    summary in *DCML Track*, with the plot of the reference and the closed loop it wrote."""
    server = require_server()
    require_motion()
    env, project = motion_env(tmp_path, server, DCML_TEST_TRACK="1")
    track_scenario(project)
    ran = batch("motion-test.el", tmp_path, env)
    report = ran.report
    plot = project / "generated" / "DifferentialDrive.track.svg"
    text = report.get("track_text") or ""
    assert "tracked the schedule with a time-varying LQR" in text, ran.output + str(report.get("lisp_error"))
    assert f"plot: {plot}" in text and "final error:" in text, text
    assert plot.read_text(encoding="utf-8").lstrip().startswith("<?xml")
    assert report["track_key"] == "dcml-track" and report["running_after_track"] == 0
    assert "rror" not in report["messages"], report["messages"]


def test_batch_a_failed_command_is_the_servers_message_once(tmp_path):
    """A scenario with a misspelt key: one line, the server's, as a user-error; no raw jsonrpc-error, no code."""
    server = require_server()
    require_motion()
    project = tmp_path / "project"
    project.mkdir()
    env, project = motion_env(tmp_path, server, DCML_TEST_TYPO=str(typo_scenario(project)))
    report = batch("motion-test.el", tmp_path, env).report
    error = report["typo_error"]
    assert "typo.toml" in error and "t_edn" in error and "did you mean `t_end`" in error, error
    assert "\n" not in error and "-32803" not in error and "jsonrpc" not in error, error
    assert not error.startswith("DCML: dcml"), error
    assert "t_edn" not in report["messages"], "said once: by the error, not also as a message"
    assert report["running_after_error"] == 0
    preview = report["preview_error"]  # a request waited for with jsonrpc-request: the same
    assert "unknown target `no-such-target`" in preview and "jsonrpc" not in preview and "\n" not in preview, preview


def test_batch_the_plot_goes_to_an_image_buffer_on_a_graphical_frame(tmp_path):
    """On a graphical frame (Xvfb) the plot opens in an image buffer; a terminal frame names the file instead
    (test_batch_simulate_and_analyze_show_the_summary)."""
    emacs = require_tool("emacs", "apt-get install emacs-gtk elpa-eglot")
    xvfb = shutil.which("xvfb-run")
    if not xvfb:
        pytest.skip("xvfb-run is not installed (apt-get install xvfb): no graphical frame to test on")
    probe = subprocess.run(
        [
            emacs,
            "--batch",
            "-Q",
            "--eval",
            "(princ (if (and (fboundp 'x-open-connection) (image-type-available-p 'svg)) 1 0))",
        ],
        capture_output=True,
        text=True,
        timeout=60,
    )
    if probe.stdout.strip() != "1":
        # Debian's emacs-nox has neither; .ci/run installs emacs-gtk (which replaces it) and xvfb
        pytest.skip("this Emacs has no X frames or no SVG (emacs-nox): apt-get install emacs-gtk xvfb")
    server = require_server()
    require_motion()
    example = error_example(tmp_path / "project")
    env = eglot_env(example, server, DCML_TEST_MOTION_FILE=str(motion_example(tmp_path / "project")))
    out = tmp_path / "eglot-test.json"
    # xvfb-run -a takes the first free display from -n on: start from one of this process's own, so that two runs
    # at once (other checkouts' tests) do not race for :99 (one of them then fails to start its Xvfb)
    display = str(100 + os.getpid() % 20000)
    script = EMACS_DIR / "test" / "eglot-test.el"
    cmd = [xvfb, "-a", "-n", display, emacs, "-Q", "-l", str(MODE), "-l", str(HARNESS), "-l", str(script)]
    report = run_editor(cmd, out, {"DCML_TEST_OUT": str(out), **env}, timeout=120).report
    assert report["graphic"], report
    assert report["svg_buffers"] == ["DifferentialDrive.simulation.svg"], report["svg_buffers"]
    assert report["svg_modes"] == ["image-mode"], report
