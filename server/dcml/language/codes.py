"""The one table of diagnostic codes.

Codes are stable: a code, once published, keeps its meaning. They are grouped by area, one hundred
per area: 1xx syntax, 2xx structure, 3xx names, 4xx equations, 5xx warnings, 6xx targets,
7xx values (defaults, limits, angles).
The README's table is generated from (and tested against) this one.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from enum import StrEnum
from types import MappingProxyType

from .builtins import Kind


class Severity(StrEnum):
    ERROR = "error"
    WARNING = "warning"
    INFO = "info"


@dataclass(frozen=True)
class Code:
    code: str
    severity: Severity
    area: str
    title: str


def _table(*rows: tuple[str, str, str, str]) -> dict[str, Code]:
    return {code: Code(code, Severity(sev), area, title) for code, sev, area, title in rows}


CODES: dict[str, Code] = _table(
    ("DCML101", "error", "syntax", "unexpected token"),
    ("DCML102", "error", "syntax", "unterminated comment"),
    ("DCML103", "error", "syntax", "missing END"),
    ("DCML104", "error", "syntax", "missing `;`"),
    ("DCML105", "error", "syntax", "stray character"),
    ("DCML106", "error", "syntax", "text outside a model"),
    ("DCML107", "error", "syntax", "expression nested too deeply"),
    ("DCML108", "error", "syntax", "document has no model"),
    ("DCML109", "error", "syntax", "file is not valid UTF-8 text"),
    ("DCML110", "error", "syntax", "name with non-ASCII characters"),
    ("DCML201", "error", "structure", "duplicate model name"),
    ("DCML202", "error", "structure", "duplicate section"),
    ("DCML203", "error", "structure", "missing ACTION section"),
    ("DCML204", "error", "structure", "missing CONFIG section"),
    ("DCML205", "error", "structure", "model has no equations"),
    ("DCML206", "error", "structure", "empty list"),
    ("DCML207", "warning", "structure", "sections out of order"),
    ("DCML301", "error", "names", "duplicate name"),
    ("DCML302", "error", "names", "undeclared name"),
    ("DCML303", "error", "names", "predefined constant redeclared"),
    ("DCML304", "error", "names", "function name redeclared"),
    ("DCML305", "error", "names", "reserved word used as a name"),
    ("DCML306", "error", "names", "unknown function"),
    ("DCML307", "error", "names", "wrong number of arguments"),
    ("DCML308", "error", "names", "function used as a value"),
    ("DCML309", "error", "names", "value called as a function"),
    ("DCML401", "error", "equations", "derivative of a non-configuration"),
    ("DCML402", "error", "equations", "assignment to an action"),
    ("DCML403", "error", "equations", "assignment to a parameter"),
    ("DCML404", "error", "equations", "assignment to a constant"),
    ("DCML405", "error", "equations", "configuration without an equation"),
    ("DCML406", "error", "equations", "two equations for one name"),
    ("DCML407", "error", "equations", "variable never defined"),
    ("DCML408", "error", "equations", "dependency cycle"),
    ("DCML409", "error", "equations", "number out of range or without a real value"),
    ("DCML501", "warning", "warnings", "unused action"),
    ("DCML502", "warning", "warnings", "unused parameter"),
    ("DCML503", "warning", "warnings", "unused constant"),
    ("DCML504", "warning", "warnings", "unused variable"),
    ("DCML505", "warning", "warnings", "division by a literal zero"),
    ("DCML601", "error", "targets", "name unusable in the target language"),
    ("DCML701", "error", "values", "lower limit not below upper"),
    ("DCML702", "error", "values", "default outside its limits"),
    ("DCML703", "error", "values", "default or limit not constant"),
    ("DCML704", "error", "values", "`periodic` on a non-configuration"),
    ("DCML705", "error", "values", "default on a non-parameter"),
    ("DCML706", "error", "values", "limit on a constant or variable"),
    ("DCML707", "info", "values", "angle not marked periodic"),
    ("DCML708", "error", "values", "half-open interval on a non-periodic name"),
    ("DCML709", "warning", "values", "periodic range not a full turn"),
)

#: The warning for a declared name that nothing reads, by the kind of the name (a configuration
#: variable has none: without an equation it is DCML405). The checker reports them, the quick fix
#: removes the name, the language server shows them as unnecessary code.
UNUSED_BY_KIND: Mapping[Kind, str] = MappingProxyType(
    {Kind.ACTION: "DCML501", Kind.PARAM: "DCML502", Kind.CONST: "DCML503", Kind.VAR: "DCML504"}
)
UNUSED_CODES: frozenset[str] = frozenset(UNUSED_BY_KIND.values())
