"""Diagnostics: what the checker reports, with a code from the one table in `codes`."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from .codes import CODES, Severity
from .positions import Span
from .quoting import escape


@dataclass(frozen=True, slots=True)
class Diagnostic:
    code: str
    message: str
    span: Span
    #: Machine-readable facts for quick fixes, e.g. {"suggestion": "theta"} or {"name": "k"}.
    data: dict[str, Any] = field(default_factory=dict, compare=False)
    severity: Severity = Severity.ERROR

    @classmethod
    def make(cls, code: str, message: str, span: Span, **data: Any) -> Diagnostic:
        # Messages quote user text with `quoting.quote`; escaping here too keeps any message that
        # forgets to from carrying a control character to a terminal.
        return cls(code, escape(message), span, data, CODES[code].severity)

    @property
    def is_error(self) -> bool:
        return self.severity is Severity.ERROR

    def shifted(self, lines: int, offset: int) -> Diagnostic:
        if not lines and not offset:
            return self
        return Diagnostic(self.code, self.message, self.span.shifted(lines, offset), self.data, self.severity)


class DcmlError(Exception):
    """Raised by the Python API when a document has errors; carries every diagnostic."""

    def __init__(self, diagnostics: list[Diagnostic], source: str = "<string>") -> None:
        self.diagnostics = diagnostics
        self.source = source
        errors = [d for d in diagnostics if d.is_error]
        first = errors[0] if errors else diagnostics[0]
        more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
        super().__init__(f"{source}:{first.span.line + 1}:{first.span.column + 1}: {first.code} {first.message}{more}")
