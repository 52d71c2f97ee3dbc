"""`dcml-lsp` before the session: a core-only install (no pygls) and a log file that cannot be
written give one line on stderr and exit code 2, never a traceback; `--version` checks that the
server can start."""

from __future__ import annotations

import subprocess
import sys

import pytest
from dcml import __version__
from dcml.lsp.install import INSTALL_HINT

# Runs `dcml-lsp` (or `python -m dcml.lsp`) with every import of the given modules failing, as
# in an installation without the `lsp` extra.
WITHOUT = r"""
import runpy, sys
from importlib.abc import MetaPathFinder
BLOCKED = set(sys.argv[1].split(","))
class Missing(MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in BLOCKED:
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        return None
sys.meta_path.insert(0, Missing())
entry = sys.argv[2]
sys.argv = ["dcml-lsp", *sys.argv[3:]]
if entry == "module":
    runpy.run_module("dcml.lsp", run_name="__main__", alter_sys=True)
else:
    from dcml.lsp.main import main
    sys.exit(main())
"""


def run_without(blocked: str, entry: str, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", WITHOUT, blocked, entry, *args],
        capture_output=True,
        text=True,
        timeout=60,
        stdin=subprocess.DEVNULL,
    )


def one_line_missing_extra(ran: subprocess.CompletedProcess[str]) -> str:
    assert ran.returncode == 2, ran
    assert "Traceback" not in ran.stderr and ran.stdout == "", ran
    lines = ran.stderr.strip().splitlines()
    assert len(lines) == 1, ran.stderr
    return lines[0]


@pytest.mark.parametrize("entry", ["script", "module"])
@pytest.mark.parametrize("args", [["--stdio"], [], ["--version"], ["--tcp", "127.0.0.1:1"]])
def test_without_pygls(entry, args):
    line = one_line_missing_extra(run_without("pygls", entry, *args))
    assert "`lsp` extra" in line and "pygls" in line and INSTALL_HINT in line


def test_without_lsprotocol():
    line = one_line_missing_extra(run_without("lsprotocol", "script", "--version"))
    assert "lsprotocol" in line and INSTALL_HINT in line


def test_help_needs_no_pygls():
    ran = run_without("pygls,lsprotocol", "script", "--help")
    assert ran.returncode == 0 and "--stdio" in ran.stdout


def test_version_when_the_server_can_start():
    ran = run_without("nothing", "script", "--version")
    assert ran.returncode == 0 and ran.stdout.strip() == f"dcml-lsp {__version__}", ran


@pytest.mark.parametrize("where", ["/nonexistent/x.log", "directory"])
def test_an_unwritable_log_file(tmp_path, where):
    path = str(tmp_path) if where == "directory" else where
    ran = subprocess.run(
        [sys.executable, "-m", "dcml.lsp", "--stdio", "--log-file", path],
        capture_output=True,
        text=True,
        timeout=60,
        stdin=subprocess.DEVNULL,
    )
    assert ran.returncode == 2 and "Traceback" not in ran.stderr, ran
    lines = ran.stderr.strip().splitlines()
    assert len(lines) == 1 and path in lines[0] and "--log-file" in lines[0], ran.stderr
