"""`dcml generate --target c|cpp|python --with tracking --scenario S.toml`: the scenario's tracking law
as fixed-size tables and one function, compiled (gcc and g++ with -Werror -pedantic) and run against
the law's Python (`TrackingLaw.actions` at the step `law_table.step_at` gives) to 1e-12, at times
before, inside and past the reference and states whose headings cross ±π."""

from __future__ import annotations

import importlib.util
import math
import shutil
import subprocess

import numpy as np
import pytest
from dcml import codegen
from dcml.control import law_export
from dcml.jobs import track as job

from .helpers import EXAMPLES, dcml_cli, scenario
from .test_track_scenario import CIRCLE

TIMES = (-1.0, 0.0, 0.05, 0.1, 3.7, 9.99999999999, 15.95, 16.0, 19.9, 20.0, 25.0, 1e300)
C_MAIN = """
#include <stdio.h>
#include "differential_drive_tracking.h"
int main(void) {
    double t, x[3], u[2];
    while (scanf("%lf %lf %lf %lf", &t, &x[0], &x[1], &x[2]) == 4) {
        DifferentialDrive_track(t, x, u);
        printf("%ld %.17g %.17g\\n", DifferentialDrive_track_step_at(t), u[0], u[1]);
    }
    return 0;
}
"""
CPP_MAIN = """
#include <cstdio>
#include <vector>
#include "differential_drive_tracking.hpp"
int main() {
    using Law = dcml_tracking::DifferentialDrive;
    double t;
    std::vector<double> x(3);
    while (std::scanf("%lf %lf %lf %lf", &t, &x[0], &x[1], &x[2]) == 4) {
        const auto u = Law::track(t, x);
        std::printf("%ld %.17g %.17g\\n", Law::step_at(t), u[0], u[1]);
    }
    return 0;
}
"""


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    """The law of the circle scenario (tracked from an offset, to t = 20 s), generated for every target
    with tracking, and the same law made in this process, with the states to evaluate it at."""
    folder = tmp_path_factory.mktemp("tracking")
    path = scenario(folder, CIRCLE)
    for target in ("c", "cpp", "python"):
        done = dcml_cli("generate", str(EXAMPLES / "differential-drive.dcml"), "--target", target, "--with",
                        "tracking", "--scenario", str(path), "-o", str(folder / target))  # fmt: skip
        assert done.returncode == 0, done.stderr
    law = job.track_scenario(path).law
    rng = np.random.default_rng(7)
    points = []
    for t in TIMES:
        k = min(max(0, math.floor(t / law.dt + 1e-9)) if t < 1e10 else law.steps, law.steps)
        for _ in range(4):
            x = law.reference_state(k) + rng.normal(scale=[0.2, 0.2, 2.5])
            points.append((t, x))
    points.append((3.0, law.reference_state(30) + np.array([0.0, 0.0, 2 * math.pi - 0.01])))  # across ±π
    expected = [(law_export.step_at(law.t0, law.dt, law.steps, t), law_export.actions_at(law, t, x)) for t, x in points]
    return folder, law, points, expected


def run(binary, points) -> list[tuple[int, np.ndarray]]:
    text = "".join(" ".join(repr(float(v)) for v in (t, *x)) + "\n" for t, x in points)
    done = subprocess.run([str(binary)], input=text, capture_output=True, text=True, timeout=60, check=True)
    rows = [line.split() for line in done.stdout.splitlines()]
    return [(int(r[0]), np.array([float(v) for v in r[1:]])) for r in rows]


def compare(found, expected) -> None:
    assert len(found) == len(expected)
    for (k, u), (k_expected, u_expected) in zip(found, expected, strict=True):
        assert k == k_expected
        assert np.abs(u - u_expected).max() <= 1e-12, (u, u_expected)


def need(tool: str):
    if shutil.which(tool) is None:
        pytest.skip(f"{tool} is not installed")


def test_the_c_law_gives_the_python_law(generated):
    need("gcc")
    folder, _, points, expected = generated
    (folder / "main.c").write_text(C_MAIN)
    binary = folder / "track-c"
    flags = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2"]
    sources = [str(folder / "main.c"), str(folder / "c" / "differential_drive_tracking.c")]
    subprocess.run(["gcc", *flags, "-I", str(folder / "c"), *sources, "-o", str(binary), "-lm"], check=True)
    compare(run(binary, points), expected)


def test_the_cpp_law_gives_the_python_law(generated):
    need("g++")
    folder, _, points, expected = generated
    (folder / "main.cpp").write_text(CPP_MAIN)
    binary = folder / "track-cpp"
    flags = ["-std=c++17", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2"]
    subprocess.run(["g++", *flags, "-I", str(folder / "cpp"), str(folder / "main.cpp"), "-o", str(binary)], check=True)
    compare(run(binary, points), expected)


def test_the_python_law_gives_the_law(generated):
    folder, law, points, expected = generated
    spec = importlib.util.spec_from_file_location("dd_tracking", folder / "python" / "differential_drive_tracking.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert tuple(law.x_ref.ravel()) == module.X_REF and tuple(law.gains.ravel()) == module.GAINS  # every digit
    assert module.N == law.steps == 200 and module.CONFIGS == ("x", "y", "theta")
    found = [(module.step_at(t), np.array(module.track(t, list(x)))) for t, x in points]
    compare(found, expected)


def test_tracking_needs_a_scenario_and_a_target_that_has_it(tmp_path):
    model = str(EXAMPLES / "differential-drive.dcml")
    alone = dcml_cli("generate", model, "--target", "c", "--with", "tracking", "-o", str(tmp_path))
    assert (
        alone.returncode == 2
        and "--with tracking writes the law of a scenario: give it with --scenario" in alone.stderr
    )
    java = dcml_cli("generate", model, "--target", "java", "--with", "tracking", "-o", str(tmp_path))
    assert java.returncode == 2 and "use --target python or --target c or --target cpp" in java.stderr
    other = dcml_cli("generate", str(EXAMPLES / "unicycle.dcml"), "--target", "c", "--with", "tracking",
                     "--scenario", str(scenario(tmp_path, CIRCLE)), "-o", str(tmp_path / "out"))  # fmt: skip
    assert other.returncode == 1 and "has no model `DifferentialDrive`, the model of the scenario's" in other.stderr
    assert not (tmp_path / "out").exists()
    with pytest.raises(ValueError, match="the tracking adapter needs the law"):
        codegen.generate(__import__("dcml").load(model), "c", adapters=("tracking",))
