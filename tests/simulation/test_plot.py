"""The trajectory plot: PNG and SVG exist and are not empty, the PNG has the size asked for, the
names are checked, angles are unwrapped, and a file is replaced whole (or not at all)."""

from __future__ import annotations

import math
from pathlib import Path

import dcml
import numpy as np
import pytest
from dcml.cli.main import main
from dcml.simulation import Trajectory, simulate
from dcml.simulation import trajectory_plot as P

ROOT = Path(__file__).resolve().parents[2]
DRIVE = ROOT / "examples" / "differential-drive.dcml"
BART_SCENARIO = ROOT / "examples" / "bart-s-curve.toml"


def turning(k: int = 200) -> Trajectory:
    """A hand-built trajectory: a circle whose heading wraps at pi."""
    t = np.linspace(0, 10, k)
    angle = 0.9 * t
    wrapped = (angle + math.pi) % (2 * math.pi) - math.pi
    y = np.column_stack([np.sin(angle), 1 - np.cos(angle), wrapped])
    u = np.column_stack([np.ones(k), np.where(t < 5, 0.9, -0.9)])
    return Trajectory(t, y, u, ("x", "y", "theta"), ("v", "omega"))


@pytest.mark.parametrize("suffix", [".png", ".svg"])
def test_the_cli_writes_a_non_empty_plot(tmp_path, suffix, capsys):
    out = tmp_path / f"bart{suffix}"
    assert main(["simulate", "--scenario", str(BART_SCENARIO), "--plot", str(out)]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    data = out.read_bytes()
    assert len(data) > 10_000
    assert data.startswith(b"\x89PNG\r\n\x1a\n") if suffix == ".png" else b"<svg" in data[:2000]


def test_the_png_has_the_size_asked_for(tmp_path):
    """Opened with matplotlib's reader: width x height inches at dpi dots per inch."""
    import matplotlib.image

    out = tmp_path / "turn.png"
    P.plot_trajectory(turning(), out, size=(6, 4), dpi=50, angles=["theta"])
    pixels = matplotlib.image.imread(out)
    assert pixels.shape[:2] == (4 * 50, 6 * 50)
    assert pixels[..., :3].std() > 0.05  # something is drawn, not a blank page


def test_scenario_plot_options_reach_the_picture(tmp_path, capsys):
    scenario = tmp_path / "s.toml"
    text = BART_SCENARIO.read_text().replace('file = "bart.dcml"', f'file = "{BART_SCENARIO.parent / "bart.dcml"}"')
    scenario.write_text(text + "size = [5, 3]\ndpi = 40\n")
    out = tmp_path / "s.png"
    assert main(["simulate", "--scenario", str(scenario), "--plot", str(out)]) == 0, capsys.readouterr().err
    import matplotlib.image

    assert matplotlib.image.imread(out).shape[:2] == (3 * 40, 5 * 40)


def test_svg_is_the_same_for_the_same_trajectory(tmp_path):
    first, second = P.render(turning(), "svg"), P.render(turning(), "svg")
    assert first == second


def test_angles_are_unwrapped_on_their_panel():
    """The heading's line over time goes on past pi instead of jumping back (its plotted data)."""
    from matplotlib.figure import Figure

    captured = {}
    original = Figure.savefig

    def keep(self, *args, **kwargs):
        captured["figure"] = self
        return original(self, *args, **kwargs)

    Figure.savefig = keep
    try:
        P.render(turning(), "png", angles=["theta"], dpi=20)
    finally:
        Figure.savefig = original
    panels = {a.get_ylabel(): a for a in captured["figure"].axes}
    heading = panels["theta (unwrapped)"].lines[0].get_ydata()
    assert heading.max() == pytest.approx(9.0) and np.all(np.diff(heading) > 0)
    path = next(a for a in captured["figure"].axes if a.get_xlabel() == "x" and a.get_ylabel() == "y")
    assert [line.get_label() for line in path.lines][:3] == ["path", "start", "end"]


def test_a_name_that_is_not_a_configuration():
    with pytest.raises(P.PlotError, match=r"the plot's heading `psi` is not a configuration \(they are: x, y, theta\)"):
        P.render(turning(), "png", heading="psi")


def test_only_png_and_svg(tmp_path):
    with pytest.raises(P.PlotError, match=r"out\.jpg: a plot is written as \.png or \.svg, not \.jpg"):
        P.plot_trajectory(turning(), tmp_path / "out.jpg")
    assert list(tmp_path.iterdir()) == []


def test_a_failed_plot_leaves_the_old_file(tmp_path):
    out = tmp_path / "old.png"
    out.write_bytes(b"old picture")
    with pytest.raises(P.PlotError):
        P.plot_trajectory(turning(), out, x="nope")
    assert out.read_bytes() == b"old picture" and [p.name for p in tmp_path.iterdir()] == ["old.png"]


def test_trajectory_plot_delegates_here(tmp_path):
    model = dcml.load(DRIVE).model("DifferentialDrive")
    trajectory = simulate(model, {"x": 0, "y": 0, "theta": 0}, {"u_l": 4, "u_r": 6}, 2.0, outputs=0.1, engine="scipy")
    out = tmp_path / "drive.svg"
    trajectory.plot(out, angles=["theta"])
    assert out.stat().st_size > 10_000
