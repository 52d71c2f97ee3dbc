"""How dcml starts its Python children (the language server's analysis process and motion jobs, a
sweep's local Dask workers) so that nothing of the current folder or workspace runs in them.

Editors start the server in the workspace folder, and a sweep is started in a project folder. A plain
`python -c` or `python -m` puts its current folder first on `sys.path`, so a `json.py` (or `sympy.py`,
`dcml/__init__.py`, …) in a cloned repository would run as soon as a model is opened. A child is
therefore started with `-I` (isolated mode: neither the current folder nor the script's folder on
`sys.path`, no `PYTHON*` variables, no user site) in a private, empty working folder, and then given
an explicit `sys.path`: this process's own, less what is implicit in how it was started (the empty
entry and its current folder, which `python -m dcml.lsp` put there). The site folders this process
processed are processed again first, so an editable install's import hook (a `.pth` file that
installs a finder) works in the child as here, a venv's or the user's alike.

This module imports the standard library alone (a test loads it by file, without dcml's libraries).
"""

from __future__ import annotations

import json
import os
import site
import sys
from typing import Any

#: Interpreter options of every child: isolated mode.
FLAGS = ("-I",)


def _current_folder() -> set[str]:
    try:
        return {os.path.realpath(os.getcwd())}
    except OSError:  # removed meanwhile
        return set()


#: The current folder when this process started (a later `chdir` does not make it trusted).
_START_FOLDER = _current_folder()


def trusted_path() -> list[str]:
    """This process's `sys.path` without the entries a workspace controls: the empty entry (`-c`), a
    relative one (resolved against the current folder), and the current folder itself (`-m`)."""
    here = _current_folder() | _START_FOLDER
    found = []
    for entry in map(str, sys.path):  # a path-like entry is sent as plain text
        if not entry or not os.path.isabs(entry) or os.path.realpath(entry) in here:
            continue
        if entry not in found:
            found.append(entry)
    return found


def site_folders() -> list[str]:
    """The site folders this process processed (their `.pth` files ran there): a venv's or the
    system's site-packages, and the user's own when this process used it."""
    folders = [*getattr(site, "getsitepackages", list)()]
    if site.ENABLE_USER_SITE and not sys.flags.no_user_site:
        folders.append(site.getusersitepackages())
    path = set(sys.path)
    return [f for f in folders if f in path]


def hello() -> dict[str, Any]:
    """What a child's bootstrap needs: its `sys.path` and the site folders to process first."""
    return {"path": trusted_path(), "sites": site_folders()}


#: The start of every child's bootstrap (`python -I -c`): `hello` is the dict above, read by the code
#: before this; the standard library alone is imported until `sys.path` is set.
SETUP = (
    "import site\n"
    "known = set(sys.path)\n"
    "for folder in hello['sites']:\n"
    "    if folder not in known:\n"
    "        site.addsitedir(folder)\n"
    "sys.path[:] = hello['path']\n"
)


def bootstrap(code: str) -> str:
    """A child's program (`python -I -c`) that reads `hello` (JSON) from its first argument, sets up
    its sys.path (`SETUP`), then runs `code`."""
    return "import json, sys\nhello = json.loads(sys.argv[1])\n" + SETUP + code


def python(code: str, *args: str) -> list[str]:
    """The command line of a child running `code` isolated (see the module's docstring)."""
    return [sys.executable, *FLAGS, "-c", code, *args]


def command(code: str) -> list[str]:
    """The command line of a child running `code` after `bootstrap`."""
    return python(bootstrap(code), json.dumps(hello()))
