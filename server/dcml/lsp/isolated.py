"""How the server starts its Python children (the analysis process, the motion jobs) so that nothing
of the workspace runs in them: isolated (`python -I`, an explicit `sys.path`: `dcml.isolation`, which
says why, and which a sweep's workers use too) in a private, empty working folder made here.
"""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile

# the children's command lines are `dcml.isolation`'s (a sweep's workers start the same way)
from ..isolation import FLAGS, SETUP, bootstrap, command, hello, python, site_folders, trusted_path

__all__ = ["FLAGS", "SETUP", "bootstrap", "command", "folder", "hello", "motion_job", "python"]
__all__ += ["site_folders", "trusted_path"]

_FOLDER: list[str] = []


def motion_job() -> list[str]:
    """The command line of one motion job (`dcml.jobs.motion_child`)."""
    return command("from dcml.jobs.motion_child import main\nsys.exit(main())\n")


def folder() -> str:
    """The children's working folder: private (0700) and empty, made once per server, removed when
    it exits. A relative path in a child never reaches the workspace."""
    if _FOLDER and os.path.isdir(_FOLDER[0]):
        return _FOLDER[0]
    try:
        made = tempfile.mkdtemp(prefix="dcml-children-")
    except OSError:  # no temporary folder can be made: the root folder holds nothing of the workspace
        return os.path.abspath(os.sep)
    _FOLDER[:] = [made]
    atexit.register(shutil.rmtree, made, True)
    return made
