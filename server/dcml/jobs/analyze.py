"""The analyze job: a model's control analysis (`dcml.analysis`) and, at a point, its linearization,
and the text report the command line and the editors' child both show."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from ..language import Model

if TYPE_CHECKING:
    from ..analysis import ControlAnalysis, Linearization


def analyze(
    model: Model,
    *,
    depth: int | None = None,
    deadline: float | None = None,
    at: dict[str, float] | None = None,
    progress: Callable[[str, int], None] | None = None,
) -> tuple[ControlAnalysis, Linearization | None]:
    """The control analysis (to `depth`, stopped at `deadline` seconds: the analysis layer's default
    when None) and, with `at`, the linearization there. SymbolicError when the model cannot be
    lowered, AnalysisError for a wrong point."""
    from ..analysis import DEFAULT_DEADLINE, analyze_control, linearize

    analysis = analyze_control(model, depth=depth, deadline=DEFAULT_DEADLINE if deadline is None else deadline)
    if at is None:
        return analysis, None
    if progress is not None:
        progress("linearizing", 70)
    return analysis, linearize(model, at)


def describe(model: Model, analysis: ControlAnalysis, linear: Linearization | None = None) -> str:
    """The text report of one model."""
    lines = [f"model {model.name}: {analysis.summary}"]
    lines.append(f"  {analysis.notes[0]}")
    if not analysis.affine:
        lines.append(f"  control-affine: no — {analysis.not_affine}")
    else:
        lines.append(f"  control-affine: yes, {'with drift f0' if analysis.drift else 'driftless'}")
        lines.append(f"  vector fields: {', '.join(analysis.fields) or 'none'}")
        lines.append("  rank by depth: " + ", ".join(f"{d}: {r}" for d, r in enumerate(analysis.ranks)))
        if analysis.raised_by:
            lines.append("  brackets that raised the rank:")
            lines += [f"    depth {d}: {b}" for d, b in analysis.raised_by]
    shown = analysis.properties if analysis.properties != (analysis.verdict,) else ()
    lines.append(f"  verdict: {analysis.verdict}" + (f" ({', '.join(shown)})" if shown else ""))
    if analysis.stopped:
        lines.append(f"  partial: {analysis.stopped}")
    if analysis.affine:
        lines.append("  velocity constraints:" + ("" if analysis.constraints else " none"))
        lines += [f"    {c}" for c in analysis.constraints]
    if analysis.notes[1:]:
        lines.append("  notes:")
        lines += [f"    {n}" for n in analysis.notes[1:]]
    if linear is not None:
        where = ", ".join(f"{k}={v:g}" for k, v in linear.at.items())
        lines.append(f"  linearization at {where} (over {', '.join(linear.states)}):")
        lines.append("    A = " + _matrix(linear.A, 8))
        lines.append("    B = " + _matrix(linear.B, 8))
        lines.append(f"    Kalman rank: {linear.kalman_rank} of {len(linear.states)}")
        if linear.note:
            lines.append(f"    {linear.note}")
    return "\n".join(lines)


def _matrix(rows: list[list[float]], indent: int) -> str:
    if not rows or not rows[0]:
        return "[]"
    return ("\n" + " " * indent).join("[" + ", ".join(f"{v:.6g}" for v in row) + "]" for row in rows)
