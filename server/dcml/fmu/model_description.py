"""The FMU's XML: `modelDescription.xml` for FMI 3.0 or 2.0 from the variable table (`variables`), and
FMI 3's `sources/buildDescription.xml`. Units are left out: a DCML model declares none."""

from __future__ import annotations

import re
from collections.abc import Sequence
from xml.sax import saxutils

from .variables import Table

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
    return (_fmi3 if fmi == 3 else _fmi2)(table, kinds, name, identifier, doc, token, tool, sources)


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


def _fmi3(table: Table, kinds, name, identifier, doc, token, tool, sources) -> str:
    directional = "true" if table.directional else "false"
    common = (
        f'modelIdentifier={quoteattr(identifier)} canGetAndSetFMUState="false" canSerializeFMUState="false" '
        f'providesDirectionalDerivatives="{directional}"'
    )
    out = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<fmiModelDescription fmiVersion="3.0" modelName={quoteattr(name)} instantiationToken={quoteattr(token)} '
        f'description={quoteattr(doc)} generationTool={quoteattr(tool)} variableNamingConvention="flat">',
    ]
    if "me" in kinds:
        out.append(f'  <ModelExchange {common} needsCompletedIntegratorStep="false"/>')
    if "cs" in kinds:
        out.append(f'  <CoSimulation {common} canHandleVariableCommunicationStepSize="true" hasEventMode="false"/>')
    out.append("  <LogCategories>")
    out += [f"    <Category name={quoteattr(c)} description={quoteattr(d)}/>" for c, d in _CATEGORIES]
    out.append("  </LogCategories>")
    out.append('  <DefaultExperiment startTime="0"/>')
    out.append("  <ModelVariables>")
    for v in table.variables:
        attrs = [
            f"name={quoteattr(v.name)}",
            f'valueReference="{v.vr}"',
            f"description={quoteattr(v.description)}" if v.description else "",
            f'causality="{v.causality}"',
            f'variability="{v.variability}"',
        ]
        if v.initial and v.causality not in ("independent", "input"):
            attrs.append(f'initial="{v.initial}"')
        if v.derivative is not None:
            attrs.append(f'derivative="{v.derivative}"')
        if v.start is not None:
            attrs.append(f'start="{_number(v.start)}"')
        if v.low is not None:
            attrs.append(f'min="{_number(v.low)}"')
        if v.high is not None:
            attrs.append(f'max="{_number(v.high)}"')
        out.append(f"    <{v.type} " + " ".join(a for a in attrs if a) + "/>")
    out.append("  </ModelVariables>")
    out.append("  <ModelStructure>")
    s = table.structure
    out += [f'    <Output valueReference="{vr}" dependencies="{_list(deps)}"/>' for vr, deps in s.outputs]
    out += [
        f'    <ContinuousStateDerivative valueReference="{vr}" dependencies="{_list(deps)}"/>'
        for vr, deps in s.derivatives
    ]
    out += [f'    <InitialUnknown valueReference="{vr}"/>' for vr in s.initial_unknowns]
    out.append("  </ModelStructure>")
    out.append("</fmiModelDescription>")
    return "\n".join(out) + "\n"


def _fmi2(table: Table, kinds, name, identifier, doc, token, tool, sources) -> str:
    variables = [v for v in table.variables if v.causality != "independent"]  # FMI 2 has no time variable
    index = {v.vr: i + 1 for i, v in enumerate(variables)}
    directional = "true" if table.directional else "false"
    files = "".join(f"<File name={quoteattr(s)}/>" for s in sources)
    common = (
        f'modelIdentifier={quoteattr(identifier)} canGetAndSetFMUstate="false" canSerializeFMUstate="false" '
        f'providesDirectionalDerivative="{directional}"'
    )
    out = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<fmiModelDescription fmiVersion="2.0" modelName={quoteattr(name)} guid={quoteattr(token)} '
        f'description={quoteattr(doc)} generationTool={quoteattr(tool)} variableNamingConvention="flat" '
        'numberOfEventIndicators="0">',
    ]
    if "me" in kinds:
        out.append(f"  <ModelExchange {common}>")
        out.append(f"    <SourceFiles>{files}</SourceFiles>")
        out.append("  </ModelExchange>")
    if "cs" in kinds:
        out.append(f'  <CoSimulation {common} canHandleVariableCommunicationStepSize="true">')
        out.append(f"    <SourceFiles>{files}</SourceFiles>")
        out.append("  </CoSimulation>")
    out.append("  <LogCategories>")
    out += [f"    <Category name={quoteattr(c)} description={quoteattr(d)}/>" for c, d in _CATEGORIES]
    out.append("  </LogCategories>")
    out.append('  <DefaultExperiment startTime="0"/>')
    out.append("  <ModelVariables>")
    for i, v in enumerate(variables):
        attrs = [
            f"name={quoteattr(v.name)}",
            f'valueReference="{v.vr}"',
            f"description={quoteattr(v.description)}" if v.description else "",
            f'causality="{v.causality}"',
            f'variability="{v.variability}"',
        ]
        if v.initial and v.causality != "input":
            attrs.append(f'initial="{v.initial}"')
        inner = []
        if v.derivative is not None:
            inner.append(f'derivative="{index[v.derivative]}"')
        if v.start is not None:
            inner.append(f'start="{_number(v.start)}"')
        if v.low is not None:
            inner.append(f'min="{_number(v.low)}"')
        if v.high is not None:
            inner.append(f'max="{_number(v.high)}"')
        kind = "Real" if v.type == "Float64" else "Integer"
        out.append(f"    <!-- index {i + 1} -->")
        out.append("    <ScalarVariable " + " ".join(a for a in attrs if a) + ">")
        out.append(f"      <{kind}" + "".join(" " + a for a in inner) + "/>")
        out.append("    </ScalarVariable>")
    out.append("  </ModelVariables>")
    out.append("  <ModelStructure>")
    s = table.structure

    def unknowns(title: str, entries) -> None:
        out.append(f"    <{title}>")
        for vr, deps in sorted(entries, key=lambda e: index[e[0]]):
            out.append(f'      <Unknown index="{index[vr]}" dependencies="{_list(index[d] for d in deps)}"/>')
        out.append(f"    </{title}>")

    unknowns("Outputs", s.outputs)
    unknowns("Derivatives", s.derivatives)
    out.append("    <InitialUnknowns>")
    out += [f'      <Unknown index="{i}"/>' for i in sorted(index[vr] for vr in s.initial_unknowns)]
    out.append("    </InitialUnknowns>")
    out.append("  </ModelStructure>")
    out.append("</fmiModelDescription>")
    return "\n".join(out) + "\n"


def _list(values) -> str:
    return " ".join(str(v) for v in values)
