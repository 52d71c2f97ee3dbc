"""No output is written through a symbolic link or onto a file with other hard links (issue 20, A2):
the writer itself (`dcml.outputs`), `dcml simulate -o/--plot`, `dcml plan -o/--plot`, `dcml
generate`, and the Python API's `to_csv` and `plot`. A link a repository may hold (`out.csv ->
~/.bashrc`) is refused with one line naming it and the file it leads to is left as it was; devices,
named pipes and `/dev/stdout` are still written into."""

from __future__ import annotations

import importlib.util
import os
import stat
import subprocess
import sys
from pathlib import Path

import pytest
from dcml import codegen, outputs
from dcml_test_helpers import REPO, clean_env

DRIVE = REPO / "examples" / "differential-drive.dcml"
CIRCLE = ["--x0", "x=0", "y=0", "theta=0", "-u", "u_l=4", "u_r=6", "--t", "2", "--dt", "1"]
SECRET = b"the user's own file\n"
needs_sim = pytest.mark.skipif(
    any(importlib.util.find_spec(m) is None for m in ("numpy", "scipy", "matplotlib")), reason="the sim extra"
)
needs_ompl = pytest.mark.skipif(importlib.util.find_spec("ompl") is None, reason="OMPL's Python bindings")


def dcml(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(Path(sys.executable).parent / "dcml"), *args],
        capture_output=True, text=True, cwd=cwd, env=clean_env(), timeout=300,
    )  # fmt: skip


@pytest.fixture
def victim(tmp_path: Path) -> Path:
    """A file of the user's, outside the folder the outputs go to."""
    path = tmp_path / "home" / ".bashrc"
    path.parent.mkdir()
    path.write_bytes(SECRET)
    return path


def planted(folder: Path, name: str, victim: Path, how: str) -> Path:
    folder.mkdir(exist_ok=True)
    path = folder / name
    if how == "symlink":
        path.symlink_to(victim)
    elif how == "dangling":
        path.symlink_to(folder / "nothing-yet")
    else:
        os.link(victim, path)
    return path


# -- the writer -------------------------------------------------------------------------------------
@pytest.mark.parametrize("strict", [False, True])
@pytest.mark.parametrize("how", ["symlink", "dangling", "hardlink"])
def test_the_writer_refuses_links_and_names_the_file(tmp_path, victim, how, strict):
    path = planted(tmp_path / "out", "run.csv", victim, how)
    with pytest.raises(outputs.OutputRefused) as caught:
        outputs.write(path, b"t,x\n", strict=strict)
    assert str(caught.value).startswith(f"{path}: ")
    assert ("symbolic link" if how != "hardlink" else "2 hard links") in str(caught.value)
    assert victim.read_bytes() == SECRET and not (tmp_path / "out" / "nothing-yet").exists()
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["run.csv"]  # no temporary left


def test_the_writer_replaces_a_file_whole_and_keeps_its_mode(tmp_path):
    path = tmp_path / "run.csv"
    path.write_bytes(b"old\n")
    path.chmod(0o640)
    inode = path.stat().st_ino
    outputs.write(path, b"new\n", strict=True)
    assert path.read_bytes() == b"new\n" and stat.S_IMODE(path.stat().st_mode) == 0o640
    assert path.stat().st_ino != inode  # a new file renamed into place


def test_the_editor_s_rules_refuse_a_named_pipe_the_command_line_writes_into_it(tmp_path):
    pipe = tmp_path / "run.csv"
    os.mkfifo(pipe)
    with pytest.raises(outputs.OutputRefused, match="is a named pipe; the editor's commands write regular files only"):
        outputs.write(pipe, b"x\n", strict=True)
    with pytest.raises(OSError, match="No such device or address"):  # nobody reads it: at once, no wait
        outputs.write(pipe, b"x\n")
    assert stat.S_ISFIFO(os.lstat(pipe).st_mode)


def test_a_link_to_a_named_pipe_is_written_into_on_the_command_line_only(tmp_path):
    pipe = tmp_path / "pipe"
    os.mkfifo(pipe)
    (tmp_path / "link.csv").symlink_to(pipe)
    with pytest.raises(outputs.OutputRefused, match="symbolic link"):
        outputs.check(tmp_path / "link.csv", strict=True)
    st, into = outputs.check(tmp_path / "link.csv")
    assert into and stat.S_ISFIFO(st.st_mode)


# -- the command line ------------------------------------------------------------------------------
@needs_sim
@pytest.mark.parametrize("how", ["symlink", "hardlink"])
@pytest.mark.parametrize("option", ["-o", "--plot"])
def test_dcml_simulate_refuses_a_linked_output(tmp_path, victim, option, how):
    name = "run.csv" if option == "-o" else "run.svg"
    path = planted(tmp_path / "out", name, victim, how)
    done = dcml("simulate", str(DRIVE), *CIRCLE, option, f"out/{name}", cwd=tmp_path)
    assert done.returncode == 2, done.stdout + done.stderr
    assert done.stderr.startswith(f"dcml simulate: error: cannot write out/{name}: ") and "Traceback" not in done.stderr
    assert ("symbolic link" if how == "symlink" else "2 hard links") in done.stderr
    assert victim.read_bytes() == SECRET and os.lstat(path).st_nlink == (2 if how == "hardlink" else 1)


@needs_sim
def test_dcml_simulate_writes_through_dev_stderr_into_the_file_the_shell_opened(tmp_path):
    done = subprocess.run(
        f"{Path(sys.executable).parent / 'dcml'} simulate {DRIVE} {' '.join(CIRCLE)} -o /dev/stderr 2> run.csv",
        shell=True, cwd=tmp_path, capture_output=True, text=True, env=clean_env(), timeout=300,
    )  # fmt: skip
    assert done.returncode == 0, done.stdout
    assert (tmp_path / "run.csv").read_text("utf-8").startswith("t,x,y,theta,u_l,u_r\n")  # a system link: written


@needs_ompl
@pytest.mark.parametrize("option", ["-o", "--plot"])
def test_dcml_plan_refuses_a_linked_output(tmp_path, victim, option):
    scenario = tmp_path / "plan.toml"
    text = (REPO / "examples" / "differential-drive-plan.toml").read_text("utf-8")
    scenario.write_text(text.replace('"differential-drive.dcml"', f'"{DRIVE}"'), "utf-8")
    name = "plan.csv" if option == "-o" else "plan.png"
    planted(tmp_path / "out", name, victim, "symlink")
    done = dcml("plan", "--scenario", str(scenario), "--time", "0.5", option, f"out/{name}", cwd=tmp_path)
    assert done.returncode == 2, done.stdout + done.stderr
    assert f"cannot write out/{name}: is a symbolic link" in done.stderr and "Traceback" not in done.stderr
    assert victim.read_bytes() == SECRET


def test_dcml_generate_refuses_a_hard_linked_file_unless_forced(tmp_path):
    out = tmp_path / "gen"
    assert dcml("generate", str(DRIVE), "--target", "python", "-o", str(out), cwd=tmp_path).returncode == 0
    (generated,) = out.glob("*.py")
    other = tmp_path / "other-name.py"
    os.link(generated, other)
    before = other.read_bytes()
    done = dcml("generate", str(DRIVE), "--target", "python", "-o", str(out), cwd=tmp_path)
    assert done.returncode != 0 and f"{generated} has 2 hard links" in done.stderr, done.stderr
    assert other.read_bytes() == before
    done = dcml("generate", str(DRIVE), "--target", "python", "-o", str(out), "--force", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert other.read_bytes() == before


def test_codegen_write_refuses_a_hard_linked_file(tmp_path):
    files = codegen.generate(codegen_document(), "python")
    written = codegen.write(files, tmp_path / "gen")
    os.link(written[0], tmp_path / "elsewhere.py")
    with pytest.raises(codegen.WriteError, match="has 2 hard links"):
        codegen.write({name: text + "# changed\n" for name, text in files.items()}, tmp_path / "gen")


def codegen_document():
    import dcml

    return dcml.analyze(DRIVE.read_text("utf-8"))


# -- the Python API --------------------------------------------------------------------------------
@needs_sim
@pytest.mark.parametrize("what", ["to_csv", "plot"])
def test_the_api_writes_no_file_through_a_link(tmp_path, victim, what):
    import dcml
    from dcml.simulation import simulate

    model = dcml.analyze(DRIVE.read_text("utf-8")).models[0]
    trajectory = simulate(model, [0, 0, 0], {"u_l": 4, "u_r": 6}, 1.0, outputs=0.5)
    path = planted(tmp_path / "out", "run.csv" if what == "to_csv" else "run.png", victim, "symlink")
    with pytest.raises(outputs.OutputRefused, match="symbolic link"):
        getattr(trajectory, what)(path)
    assert victim.read_bytes() == SECRET
