"""DCML — Differential Constraints Modeling Language for the motion models of mobile robots.

The Python API (the README's "Python API" section)::

    import dcml
    doc = dcml.load("examples/listing4-bart.dcml")   # raises dcml.DcmlError with diagnostics on errors
    bart = doc.model("Bart")
    [c.name for c in bart.configs]

Only the language core is imported here. The other layers are imported by what uses them:
`dcml.codegen` (generated code, through the SymPy layer `dcml.symbolic`; `generate` below imports
it when called), `dcml.numeric` (f and its Jacobians on NumPy arrays) and `dcml.lsp` (the language
server). The layers and their rules: docs/architecture.md.
"""

from __future__ import annotations

from pathlib import Path

from .language import Analyzer, DcmlError, Diagnostic, Document, Model, analyze

__version__ = "0.1.0"


def loads(text: str, source: str = "<string>", strict: bool = False) -> Document:
    """Analyse DCML text; raise `DcmlError` (carrying every diagnostic) if it has errors, or also
    warnings when `strict`."""
    doc = analyze(text)
    if doc.has_errors or (strict and doc.diagnostics):
        raise DcmlError(list(doc.diagnostics), source)
    return doc


def load(path: str | Path, strict: bool = False) -> Document:
    """Read and analyse a `.dcml` file (see `loads`)."""
    doc = Analyzer().analyze_bytes(Path(path).read_bytes())
    if doc.has_errors or (strict and doc.diagnostics):
        raise DcmlError(list(doc.diagnostics), str(path))
    return doc


def generate(source: str | Path | Document, target: str, model: str | None = None) -> dict[str, str]:
    """Generated code for `target` ("java", "python", "c", "cpp" or "casadi") as {relative path: text}.
    `source` is a Document, a path to a .dcml file, or DCML text. Raises DcmlError on errors in the
    document and dcml.codegen.GenerationError when the target cannot take the model."""
    from . import codegen  # imported here: SymPy is loaded only when code is generated

    name = None
    if isinstance(source, Document):
        document = source
    elif isinstance(source, Path) or ("\n" not in source and "BEGIN" not in source):
        document, name = load(source), Path(source).name
    else:
        document = loads(source)
    return codegen.generate(document, target, model, source=name)


__all__ = [
    "Analyzer",
    "DcmlError",
    "Diagnostic",
    "Document",
    "Model",
    "__version__",
    "analyze",
    "generate",
    "load",
    "loads",
]
