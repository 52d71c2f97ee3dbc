"""The VS Code extension (editors/vscode). No VS Code binary can be installed here, so: its manifest and
language configuration are checked, and it is built as CI builds it — `npm ci`, `npm run compile`, its
Node unit tests (`node --test`: server lookup, command arguments, and the packaged TextMate grammar run
through vscode-textmate, VS Code's own tokenizer), `vsce package` — in a copy of the tree, and the .vsix
is inspected. Every keyword, function and constant of the core's tables is tokenized there too."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest
from dcml.codegen.targets import TARGETS
from dcml.language.builtins import CONSTANTS, FUNCTIONS, KEYWORDS
from test_editors_support import EDITORS, EXAMPLES, REPO, VALUES_PROBES, VALUES_SAMPLE, missing, require_tool

VSCODE = EDITORS / "vscode"
GRAMMAR = REPO / "grammar" / "dcml.tmLanguage.json"
SERVER_SETTINGS = ("dcml.server.path", "dcml.targets", "dcml.outputDirectory", "dcml.trace.server")


def manifest() -> dict:
    return json.loads((VSCODE / "package.json").read_text(encoding="utf-8"))


def version(text: str) -> tuple[int, ...]:
    return tuple(int(p) for p in re.search(r"(\d+)\.(\d+)\.(\d+)", text).groups())


# -- the files ---------------------------------------------------------------------------------


def test_manifest_declares_the_servers_own_semantic_token_types():
    from dcml.language.services.highlight import TOKEN_TYPES
    from lsprotocol.types import SemanticTokenTypes

    standard = {t.value for t in SemanticTokenTypes}  # VS Code knows these; the others must be declared
    declared = {t["id"]: t for t in manifest()["contributes"]["semanticTokenTypes"]}
    custom = set(TOKEN_TYPES) - standard
    assert custom == set(declared), "declare each non-standard token type of the server's legend"
    for token_type in declared.values():
        assert token_type["superType"] in standard and token_type["description"]
    (scopes,) = manifest()["contributes"]["semanticTokenScopes"]
    assert scopes["language"] == "dcml" and set(scopes["scopes"]) == custom


def test_manifest_language_grammar_commands_and_settings():
    pkg = manifest()
    contributes = pkg["contributes"]
    (language,) = contributes["languages"]
    assert language["id"] == "dcml" and language["extensions"] == [".dcml"]
    assert language["configuration"] == "./language-configuration.json"
    (grammar,) = contributes["grammars"]
    assert grammar == {"language": "dcml", "scopeName": "source.dcml", "path": "./syntaxes/dcml.tmLanguage.json"}
    titles = {c["command"]: f"{c['category']}: {c['title']}" for c in contributes["commands"]}
    assert titles["dcml.generateCode"] == "DCML: Generate code…"
    assert titles["dcml.showGeneratedCode"] == "DCML: Show generated code"
    assert not {"dcml.generate", "dcml.preview"} & set(titles), "the server's command ids are the server's"
    properties = contributes["configuration"]["properties"]
    assert set(SERVER_SETTINGS) <= set(properties)
    assert properties["dcml.server.path"]["default"] == "dcml-lsp"
    assert properties["dcml.targets"]["items"]["enum"] == list(TARGETS)
    assert properties["dcml.trace.server"]["enum"] == ["off", "messages", "verbose"]
    assert pkg["main"] == "./out/extension.js"
    assert "onLanguage:dcml" in pkg["activationEvents"]


#: Each setting the server reads (`dcml.lsp.settings.Settings`) and the VS Code setting that gives it.
VSCODE_SETTING_OF = {
    "debounce_ms": "dcml.diagnostics.debounce",
    "inlay_hints": "dcml.inlayHints.enabled",
    "code_lens": "dcml.codeLens.enabled",
    "analysis": "dcml.analysis.enabled",
    "targets": "dcml.targets",
    "output_directory": "dcml.outputDirectory",
    "max_workspace_files": "dcml.maxWorkspaceFiles",
    "motion_processes": "dcml.motion.maxProcesses",
}


def test_every_server_setting_is_a_vscode_setting_the_server_reads_back():
    """A setting the server reads can be set in VS Code's settings UI (motion.maxProcesses and
    maxWorkspaceFiles could not), and the value VS Code sends for it is the one the server takes."""
    import dataclasses

    from dcml.lsp.settings import MAX_MOTION_PROCESSES, Settings

    assert {f.name for f in dataclasses.fields(Settings)} == set(VSCODE_SETTING_OF)
    properties = manifest()["contributes"]["configuration"]["properties"]
    assert set(VSCODE_SETTING_OF.values()) <= set(properties)
    assert properties["dcml.motion.maxProcesses"]["maximum"] == MAX_MOTION_PROCESSES
    for field, key in VSCODE_SETTING_OF.items():  # the section VS Code sends, nested by the key's dots
        default = properties[key]["default"]
        section: dict = {}
        *outer, last = key.split(".")[1:]
        node = section
        for part in outer:
            node = node.setdefault(part, {})
        given = 3 if field == "motion_processes" else default  # its default (null) means the server's own
        node[last] = given
        expected = tuple(given) if field == "targets" else given
        if field == "output_directory":
            expected = given or Settings().output_directory  # empty: the server's default
        assert getattr(Settings.from_json(section), field) == expected, key
    assert Settings.from_json({"motion": {"maxProcesses": None}}).motion_processes == Settings().motion_processes


def test_motion_commands_follow_the_servers_contract():
    """The palette's DCML: Simulate / Plan / Track / Analyze, and src/motion.ts's ids and titles equal to the
    server's (dcml.motion_contract); the server's own ids are not the extension's commands."""
    from dcml.motion_contract import COMMANDS

    contributes = manifest()["contributes"]
    titles = {c["command"]: f"{c['category']}: {c['title']}" for c in contributes["commands"]}
    palette = {
        "dcml.simulateModel": "dcml.simulate",
        "dcml.planModel": "dcml.plan",
        "dcml.trackModel": "dcml.track",
        "dcml.analyzeModel": "dcml.analyze",
    }
    for command, server in palette.items():
        assert titles[command] == f"DCML: {COMMANDS[server]}"
        assert {"command": command, "when": "editorLangId == dcml"} in contributes["menus"]["commandPalette"]
    assert not set(COMMANDS) & set(titles), "the server's command ids are the server's"
    source = (VSCODE / "src" / "motion.ts").read_text(encoding="utf-8")
    block = re.search(r"MOTION_COMMANDS: Record<string, string> = \{(.*?)\};", source, re.S).group(1)
    assert dict(re.findall(r'"([\w.]+)": "(\w+)"', block)) == COMMANDS
    block = re.search(r"PALETTE_COMMANDS: Record<string, string> = \{(.*?)\};", source, re.S).group(1)
    assert dict(re.findall(r'"([\w.]+)": "([\w.]+)"', block)) == palette


def test_server_path_setting_is_read_in_remote_windows_and_restricted_when_untrusted():
    """`machine-overridable` (and `machine`) values in User settings are dropped in a remote window; `window` is
    read from User, Remote and Workspace settings, and an untrusted workspace cannot set it."""
    pkg = manifest()
    setting = pkg["contributes"]["configuration"]["properties"]["dcml.server.path"]
    assert setting["scope"] == "window"
    untrusted = pkg["capabilities"]["untrustedWorkspaces"]
    assert untrusted["supported"] == "limited" and untrusted["restrictedConfigurations"] == ["dcml.server.path"]


def test_the_client_reports_changed_models_and_scenarios():
    """The server re-checks models changed on disk and finds scenarios for its lenses: both need the events."""
    source = (VSCODE / "src" / "extension.ts").read_text(encoding="utf-8")
    watched = re.findall(r'createFileSystemWatcher\("([^"]+)"\)', source)
    assert {"**/*.dcml", "**/*.toml"} <= set(watched)


def test_engines_and_pinned_tools():
    """vscode-languageclient 11 needs VS Code ≥ 1.91; @vscode/vsce 4 needs Node 22, so 3.9 is pinned."""
    pkg = manifest()
    lock = json.loads((VSCODE / "package-lock.json").read_text(encoding="utf-8"))
    client = lock["packages"]["node_modules/vscode-languageclient"]
    assert version(client["version"])[0] == 11
    needed = version(client["engines"]["vscode"])
    assert version(pkg["engines"]["vscode"]) >= needed
    types = lock["packages"]["node_modules/@types/vscode"]["version"]
    assert version(types)[:2] <= version(pkg["engines"]["vscode"])[:2], "vsce refuses @types/vscode newer than engines"
    vsce = lock["packages"]["node_modules/@vscode/vsce"]
    assert version(vsce["version"])[:2] == (3, 9) and vsce["engines"]["node"] == ">= 20"


def test_lock_file_matches_the_manifest():
    pkg = manifest()
    lock = json.loads((VSCODE / "package-lock.json").read_text(encoding="utf-8"))
    root = lock["packages"][""]
    assert lock["lockfileVersion"] >= 2
    assert root["dependencies"] == pkg["dependencies"]
    assert root["devDependencies"] == pkg["devDependencies"]
    for name in [*pkg["dependencies"], *pkg["devDependencies"]]:
        assert f"node_modules/{name}" in lock["packages"], name


def test_build_outputs_are_ignored():
    ignored = (VSCODE / ".gitignore").read_text(encoding="utf-8").split()
    for entry in ("node_modules/", "out/", "*.vsix", "syntaxes/"):
        assert entry in ignored, entry


def test_language_configuration():
    config = json.loads((VSCODE / "language-configuration.json").read_text(encoding="utf-8"))
    assert config["comments"] == {"lineComment": "//", "blockComment": ["/*", "*/"]}
    assert config["brackets"] == [["(", ")"]]
    assert {"open": "(", "close": ")"} in config["autoClosingPairs"]
    word = re.compile(config["wordPattern"])
    for sample in ("theta", "x_front", "_k2", "1e-3", "2.5E+4", ".5"):
        assert word.fullmatch(sample), sample
    assert [m.group() for m in word.finditer("d(x)=v*cos(theta)-2")] == ["d", "x", "v", "cos", "theta", "2"]


# -- the build ---------------------------------------------------------------------------------


def npm(args: list[str], cwd: Path, env: dict[str, str], timeout: float = 240) -> str:
    proc = subprocess.run(
        ["npm", *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout, stdin=subprocess.DEVNULL
    )
    assert proc.returncode == 0, f"npm {' '.join(args)} failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}"
    return proc.stdout + proc.stderr


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> Path:
    """The extension built from a copy of the repository's files: npm ci, compile, unit tests, vsce package."""
    require_tool("npm", "Node 20 with npm")
    node = require_tool("node", "Node 20 with npm")
    node_version = subprocess.run([node, "--version"], capture_output=True, text=True, check=True).stdout
    if version(node_version) < (20, 0, 0):
        missing(f"Node {node_version.strip()} is too old: @vscode/vsce 3.9 needs Node 20")
    root = tmp_path_factory.mktemp("vscode-build")
    ignore = shutil.ignore_patterns("node_modules", "out", "syntaxes", "*.vsix")
    shutil.copytree(VSCODE, root / "editors" / "vscode", ignore=ignore)
    (root / "grammar").mkdir()
    shutil.copy2(GRAMMAR, root / "grammar")
    shutil.copytree(EXAMPLES, root / "examples")
    ext = root / "editors" / "vscode"
    env = {k: v for k, v in os.environ.items() if not k.startswith("npm_")}
    env.update({"npm_config_cache": str(root / "npm-cache"), "npm_config_update_notifier": "false", "CI": "true"})
    npm(["ci", "--no-audit", "--no-fund"], ext, env)
    npm(["run", "compile"], ext, env)
    tests = npm(["test"], ext, env)
    assert re.search(r"^# fail 0$", tests, re.M) and re.search(r"^# pass [1-9]", tests, re.M), tests
    npm(["run", "package", "--", "--out", "dcml.vsix"], ext, env)
    return ext


def test_vsix_contents(built):
    with zipfile.ZipFile(built / "dcml.vsix") as vsix:
        names = set(vsix.namelist())
        for needed in (
            "extension.vsixmanifest",
            "extension/package.json",
            "extension/out/extension.js",
            "extension/out/server.js",
            "extension/language-configuration.json",
            "extension/syntaxes/dcml.tmLanguage.json",
            "extension/node_modules/vscode-languageclient/package.json",
        ):
            assert needed in names, needed
        assert vsix.read("extension/syntaxes/dcml.tmLanguage.json").decode() == GRAMMAR.read_text(encoding="utf-8")
        packaged = json.loads(vsix.read("extension/package.json"))
        assert packaged["contributes"] == manifest()["contributes"]
        leaked = [n for n in names if n.startswith(("extension/src/", "extension/out/test/", "extension/scripts/"))]
        assert not leaked, leaked
        dev_only = [n for n in names if re.match(r"extension/node_modules/(typescript|@vscode/vsce|vscode-textm)", n)]
        assert not dev_only, dev_only[:5]
        manifest_xml = vsix.read("extension.vsixmanifest").decode()
        assert 'Id="dcml"' in manifest_xml and 'Publisher="dcml"' in manifest_xml


def test_extension_entry_point_exports_activate(built):
    js = (built / "out" / "extension.js").read_text(encoding="utf-8")
    assert "exports.activate" in js and "exports.deactivate" in js
    assert 'require("vscode-languageclient/node")' in js


def tokenize(built: Path, text: str, tmp_path: Path) -> list[list[dict]]:
    sample = tmp_path / "sample.dcml"
    sample.write_text(text, encoding="utf-8")
    out = subprocess.run(
        ["node", "scripts/tokenize.js", str(sample), str(built / "syntaxes" / "dcml.tmLanguage.json")],
        cwd=built,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def test_every_table_word_is_highlighted_by_vscode_textmate(built, tmp_path):
    expected: dict[str, str] = {}
    for keyword in KEYWORDS:
        expected[keyword] = "keyword.control.model" if keyword in ("BEGIN", "END") else "storage.type.section"
    for name in FUNCTIONS:
        expected[name] = "support.function.builtin"
    for name in CONSTANTS:
        expected[name] = "constant.language"
    # Each word alone on a line, inside an expression-like context.
    lines = tokenize(built, "\n".join(f"{word} (x)" for word in expected), tmp_path)
    for (word, scope), tokens in zip(expected.items(), lines, strict=False):
        first = tokens[0]
        assert first["text"] == word and first["scopes"][-1].startswith(scope), (word, tokens)


def test_in_and_periodic_are_keywords_only_in_declarations(built, tmp_path):
    lines = tokenize(built, VALUES_SAMPLE, tmp_path)

    def scopes(line: int, word: str, nth: int = 0) -> list[str]:
        return [t["scopes"] for t in lines[line] if t["text"] == word][nth]

    for line, word, nth, keyword in VALUES_PROBES:
        scope = scopes(line, word, nth)[-1]
        expected = "keyword.other.declaration.dcml" if keyword else "variable.other.dcml"
        assert scope == expected, (line, word, nth, scopes(line, word, nth))
    assert "meta.declaration.dcml" in scopes(1, "in", 1) and "meta.declaration.dcml" not in scopes(4, "in")
    assert scopes(1, "[")[-1] == "punctuation.section.brackets.begin.dcml"
    assert scopes(1, "]")[-1] == "punctuation.section.brackets.end.dcml"
    assert scopes(3, ")")[-1] == "punctuation.section.parens.end.dcml"
    assert scopes(2, "pi")[-1] == "constant.language.dcml"
    assert scopes(2, "PARAM")[-1] == "storage.type.section.dcml"
    assert scopes(2, ";")[-1] == "punctuation.terminator.statement.dcml"
