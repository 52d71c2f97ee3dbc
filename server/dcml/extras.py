"""The optional extras, and the one way to say that one is missing.

dcml is not on PyPI, so a hint never says `pip install 'dcml[...]'` (that installs nothing): it names the
install from a clone, as the language server's longer hint (`dcml.lsp.install`) does. Standard library only:
this module must work where every extra is missing.
"""

from __future__ import annotations

#: extra → what it brings (pyproject.toml's [project.optional-dependencies] is the list itself).
EXTRAS: dict[str, str] = {
    "codegen": "SymPy",
    "analysis": "SymPy",
    "numeric": "SymPy, NumPy",
    "sim": "NumPy, SciPy, SymPy, matplotlib, tqdm",
    "plan": "OMPL, CasADi and the `sim` extra",
    "mpc": "CasADi and the `sim` extra",
    "sweep": "Dask (distributed), pyarrow and the `plan` extra",
    "fmu": "SymPy",
    "lsp": "pygls, lsprotocol",
    "bench": "numba, numbalsoda (built with gfortran) and CasADi: bench/bench_sim.py's peers",
}


def install_command(extra: str) -> str:
    return f"pip install -e '.[{extra}]'"


def missing_extra(purpose: str, extra: str) -> str:
    """`purpose` ("dcml plan", "control analysis") cannot run: the one-line message naming the extra and its install."""
    return (
        f"{purpose} needs the `{extra}` extra ({EXTRAS[extra]}), which is not installed; "
        f"from a clone of dcml: {install_command(extra)}"
    )
