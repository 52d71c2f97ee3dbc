"""The FMU's XML: `modelDescription.xml` for FMI 3.0 or 2.0 from the variable table (`variables`), and
FMI 3's `sources/buildDescription.xml`. Units are left out: a DCML model declares none."""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from xml.sax import saxutils

from .variables import Table, Variable

#: What XML 1.0 cannot hold even escaped (a doc comment may have anything).
_NOT_XML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff\ufffe\uffff]")


def quoteattr(text: str) -> str:
    """`text` as a quoted XML attribute, without the characters XML cannot hold."""
    return saxutils.quoteattr(_NOT_XML.sub("", text))


def compiled(model_c: str, fmi: int) -> tuple[str, ...]:
    """The sources an importer compiles (each includes the others it needs)."""
    return (model_c, f"dcml_fmi{fmi}.c")


def description(
    table: Table,
    *,
    fmi: int,
    kinds: Sequence[str],
    name: str,
    identifier: str,
    doc: str,
    token: str,
    tool: str,
    sources: Sequence[str],
) -> str:
    """modelDescription.xml (`kinds`: "me", "cs")."""
    return _description(_VERSIONS[fmi], table, kinds, name, identifier, doc, token, tool, sources)


def build_description(identifier: str, sources: Sequence[str]) -> str:
    """FMI 3's sources/buildDescription.xml: one build configuration of the C99 sources."""
    files = "\n".join(f"      <SourceFile name={quoteattr(s)}/>" for s in sources)
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        '<fmiBuildDescription fmiVersion="3.0">\n'
        f"  <BuildConfiguration modelIdentifier={quoteattr(identifier)}>\n"
        '    <SourceFileSet language="C99">\n'
        f"{files}\n"
        "    </SourceFileSet>\n"
        '    <Library name="m"/>\n'
        "  </BuildConfiguration>\n"
        "</fmiBuildDescription>\n"
    )


def _number(value: float | int) -> str:
    if isinstance(value, int):
        return str(value)
    return repr(float(value))


_CATEGORIES = (
    ("logStatusError", "a call refused: a value out of its limits, an integrator failure, an unsupported call"),
    ("logEvents", "debug messages (fmiSetDebugLogging)"),
)


@dataclass(frozen=True)
class _Version:
    """How one FMI version spells what both say: the root's token, the interfaces' capability flags and a
    variable (FMI 3: one element named by its type; FMI 2: a ScalarVariable holding a typed element)."""

    number: str
    token: str  # the root's attribute for the instantiation token
    root_extra: str  # further attributes of the root
    state: str  # the capability flags' spelling of FMU state
    directional: str  # the interfaces' flag of directional derivatives
    cs_extra: str  # further attributes of CoSimulation
    has_time: bool  # a variable for the independent time
    types: dict[str, str]  # the table's type → the version's element


_VERSIONS = {
    3: _Version(
        number="3.0",
        token="instantiationToken",
        root_extra="",
        state="FMUState",
        directional="providesDirectionalDerivatives",
        cs_extra=' hasEventMode="false"',
        has_time=True,
        types={"Float64": "Float64", "Int32": "Int32"},
    ),
    2: _Version(
        number="2.0",
        token="guid",
        root_extra=' numberOfEventIndicators="0"',
        state="FMUstate",
        directional="providesDirectionalDerivative",
        cs_extra="",
        has_time=False,
        types={"Float64": "Real", "Int32": "Integer"},
    ),
}


def _description(version: _Version, table: Table, kinds, name, identifier, doc, token, tool, sources) -> str:
    variables = [v for v in table.variables if version.has_time or v.causality != "independent"]
    index = {v.vr: i + 1 for i, v in enumerate(variables)}  # FMI 2 refers to a variable by its place
    directional = "true" if table.directional else "false"
    common = (
        f'modelIdentifier={quoteattr(identifier)} canGetAndSet{version.state}="false" '
        f'canSerialize{version.state}="false" {version.directional}="{directional}"'
    )
    cs = f'{common} canHandleVariableCommunicationStepSize="true"{version.cs_extra}'
    out = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<fmiModelDescription fmiVersion="{version.number}" modelName={quoteattr(name)} '
        f"{version.token}={quoteattr(token)} description={quoteattr(doc)} generationTool={quoteattr(tool)} "
        f'variableNamingConvention="flat"{version.root_extra}>',
    ]
    for kind, element, attributes in (("me", "ModelExchange", common), ("cs", "CoSimulation", cs)):
        if kind not in kinds:
            continue
        if version.has_time:  # FMI 3: the sources are in buildDescription.xml
            extra = ' needsCompletedIntegratorStep="false"' if kind == "me" else ""
            out.append(f"  <{element} {attributes}{extra}/>")
        else:
            files = "".join(f"<File name={quoteattr(s)}/>" for s in sources)
            out += [f"  <{element} {attributes}>", f"    <SourceFiles>{files}</SourceFiles>", f"  </{element}>"]
    out.append("  <LogCategories>")
    out += [f"    <Category name={quoteattr(c)} description={quoteattr(d)}/>" for c, d in _CATEGORIES]
    out.append("  </LogCategories>")
    out.append('  <DefaultExperiment startTime="0"/>')
    out.append("  <ModelVariables>")
    for i, v in enumerate(variables):
        derivative = v.derivative if v.derivative is None or version.has_time else index[v.derivative]
        own, typed = _attributes(v, derivative)
        element = version.types[v.type]
        if version.has_time:
            out.append(f"    <{element} " + " ".join(own + typed) + "/>")
        else:
            out.append(f"    <!-- index {i + 1} -->")
            out.append("    <ScalarVariable " + " ".join(own) + ">")
            out.append(f"      <{element}" + "".join(" " + a for a in typed) + "/>")
            out.append("    </ScalarVariable>")
    out.append("  </ModelVariables>")
    out.append("  <ModelStructure>")
    out += _structure3(table) if version.has_time else _structure2(table, index)
    out.append("  </ModelStructure>")
    out.append("</fmiModelDescription>")
    return "\n".join(out) + "\n"


def _attributes(v: Variable, derivative: int | None) -> tuple[list[str], list[str]]:
    """A variable's attributes in the standard's order: its own, and its type's (FMI 2 writes them on two
    elements, FMI 3 on one). `derivative`: what names the state of a derivative in this version."""
    own = [f"name={quoteattr(v.name)}", f'valueReference="{v.vr}"']
    if v.description:
        own.append(f"description={quoteattr(v.description)}")
    own += [f'causality="{v.causality}"', f'variability="{v.variability}"']
    if v.initial and v.causality not in ("independent", "input"):
        own.append(f'initial="{v.initial}"')
    typed = []
    for attribute, value in (("derivative", derivative), ("start", v.start), ("min", v.low), ("max", v.high)):
        if value is not None:
            typed.append(f'{attribute}="{value if attribute == "derivative" else _number(value)}"')
    return own, typed


def _structure3(table: Table) -> list[str]:
    s = table.structure
    out = [f'    <Output valueReference="{vr}" dependencies="{_list(deps)}"/>' for vr, deps in s.outputs]
    out += [
        f'    <ContinuousStateDerivative valueReference="{vr}" dependencies="{_list(deps)}"/>'
        for vr, deps in s.derivatives
    ]
    out += [f'    <InitialUnknown valueReference="{vr}"/>' for vr in s.initial_unknowns]
    return out


def _structure2(table: Table, index: dict[int, int]) -> list[str]:
    s = table.structure
    out = []
    for title, entries in (("Outputs", s.outputs), ("Derivatives", s.derivatives)):
        out.append(f"    <{title}>")
        for vr, deps in sorted(entries, key=lambda e: index[e[0]]):
            out.append(f'      <Unknown index="{index[vr]}" dependencies="{_list(index[d] for d in deps)}"/>')
        out.append(f"    </{title}>")
    out.append("    <InitialUnknowns>")
    out += [f'      <Unknown index="{i}"/>' for i in sorted(index[vr] for vr in s.initial_unknowns)]
    out.append("    </InitialUnknowns>")
    return out


def _list(values) -> str:
    return " ".join(str(v) for v in values)
