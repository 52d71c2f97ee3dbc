"""The analysis layer: what kind of control system a model is, with SymPy.

`analyze_control(model)` splits f = f0 + G·u (exactly), says whether there is drift, takes the
generic rank of G and of its Lie-bracket closure depth by depth, gives the verdict (controllable by
Chow–Rashevskii, holonomic, nonholonomic, accessible…) and the Pfaffian constraints as DCML text;
`linearize(model, at)` gives A = ∂f/∂x, B = ∂f/∂u at a point and the Kalman rank. Everything is
over the differential configurations (algebraic ones are functions of them), and every result says
so. Importing the package registers the facts stage "analysed" (`analyze_control` with its default
options), so the language server and the CLI share one analysis per model text.
"""

from .control import ANALYSED, DEFAULT_DEADLINE, ControlAnalysis, analyze_control
from .linear import Linearization, linearize
from .sampling import AnalysisError

__all__ = [
    "ANALYSED",
    "DEFAULT_DEADLINE",
    "AnalysisError",
    "ControlAnalysis",
    "Linearization",
    "analyze_control",
    "linearize",
]
