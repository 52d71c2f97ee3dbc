"""Cold control analysis (target in bench/README.md): each run is a fresh Python process, so
nothing is cached (no lowering, no "analysed" stage, no lark tables in memory beyond the cache file
every command reads).

    python bench/bench_analysis.py            # 5 runs per row
    python bench/bench_analysis.py --runs 3

Rows: the paper's BART (`examples/listing4-bart.dcml`, 6 differential configurations, 4 actions:
rank 4 → 6 at depth 1, two constraints) and the largest example (`examples/extensions.dcml`,
SlopeRover: 23 equations; not control-affine, which is found after its f is lowered). Per row, the
median over the runs of: importing `dcml.analysis` (SymPy), checking the file, and
`analyze_control` (f lowered without its Jacobians, the split, brackets, ranks, constraints), and
the whole `dcml analyze FILE` command from process start to exit.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
ROWS = (("BART", EXAMPLES / "listing4-bart.dcml"), ("SlopeRover (largest)", EXAMPLES / "extensions.dcml"))
TARGET_BART = 2.0  # seconds, cold analysis

PROBE = """
import json, sys, time
t0 = time.perf_counter()
import dcml.analysis as analysis
t1 = time.perf_counter()
from dcml.language import Analyzer
model = Analyzer().analyze(open(sys.argv[1], encoding="utf-8").read()).models[0]
t2 = time.perf_counter()
result = analysis.analyze_control(model)
t3 = time.perf_counter()
print(json.dumps({"import": t1 - t0, "check": t2 - t1, "analysis": t3 - t2, "summary": result.summary}))
"""


def probe(path: Path) -> dict:
    out = subprocess.run([sys.executable, "-c", PROBE, str(path)], capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def command(path: Path) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "dcml.cli.main", "analyze", str(path)], capture_output=True, check=True)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    runs = parser.parse_args().runs
    print(f"cold control analysis, median of {runs} fresh processes (seconds)")
    print(f"{'model':24} {'import':>7} {'check':>7} {'analysis':>9} {'dcml analyze':>13}  summary")
    for name, path in ROWS:
        probes = [probe(path) for _ in range(runs)]
        whole = [command(path) for _ in range(runs)]
        med = {k: statistics.median(p[k] for p in probes) for k in ("import", "check", "analysis")}
        print(
            f"{name:24} {med['import']:7.2f} {med['check']:7.2f} {med['analysis']:9.2f} "
            f"{statistics.median(whole):13.2f}  {probes[0]['summary']}"
        )
        if name == "BART":
            verdict = "met" if med["analysis"] <= TARGET_BART else "NOT met"
            print(f"{'':24} BART analysis {med['analysis']:.2f} s vs target ≤ {TARGET_BART:g} s: {verdict}")


if __name__ == "__main__":
    main()
