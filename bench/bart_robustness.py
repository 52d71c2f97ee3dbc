"""The README's robustness figures and fan plot (docs/images/bart-robustness.png): the tracked BART
corridor plan (examples/bart-robust.toml: bart-track.toml's plan, law and offset start) over 1000
Monte Carlo runs of ±3 % wheel radius and 0.02 rad of start heading per unit, open loop against the
LQR's closed loop, judged by the plan's rules; then the same runs judged without the plan's chassis
constraint (which the plan rides to within 0.3 mm of both of its limits), to show what fails.

    python bench/bart_robustness.py                   # make robustness-figure
    python bench/bart_robustness.py --runs 200 --fan build/fan.png

The [uncertainty] table has no state noise per step: the 0.02 rad of heading is drawn at the start.
"""

from __future__ import annotations

import argparse
import copy
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "server"))

from dcml import scenario as scenarios  # noqa: E402
from dcml.jobs import track as job  # noqa: E402
from dcml.jobs.plan import load  # noqa: E402
from dcml.jobs.robustness import robustness_study  # noqa: E402

SCENARIO = ROOT / "examples" / "bart-robust.toml"
FAN = ROOT / "docs" / "images" / "bart-robustness.png"


def without_constraints(scenario: scenarios.Scenario) -> scenarios.Scenario:
    """The scenario with its [plan]'s constraints left out (the study's judge only: the law is made)."""
    document = copy.deepcopy(scenarios.parse(SCENARIO.read_text(encoding="utf-8"), str(SCENARIO)))
    document["plan"].pop("constraints", None)
    return scenarios.from_document(document, str(SCENARIO), SCENARIO.parent)


def row(name: str, summary: dict) -> str:
    cells = []
    for loop in ("open loop", "closed loop"):
        figures = summary["loops"][loop]
        error = figures["position_error"]
        causes = ", ".join(f"{n} {cause}" for cause, n in figures["failures"].items()) or "none"
        final, peak = (
            " / ".join(f"{1e3 * error[when][s]:.3g}" for s in ("mean", "p95", "worst")) for when in ("final", "peak")
        )
        cells.append(f"{100 * figures['success_share']:.1f} % (failures: {causes}); final {final} mm, peak {peak} mm")
    return f"| {name} | {' | '.join(cells)} |"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, help="Monte Carlo runs (default: the table's, 1000)")
    parser.add_argument("--fan", type=Path, default=FAN, help=f"the fan plot (default: {FAN.relative_to(ROOT)})")
    args = parser.parse_args()
    scenario, model = load(SCENARIO)
    began = time.perf_counter()
    tracked = job.track(scenario, model)
    made = time.perf_counter() - began
    judged = job.study(scenario, model, tracked, runs=args.runs)
    job.write(tracked, {"fan": args.fan}, robustness=judged)
    relaxed = robustness_study(without_constraints(scenario), tracked.law, model=model, runs=args.runs)
    print(f"plan and law made in {made:.2f} s; {judged.runs} runs a loop, {judged.engine} engine")
    print("| judged by | open loop: success, final / peak position error (mean / p95 / worst) | closed loop |")
    print("|---|---|---|")
    print(row("the plan's rules (corridor, obstacles, chassis length 0.45–0.55 m, goal)", judged.summary()))
    print(row("the same without the chassis-length constraint", relaxed.summary()))
    for study in (judged, relaxed):
        print(", ".join(f"{loop.name} {loop.seconds:.2f} s" for loop in study.loops))
    print(f"wrote {args.fan}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
