"""propagate's progress bar: on a terminal for long batches (or when asked), never in a pipe or in
captured output; the chunked run it needs gives the same numbers as one call."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from dcml.simulation import SimulationError, native, propagate
from dcml.simulation import batch as B

from .models import BART, model

HAS_CC = native.unavailable() is None
ENGINES = ["numpy", pytest.param("native", marks=pytest.mark.skipif(not HAS_CC, reason="no working C compiler"))]
SERVER = Path(__file__).resolve().parents[2] / "server"


def _batch(n: int = 30):
    rng = np.random.default_rng(3)
    X = np.zeros((n, 9))
    X[:, 3:9] = rng.normal(size=(n, 6))
    X[:, 3] += 1.0
    return X, rng.uniform(-10, 10, size=(n, 4))


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("per_step", [False, True])
def test_the_chunked_run_gives_the_same_numbers(engine, per_step, capsys):
    X0, U = _batch()
    if per_step:
        U = np.repeat(U[:, None, :], 250, axis=1) * np.linspace(0.5, 1.5, 250)[None, :, None]
    m = model(BART)
    whole = propagate(m, X0, U, 0.01, 250, engine=engine, trajectory=True, progress=False)
    chunked = propagate(m, X0, U, 0.01, 250, engine=engine, trajectory=True, progress=True)  # 100 chunks
    np.testing.assert_array_equal(chunked, whole)
    last = propagate(m, X0, U, 0.01, 250, engine=engine, progress=True)
    np.testing.assert_array_equal(last, whole[:, -1])
    err = capsys.readouterr().err
    assert "propagate 30 states" in err and "step" in err  # forced: the bar went to (captured) stderr


def test_nothing_is_printed_without_a_terminal_or_when_turned_off(capsys, monkeypatch):
    monkeypatch.setattr(B, "LONG_RUN", 1)  # every batch counts as long
    X0, U = _batch(4)
    propagate(model(BART), X0, U, 0.01, 20)  # auto: stderr is pytest's capture, not a terminal
    propagate(model(BART), X0, U, 0.01, 20, progress=False)
    assert capsys.readouterr().err == ""


def test_a_bad_progress_value_is_refused():
    with pytest.raises(SimulationError, match="progress='yes'"):
        propagate(model(BART), *_batch(2), 0.01, 2, progress="yes")


SCRIPT = textwrap.dedent(
    """
    import sys
    import numpy as np
    import dcml
    from dcml.simulation import batch, propagate
    batch.LONG_RUN, batch.PROGRESS_AFTER = 1, 0.0  # long enough, shown at once
    (m,) = dcml.loads(sys.stdin.read()).models
    X = np.zeros((20, 9)); X[:, 3] = 1.0
    out = propagate(m, X, np.ones((20, 4)), 0.01, 300, engine="numpy")
    print("done", out.shape)
    """
)


def _run_with_stderr(stderr, stdin_text: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": f"{SERVER}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    return subprocess.run(
        [sys.executable, "-c", SCRIPT], input=stdin_text, stdout=subprocess.PIPE, stderr=stderr, text=True,
        env=env, timeout=120, check=False,
    )  # fmt: skip


def test_a_terminal_shows_the_bar():
    import fcntl
    import struct
    import termios

    master, slave = os.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))  # a new pty is 0 columns wide
    try:
        done = _run_with_stderr(slave, BART)
        os.close(slave)
        slave = -1
        shown = b""
        while True:
            try:
                chunk = os.read(master, 65536)
            except OSError:  # the other end closed
                break
            if not chunk:
                break
            shown += chunk
    finally:
        if slave >= 0:
            os.close(slave)
        os.close(master)
    assert done.returncode == 0 and "done (20, 9)" in done.stdout
    text = shown.decode("utf-8", "replace")
    assert "propagate 20 states (numpy)" in text and "/300" in text


def test_a_pipe_shows_nothing():
    done = _run_with_stderr(subprocess.PIPE, BART)
    assert done.returncode == 0 and "done (20, 9)" in done.stdout
    assert done.stderr == ""
