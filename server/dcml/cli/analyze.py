"""`dcml analyze FILE [--model NAME] [--at NAME=VAL…] [--depth K] [--deadline S] [--format text|json]`:
what kind of control system each model is (`dcml.analysis`): control-affine or not, drift, the
Lie-bracket ranks depth by depth, the verdict and the velocity constraints; with `--at`, the
linearization A, B at that point and its Kalman rank.

Exit status: 0 analysed (a partial answer, stopped by the deadline, included: it says so), 1 the
document has errors or a model cannot be lowered, 2 usage or I/O error, a wrong `--at`, or SymPy
missing. Never a traceback.
"""

from __future__ import annotations

import argparse
import io
import json
import math

from ..extras import missing_extra
from ..jobs.analyze import analyze, describe
from ..language import Analyzer, Model, values
from . import assignments
from .input_files import UsageError, read
from .report import FileReport, write
from .streams import require_stdout, say, write_out

#: What a core-only install says instead of a ModuleNotFoundError.
MISSING_EXTRA = missing_extra("control analysis", "analysis")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("path", metavar="FILE", help="a .dcml file, or - for stdin")
    parser.add_argument("--model", "-m", help="only this model")
    parser.add_argument(
        "--at",
        nargs="+",
        action="extend",
        metavar="NAME=VAL",
        help="linearize at this point: configurations and actions (0 when not given) and parameters "
        "(their defaults when not given); prints A, B and the Kalman rank",
    )
    parser.add_argument(
        "--depth", type=_depth, metavar="K", help="deepest Lie brackets to take (default: until decided)"
    )
    parser.add_argument(
        "--deadline", type=_seconds, default=None, metavar="S", help="stop the analysis after S seconds (default: 5)"
    )
    parser.add_argument("--format", choices=("text", "json"), default="text", help="output format (default: text)")


def _depth(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"`{text}` is not a depth: give a whole number ≥ 0, e.g. --depth 3")
    return value


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not value > 0 or math.isinf(value):
        raise argparse.ArgumentTypeError(f"`{text}` is not a number of seconds: give one above 0, e.g. --deadline 10")
    return value


def run(args: argparse.Namespace) -> int:
    try:
        from ..analysis import DEFAULT_DEADLINE, AnalysisError
        from ..symbolic import SymbolicError
    except ImportError:
        say(f"dcml analyze: error: {MISSING_EXTRA}")
        return 2
    try:
        require_stdout()
        point = assignments.numbers(args.at, "--at", "theta=0.5") if args.at else None
        source = read(args.path)
    except UsageError as e:
        say(f"dcml analyze: error: {e}")
        return 2
    document = Analyzer().analyze_bytes(source.data)
    if any(d.is_error for d in document.diagnostics):
        text = io.StringIO()
        write([FileReport(source.path, document.diagnostics)], "text", text)
        say(text.getvalue().rstrip("\n"))
        return 1
    models = [m for m in document.models if args.model in (None, m.name)]
    if not models:
        names = ", ".join(m.name for m in document.models) or "none"
        say(f"dcml analyze: error: no model `{args.model}` in {source.path}; it has: {names}")
        return 2
    if point is not None and len(models) > 1:
        names = ", ".join(m.name for m in models)
        say(f"dcml analyze: error: --at needs one model, and {source.path} has {names}: add --model NAME")
        return 2
    if point is not None:
        problem = _refused_point(models[0], point)
        if problem is not None:
            say(f"dcml analyze: error: {problem}")
            return 2
    deadline = DEFAULT_DEADLINE if args.deadline is None else args.deadline
    results = []
    for model in models:
        try:
            analysis, linear = analyze(model, depth=args.depth, deadline=deadline, at=point)
        except SymbolicError as e:
            span = model.absolute(e.span) if getattr(e, "span", None) is not None else None  # spans are per model
            where = f"{source.path}:{span.line + 1}:{span.column + 1}" if span else source.path
            say(f"{where}: error: model `{model.name}` cannot be analysed: {e}")
            return 1
        except AnalysisError as e:
            say(f"dcml analyze: error: {source.path}: {e}")
            return 2
        results.append((model, analysis, linear))
    if args.format == "json":
        data = []
        for _, analysis, linear in results:
            entry = analysis.to_json()
            if linear is not None:
                entry["linearization"] = linear.to_json()
            data.append(entry)
        write_out(json.dumps({"models": data}, indent=2, ensure_ascii=False) + "\n")
    else:
        write_out("\n\n".join(describe(m, a, lin) for m, a, lin in results) + "\n")
    return 0


def _refused_point(model: Model, point: dict[str, float]) -> str | None:
    """Why `--at` names a point the model refuses (the core's rule, `dcml.language.values`), in the
    option's words; None when it is a point of the model."""
    try:
        values.point(model, point)
    except values.ValuesError as e:
        if e.name in point:
            return f"--at {e.name}={values.show(point[e.name])}: {e}"
        fix = f"give it: --at {e.name}=VAL" if e.reason == "missing" else e.fix
        return f"--at: {e.problem}; {fix}"
    return None
