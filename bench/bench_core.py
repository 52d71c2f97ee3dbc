"""Benchmarks of the language core (targets and figures in bench/README.md), printed as ratios
against baselines run in the same process: the machines here are noisy, so absolute times are for the record only.

    python bench/bench_core.py            # all rows
    python bench/bench_core.py --quick    # fewer repetitions
"""

from __future__ import annotations

import argparse
import gc
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from corpus import bart, large_document
from dcml.language import Analyzer, analyze
from dcml.language.grammar import lark_parser


def timed(fn, repeat: int) -> list[float]:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return times


def p95(values: list[float]) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, round(0.95 * (len(ordered) - 1)))]


def row(name: str, value: str, target: str) -> None:
    print(f"| {name} | {value} | {target} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    reps = 3 if args.quick else 7

    bart_text = bart()
    big = large_document(10_000)
    tree_parser = lark_parser(tree=True)
    analyze(bart_text)  # build the parser once, as a long-running process would

    print(f"document: {big.count(chr(10))} lines, {big.count('BEGIN')} models, {len(big)} characters")
    print("| what | measured | target |")
    print("|---|---|---|")

    # 1. BART in-process
    bart_times = timed(lambda: analyze(bart_text), 50 if args.quick else 200)
    row("check of BART, in-process (median)", f"{statistics.median(bart_times) * 1e3:.2f} ms", "≤ 5 ms")

    # 2. cold check of 10,000 lines vs a plain lark parse to a Tree with positions, same run
    cold, plain = [], []
    for _ in range(reps):
        cold += timed(lambda: Analyzer().analyze(big), 1)
        plain += timed(lambda: tree_parser.parse(big, start="document"), 1)
    ratio = statistics.median(plain) / statistics.median(cold)
    row(
        "cold check of the 10,000-line document (median)",
        f"{statistics.median(cold):.3f} s; lark Tree parse {statistics.median(plain):.3f} s; **{ratio:.1f}× faster**",
        "≤ 1.0 s and ≥ 2.5×",
    )
    gc.collect()

    # 3. re-check after an edit inside one model
    analyzer = Analyzer()
    analyzer.analyze(big)
    at = big.index("k = tt_steer_offset", big.index(f"BEGIN Bart{(big.count('BEGIN') // 2) & ~1}"))
    end = big.index(";", at) + 1
    edits = []
    for n in range(60 if args.quick else 200):
        text = big[:at] + f"k = tt_steer_offset / tt_wheel_half_axis * {n % 7 + 1};" + big[end:]
        edits += timed(lambda text=text: analyzer.analyze(text), 1)
    row(
        "re-check after an edit inside one model",
        f"median {statistics.median(edits) * 1e3:.1f} ms, p95 {p95(edits) * 1e3:.1f} ms "
        f"({analyzer.reused} of {big.count('BEGIN')} models reused)",
        "≤ 20 ms p95",
    )

    # 4. dcml-check as a whole process, against a bare interpreter start in the same run
    seed = Path(__file__).resolve().parents[1] / "examples" / "listing4-bart.dcml"
    exe = [sys.executable, "-m", "dcml.cli.check", str(seed)]
    bare = [sys.executable, "-c", "pass"]
    # A user's interpreter writes and reuses bytecode; Python reads any non-empty value of
    # PYTHONDONTWRITEBYTECODE (even "0") as "don't", so the variable is removed, not set.
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    subprocess.run(exe, capture_output=True, env=env, check=True)  # warm the lark table cache and the bytecode
    whole, python = [], []
    for _ in range(reps * 3):
        whole += timed(lambda: subprocess.run(exe, capture_output=True, env=env, check=True), 1)
        python += timed(lambda: subprocess.run(bare, capture_output=True, env=env, check=True), 1)
    row(
        "`dcml-check` on BART, whole process (median)",
        f"{statistics.median(whole) * 1e3:.0f} ms (bare `python -c pass`: {statistics.median(python) * 1e3:.0f} ms)",
        "≤ 150 ms",
    )


if __name__ == "__main__":
    main()
