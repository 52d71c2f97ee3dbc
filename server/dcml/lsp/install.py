"""How to install the language server, said the same way everywhere.

dcml is not on PyPI, so installing its `lsp` extra from PyPI installs nothing: the hint names the installs that
work (a clone, a built wheel, git). The editor plugins repeat `INSTALL_HINT` word for word
(`tests/test_install_hints.py` keeps them equal). This module imports nothing outside the standard
library: it must work where pygls is missing.
"""

from __future__ import annotations

INSTALL_HINT = (
    "pip install -e '.[lsp]' in a clone of the dcml repository; "
    "or pip install '<dcml wheel file>[lsp]'; or pip install 'dcml[lsp] @ git+<repository URL>'"
)

#: The top-level modules that the `lsp` extra brings (pygls and what it depends on).
LSP_MODULES = frozenset({"pygls", "lsprotocol", "cattrs", "attrs", "attr"})


def missing_lsp_extra(error: ImportError) -> str | None:
    """The one-line message for an ImportError caused by a missing (or too old) `lsp` extra, or
    None when the error is something else (a bug, to be shown as such)."""
    root = (error.name or "").split(".")[0]
    if root not in LSP_MODULES:
        return None
    return f"dcml-lsp: the language server needs the `lsp` extra ({error}); install it: {INSTALL_HINT}"
