"""The symbolic layer: a checked model lowered with SymPy (with `dcml.analysis`, the only layers that
import it; docs/architecture.md).

`lower(model)` turns a checked model into a `System` of kernels (f, ∂f/∂x, ∂f/∂u, projection);
`render(kernel, dialect, names, temporaries)` prints a kernel for one target language as plain
strings, so code generators never touch SymPy objects, after `optimize` has turned it into cheap
straight-line code (common subexpressions computed once, sums collected and factored, invariant
values first).
"""

from .convert import SymbolicError
from .printing import DIALECTS, Code, render
from .system import Kernel, System, lower

__all__ = ["DIALECTS", "Code", "Kernel", "SymbolicError", "System", "lower", "render"]
