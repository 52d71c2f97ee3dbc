"""The VS Code extension in real VS Code: code-server (VS Code's own workbench, served to a browser) with the
.vsix built from this checkout, driven by Debian's chromium through puppeteer-core (tests/vscode_real/drive.mjs).
The model with an error is opened; the test sees its diagnostic in the Problems panel, a hover, the completion
list, the quick fix applied and saved, "DCML: Generate code…" writing files, and, when the extension has them,
"DCML: Analyze", "DCML: Plan" and "DCML: Simulate" showing their results (plots) in the one panel. Then, at
1280×800 with that panel beside the editor: every code lens on screen and clickable (Simulate and Plan are clicked),
a long plan shown running at once and cancelled from its notification (which carries the server's progress),
keeping its best path; a scenario's typo said in one message; no "periodic" quick fix for a bounded steering angle.

code-server, Node 24 and puppeteer-core come from the npm registry into build/code-server
(tests/vscode_real/install.sh; .ci/run calls it). Without them the test skips, and fails under
DCML_REQUIRE_TOOLCHAINS=1. Screenshots and the driver's report go to build/vscode-real/.
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import shutil
import socket
import subprocess
import time
import urllib.request
from pathlib import Path

import pytest
from test_editors_support import EXAMPLES, REPO, REQUIRED, TYPO, error_example, missing, require_server, require_tool
from test_editors_vscode import GRAMMAR, VSCODE, manifest, npm

pytestmark = pytest.mark.slow  # minutes in CI: started first under `make test`
HERE = REPO / "tests" / "vscode_real"
INSTALL = HERE / "install.sh"
DRIVER = HERE / "drive.mjs"
CACHE = REPO / "build" / "code-server"
OUT = REPO / "build" / "vscode-real"
README = REPO / "README.md"
NPM_CACHE = REPO / "build" / "npm-cache"
#: Beside the model with the error, so that Simulate finds its scenario; and a second model with a planning one.
SCENARIO = "unicycle-slalom.toml"
PLANNED = ("differential-drive.dcml", "differential-drive-plan.toml", "differential-drive-circle.toml")
#: A plan that runs for minutes (a goal it cannot reach exactly), for Cancel; a scenario with a typo.
LONG, TYPO_MODEL = "dd-long.dcml", "uni-typo.dcml"
#: A steering angle with limits (DCML707 must not call it a heading), and where `delta` is (1-based).
STEERING = (
    "steering.dcml",
    """BEGIN Car
ACTION : v in [-1, 1], w;
PARAM : L = 2.7;
CONFIG : x, y, theta periodic, delta in [-0.6, 0.6];
d(x) = v * cos(theta);
d(y) = v * sin(theta);
d(theta) = v / L * tan(delta);
d(delta) = w;
END;
""",
    "4:33",
)


def extra_files(workspace: Path) -> None:
    """The long plan, the scenario with a typo and the steering model, beside the others."""
    (workspace / LONG).write_text((EXAMPLES / PLANNED[0]).read_text(encoding="utf-8"), encoding="utf-8")
    plan = (EXAMPLES / PLANNED[1]).read_text(encoding="utf-8").replace(f'"{PLANNED[0]}"', f'"{LONG}"')
    plan = re.sub(r"^time_limit = .*$", "time_limit = 300", plan, flags=re.M)
    plan = re.sub(r"^tolerance = .*$", "tolerance = 0.001", plan, flags=re.M)
    plan = re.sub(r"^heading_tolerance = .*$", "heading_tolerance = 0.001", plan, flags=re.M)
    (workspace / "dd-long-plan.toml").write_text(plan, encoding="utf-8")
    (workspace / TYPO_MODEL).write_text((EXAMPLES / "unicycle.dcml").read_text(encoding="utf-8"), encoding="utf-8")
    typo = (EXAMPLES / SCENARIO).read_text(encoding="utf-8").replace('"unicycle.dcml"', f'"{TYPO_MODEL}"')
    (workspace / "uni-typo.toml").write_text(re.sub(r"^omega =", "omegaa =", typo, flags=re.M), encoding="utf-8")
    (workspace / STEERING[0]).write_text(STEERING[1], encoding="utf-8")


def toolchain() -> Path:
    """The install cache, checked (CI: installed when missing); skips or fails without its tools."""
    require_tool("npm", "Node 20 with npm")
    require_tool("node", "Node 20 with npm")
    if not Path("/usr/bin/chromium").is_file():
        missing("Debian's chromium is not installed (apt-get install chromium)")
    check = subprocess.run([str(INSTALL), "--check", str(CACHE)], capture_output=True, text=True)
    if check.returncode != 0:
        if not REQUIRED:
            pytest.skip(f"{check.stderr.strip()} (about 3–6 minutes from the npm registry)")
        proc = subprocess.run([str(INSTALL), str(CACHE)], capture_output=True, text=True, timeout=1200)
        assert proc.returncode == 0, f"{INSTALL} failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}"
    return CACHE


def build_vsix(root: Path) -> Path:
    """The extension packaged from a copy of editors/vscode, as `make vsix` does (Node 20)."""
    ignore = shutil.ignore_patterns("node_modules", "out", "syntaxes", "*.vsix")
    ext = root / "editors" / "vscode"
    shutil.copytree(VSCODE, ext, ignore=ignore)
    (root / "grammar").mkdir()
    shutil.copy2(GRAMMAR, root / "grammar")
    env = {k: v for k, v in os.environ.items() if not k.startswith("npm_")}
    # npm's download cache is kept under build/ between runs (the packages themselves are installed afresh).
    env.update({"npm_config_cache": str(NPM_CACHE), "npm_config_update_notifier": "false", "CI": "true"})
    npm(["ci", "--no-audit", "--no-fund", "--prefer-offline"], ext, env)
    npm(["run", "package", "--", "--out", "dcml.vsix"], ext, env)
    return ext / "dcml.vsix"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def has_palette_command(title: str) -> bool:
    """Whether the extension (this checkout's package.json) contributes "DCML: <title>"."""
    commands = manifest()["contributes"]["commands"]
    return any(c.get("category") == "DCML" and c["title"].rstrip("…") == title for c in commands)


def server_path_scope() -> str:
    """The scope the extension declares for `dcml.server.path` (VS Code's default: window)."""
    return manifest()["contributes"]["configuration"]["properties"]["dcml.server.path"].get("scope", "window")


class CodeServer:
    """code-server on 127.0.0.1 with its own user data, extensions, home and log; no marketplace."""

    def __init__(self, cache: Path, root: Path) -> None:
        node_bin = cache / "node" / "bin"
        self.binary = cache / "node_modules" / ".bin" / "code-server"
        self.node = node_bin / "node"
        self.data, self.extensions, self.home = root / "data", root / "extensions", root / "home"
        for folder in (self.data / "User", self.data / "Machine", self.extensions, self.home):
            folder.mkdir(parents=True, exist_ok=True)
        self.env = {k: v for k, v in os.environ.items() if not k.startswith(("npm_", "VSCODE_", "GIT_"))}
        self.env.update({"PATH": f"{node_bin}{os.pathsep}{os.environ['PATH']}", "HOME": str(self.home)})
        self.env.update({"XDG_CONFIG_HOME": str(root / "config"), "XDG_DATA_HOME": str(root / "xdg-data")})
        self.env["EXTENSIONS_GALLERY"] = "{}"  # no marketplace: nothing is fetched from open-vsx
        self.log = OUT / "code-server.log"
        self.proc: subprocess.Popen | None = None

    def dirs(self) -> list[str]:
        return ["--user-data-dir", str(self.data), "--extensions-dir", str(self.extensions)]

    def install(self, vsix: Path) -> str:
        proc = subprocess.run(
            [str(self.binary), *self.dirs(), "--install-extension", str(vsix), "--force"],
            env=self.env,
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert proc.returncode == 0, f"--install-extension failed:\n{proc.stdout}\n{proc.stderr}"
        listed = subprocess.run(
            [str(self.binary), *self.dirs(), "--list-extensions", "--show-versions"],
            env=self.env,
            capture_output=True,
            text=True,
            timeout=60,
        )
        return listed.stdout

    def settings(self, user: dict, machine: dict) -> None:
        """The User settings, and the Machine settings: code-server's window is a remote one, where VS Code reads
        machine-scoped settings only from the latter."""
        for scope, values in (("User", user), ("Machine", machine)):
            (self.data / scope / "settings.json").write_text(json.dumps(values, indent=2), encoding="utf-8")

    def start(self, workspace: Path) -> str:
        port = free_port()
        args = [f"--bind-addr=127.0.0.1:{port}", "--auth=none", "--disable-telemetry", "--disable-update-check"]
        args += ["--disable-workspace-trust", "--disable-getting-started-override", "--ignore-last-opened"]
        with self.log.open("w") as log:
            self.proc = subprocess.Popen(
                [str(self.binary), *args, *self.dirs(), str(workspace)],
                env=self.env,
                stdout=log,
                stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL,
            )
        url = f"http://127.0.0.1:{port}"
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            assert self.proc.poll() is None, f"code-server exited {self.proc.returncode}:\n{self.output()}"
            try:
                with urllib.request.urlopen(f"{url}/healthz", timeout=2) as answer:
                    if answer.status == 200:
                        return f"{url}/?folder={workspace}"
            except OSError:
                time.sleep(0.3)
        pytest.fail(f"code-server did not answer on {url} in 60 s:\n{self.output()}")

    def output(self) -> str:
        return self.log.read_text(encoding="utf-8", errors="replace")[-4000:] if self.log.is_file() else ""

    def stop(self) -> None:
        if self.proc and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


def test_the_extension_in_real_vscode(tmp_path):
    cache = toolchain()
    server = require_server()
    if Path(server[0]).name != "dcml-lsp":
        missing("the `dcml-lsp` script is not installed beside the Python running the tests (pip install -e '.[lsp]')")
    started = time.monotonic()
    vsix = build_vsix(tmp_path / "build")
    shutil.rmtree(OUT, ignore_errors=True)
    OUT.mkdir(parents=True)
    built = time.monotonic()

    workspace = tmp_path / "workspace"
    example = error_example(workspace)
    for name in (SCENARIO, *PLANNED):
        shutil.copy2(EXAMPLES / name, workspace / name)
    extra_files(workspace)
    code = CodeServer(cache, tmp_path / "code-server")
    installed = code.install(vsix)
    assert "dcml.dcml@" in installed, installed
    # Where a user puts the server's path: in the User settings, unless the extension declares the setting
    # machine-scoped (then a remote window ignores it there, and only the Machine settings work).
    path_setting = {"dcml.server.path": server[0]}
    machine_scoped = server_path_scope().startswith("machine")
    code.settings(
        {
            **({} if machine_scoped else path_setting),
            "security.workspace.trust.enabled": False,
            "workbench.startupEditor": "none",
            "workbench.tips.enabled": False,
            "workbench.welcomePage.walkthroughs.openOnInstall": False,
            "telemetry.telemetryLevel": "off",
            "extensions.autoCheckUpdates": False,
            "extensions.autoUpdate": False,
            "update.mode": "none",
            "chat.disableAIFeatures": True,
            # Completion items from the server only, not words of the document.
            "editor.wordBasedSuggestions": "off",
            "editor.minimap.enabled": False,
            "workbench.secondarySideBar.defaultVisibility": "hidden",
            "files.autoSave": "off",
            # A dark theme: the result panel's plot follows it.
            "workbench.colorTheme": "Default Dark Modern",
        },
        path_setting if machine_scoped else {},
    )
    # The motion commands, where the extension has them (Plan also needs OMPL in the server's environment).
    analyze, simulate = has_palette_command("Analyze"), has_palette_command("Simulate")
    plan = has_palette_command("Plan") and importlib.util.find_spec("ompl") is not None
    fix_line, fix_column = example.error_line + 1, example.error_columns[0] + 2
    args = ["--file", example.path.name, "--puppeteer", str(cache), "--out", str(OUT), "--target", "python"]
    args += ["--hover", "{}:{}".format(*(n + 1 for n in example.hover))]
    args += ["--completion", "{}:{}".format(*(n + 1 for n in example.completion))]
    args += ["--fix", f"{fix_line}:{fix_column}"]
    args += ["--analyze"] * analyze + ["--plan", PLANNED[0]] * plan + ["--simulate"] * simulate
    if plan and simulate:
        args += ["--lenses", PLANNED[0], "--cancel", LONG, "--error", TYPO_MODEL]
    args += ["--nofix", f"{STEERING[0]}:{STEERING[2]}"]
    try:
        url = code.start(workspace)
        up = time.monotonic()
        proc = subprocess.run(
            [str(code.node), str(DRIVER), "--url", url, *args],
            env=code.env,
            capture_output=True,
            text=True,
            timeout=420,
        )
    finally:
        code.stop()
    # Where the time goes (shown with pytest -s): the build, code-server's start, the browser part.
    print(f"vsix {built - started:.1f} s, code-server {up - built:.1f} s, browser {time.monotonic() - up:.1f} s")
    report_file = OUT / "report.json"
    report = json.loads(report_file.read_text(encoding="utf-8")) if report_file.is_file() else {}
    failed = report.get("failed", {})
    assert proc.returncode == 0 and report.get("ok"), (
        f"the driver failed at {failed.get('step')!r} (screenshot {failed.get('screenshot')}; report {report_file}):\n"
        f"{failed.get('error') or proc.stderr}\nnotifications: {failed.get('notifications')}\n"
        f"--- code-server log ---\n{code.output()}"
    )

    assert report["open"]["mode"] == "DCML", report["open"]
    problems = "\n".join(report["diagnostics"]["rows"] + report["diagnostics"]["texts"])
    assert "`omegaa` is not declared; did you mean `omega`?" in problems, problems
    assert "DCML302" in problems, problems

    hover = report["hover"]["text"]
    assert "theta" in hover and "y[2]" in hover and "configuration" in hover, hover

    labels = set(report["completion"]["labels"])
    assert {"cos", "atan2", "omega", "v", "theta", "pi"} <= labels, labels
    assert not labels & {"BEGIN", "END", "ACTION"}, "no keyword inside an expression"

    fix = report["quickfix"]
    assert fix["titles"][0].startswith("Change to `omega`"), fix["titles"]
    assert example.path.read_text(encoding="utf-8") == example.text.replace(TYPO[1], TYPO[0]), "the fix, saved"

    message = report["generate"]["message"]
    assert message.startswith("DCML: wrote "), message
    written = sorted((workspace / "generated").rglob("*.py"))
    assert written and all(p.name in message for p in written), (message, written)
    assert "Unicycle" in written[0].read_text(encoding="utf-8")

    panels = []
    if analyze:
        shown = report["analyze"]
        assert shown["heading"] == "Analyze: Unicycle", shown
        assert "controllable" in shown["summary"] and "[g_v, g_omega]" in shown["summary"], shown["summary"]
        panels.append(shown)
    if plan:
        shown = report["plan"]
        assert shown["heading"] == "Plan: DifferentialDrive" and shown["summary"].strip(), shown
        assert shown["plot"]["width"] > 100 and shown["plot"]["lines"] > 0, shown["plot"]
        panels.append(shown)
    if simulate:
        shown = report["simulate"]
        assert shown["heading"] == "Simulate: Unicycle" and shown["summary"].strip(), shown
        assert shown["plot"]["width"] > 100 and shown["plot"]["height"] > 100 and shown["plot"]["lines"] > 0, shown
        assert shown["again"] == "Simulate again" and shown["rerun"]["summary"].strip(), shown
        assert sorted(workspace.rglob("*.simulation.svg")), "the plot is written in the workspace"
        panels.append(shown)
    for shown in panels:
        # Every result is shown in the one panel, reopened in place.
        results = [tab for tab in shown["tabs"] if tab and tab.startswith("DCML ")]
        assert len(results) == 1, f"one result panel: {shown['tabs']}"
    for shown in panels:
        if shown.get("plot"):
            check_plot(shown["plot"])
    if plan and simulate:
        check_lenses(report["lenses"])
        check_cancel(report["cancel"])
        check_one_error(report["error"])
    nofix = report["nofix"]
    assert not [t for t in nofix["titles"] if "periodic" in t], nofix  # DCML707's wrong hint is not offered
    assert (OUT / "success.png").is_file()


def check_plot(plot: dict) -> None:
    """Drawn for the panel (not a 10-inch figure scaled to half: 5 px labels) and dark in a dark theme."""
    assert plot["natural"] <= 1.15 * plot["width"], plot
    assert "vscode-dark" in plot["theme"] and "invert" in plot["filter"], plot


def check_lenses(lenses: dict) -> None:
    """With the result panel open, the actions come first and every lens is on screen; both clicks ran."""
    for when in ("before", "after"):
        shown = lenses[when]
        titles = [lens["text"] for lens in shown]
        assert titles[:4] == ["Simulate", "Plan", "Generate…", "Show generated code"], titles
        off = [lens for lens in shown if lens["command"] and not lens["onScreen"]]
        assert not off, f"lenses off-screen or covered ({when}): {off}"
    assert lenses["simulated"]["heading"] == "Simulate: DifferentialDrive" and lenses["simulated"]["plot"], lenses
    assert lenses["planned"]["heading"] == "Plan: DifferentialDrive" and lenses["planned"]["plot"], lenses
    check_plot(lenses["planned"]["plot"])
    assert lenses["full"].startswith("DifferentialDrive.plan.svg"), lenses["full"]  # "Open full size": its editor


def check_cancel(cancel: dict) -> None:
    """The panel ran at once (no old plot), the notification had Cancel and the server's count; Cancel kept the best
    path so far."""
    running = cancel["running"]
    assert running["heading"] == "Plan: DifferentialDrive" and not running["plot"], running
    assert any(b.startswith("Cancel") for b in running["buttons"]), running
    assert cancel["toast"]["message"].startswith("DCML: Plan DifferentialDrive"), cancel["toast"]
    assert "Cancel" in cancel["toast"]["buttons"], cancel["toast"]
    assert re.search(r"\d+ propagations", cancel["progress"]), cancel["progress"]
    stopped = cancel["stopped"]
    assert stopped["cancelled"] and "best" in stopped["cancelled"] and stopped["plot"]["lines"] > 0, stopped


def check_one_error(error: dict) -> None:
    """A scenario's typo: the server's one line, once; not languageclient's "Request … failed" as well."""
    messages = [n["message"] for n in error["all"]]
    typo = [m for m in messages if "omegaa" in m]
    assert len(typo) == 1 and "unknown action `omegaa`" in typo[0], messages
    assert not [m for m in messages if "executeCommand failed" in m or "[object Object]" in m], messages
    assert "unknown action `omegaa`" in error["failed"]["text"], error["failed"]


def test_readme_names_the_installed_code_server():
    """The README says which code-server (and so which VS Code) the test runs: the one install.sh installs."""
    version = re.search(r"^CODE_SERVER_VERSION=(\S+)$", INSTALL.read_text(encoding="utf-8"), re.M).group(1)
    section = README.read_text(encoding="utf-8").split("### VS Code", 1)[1].split("\n### ", 1)[0]
    assert f"code-server](https://github.com/coder/code-server) {version}" in section
