"""The native engine: agreement with SciPy, the compiler fallback, and the per-user library cache."""

from __future__ import annotations

import os
import stat
import time

import numpy as np
import pytest
from dcml.simulation import SimulationError, native, native_build, propagate, simulate

from .models import BART, BART_X0, DIFF_DRIVE, model

ACTIONS = {"left_f_s": 1.0, "right_f_s": 3.0, "left_r_s": 2.0, "right_r_s": "2 + sin(t)"}

pytestmark = pytest.mark.skipif(native.unavailable() is not None, reason="no working C compiler")


@pytest.mark.parametrize("rtol", [1e-6, 1e-10])
def test_native_and_scipy_rk45_agree_within_the_tolerance(rtol):
    """The C Dormand–Prince has SciPy RK45's step control: the same number of steps and of f
    evaluations, and the same states far inside the tolerance (the step sizes differ only by what
    rounding does to the error estimates)."""
    m = model(BART)
    a = simulate(m, BART_X0, ACTIONS, 10.0, engine="native", rtol=rtol, atol=rtol * 1e-2)
    b = simulate(m, BART_X0, ACTIONS, 10.0, engine="scipy", rtol=rtol, atol=rtol * 1e-2)
    assert (a.engine, b.engine) == ("native", "scipy")
    assert a.steps == b.steps and a.nfev == b.nfev and a.t[-1] == b.t[-1] == 10.0
    scale = np.abs(b.y[-1]).max()
    assert np.abs(a.y[-1] - b.y[-1]).max() < 0.1 * rtol * scale
    times = np.linspace(0, 10, 41)
    a = simulate(m, BART_X0, ACTIONS, 10.0, engine="native", rtol=rtol, atol=rtol * 1e-2, outputs=times)
    b = simulate(m, BART_X0, ACTIONS, 10.0, engine="scipy", rtol=rtol, atol=rtol * 1e-2, outputs=times)
    assert a.t.tolist() == b.t.tolist() == times.tolist()
    np.testing.assert_allclose(a.y, b.y, rtol=0, atol=0.1 * rtol * scale)


def test_auto_takes_native_and_says_so():
    tr = simulate(model(DIFF_DRIVE), [0, 0, 0], {"u_l": 1, "u_r": 2}, 1.0)
    assert tr.engine == "native" and "native" in tr.engine_note


@pytest.fixture
def no_cached_handles(monkeypatch):
    monkeypatch.setattr(native_build, "_LOADED", {})
    monkeypatch.setattr(native_build, "_PROBES", {})


@pytest.mark.parametrize("how", ["no cc on PATH", "CC=/nonexistent"])
def test_without_a_compiler_auto_falls_back_and_native_says_why(monkeypatch, tmp_path, no_cached_handles, how):
    if how == "no cc on PATH":
        monkeypatch.delenv("CC", raising=False)
        monkeypatch.setenv("PATH", str(tmp_path))
    else:
        monkeypatch.setenv("CC", "/nonexistent")
    m = model(DIFF_DRIVE)
    assert "no C compiler" in native.unavailable()
    tr = simulate(m, [0, 0, 0], {"u_l": 1, "u_r": 2}, 1.0)
    assert tr.engine == "scipy" and "native engine unavailable (no C compiler" in tr.engine_note
    rk4 = simulate(m, [0, 0, 0], {"u_l": 1, "u_r": 2}, 1.0, method="RK4", outputs=0.1)
    assert rk4.engine == "numpy"
    with pytest.raises(SimulationError, match="native engine is unavailable: no C compiler"):
        simulate(m, [0, 0, 0], {"u_l": 1, "u_r": 2}, 1.0, engine="native")
    X = propagate(m, np.zeros((3, 3)), np.ones((3, 2)), 0.1, 5)  # auto: the NumPy path
    assert X.shape == (3, 3)
    with pytest.raises(SimulationError, match="unavailable"):
        propagate(m, np.zeros((3, 3)), np.ones((3, 2)), 0.1, 5, engine="native")


def test_a_compiler_that_fails_is_a_fallback_too(monkeypatch, tmp_path, no_cached_handles):
    broken = tmp_path / "broken-cc"
    broken.write_text("#!/bin/sh\necho 'error: this compiler is broken' >&2\nexit 1\n")
    broken.chmod(0o755)
    monkeypatch.setenv("CC", str(broken))
    tr = simulate(model(DIFF_DRIVE), [0, 0, 0], {"u_l": 1, "u_r": 2}, 1.0)
    assert tr.engine == "scipy" and "this compiler is broken" in tr.engine_note


def _cache(monkeypatch, tmp_path):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    return tmp_path / "dcml" / "native"


def test_libraries_are_cached_privately_and_built_once(monkeypatch, tmp_path, no_cached_handles):
    folder = _cache(monkeypatch, tmp_path)
    m = model(DIFF_DRIVE)
    simulate(m, [0, 0, 0], {"u_l": 1, "u_r": 2}, 1.0, engine="native")
    (library,) = folder.glob("dcml-*.so")
    assert stat.S_IMODE(os.stat(folder).st_mode) == 0o700
    assert not os.stat(library).st_mode & (stat.S_IWGRP | stat.S_IWOTH)
    assert [p.name for p in folder.iterdir()] == [library.name]  # no temporary left behind
    built = os.stat(library).st_ino  # a build renames a new file into place
    monkeypatch.setattr(native_build, "_LOADED", {})  # a new process: the cached file is loaded, not rebuilt
    simulate(m, [0, 0, 0], {"u_l": 1, "u_r": 2}, 1.0, engine="native")
    assert os.stat(library).st_ino == built
    # another law of the actions is another library; the model's own stays
    simulate(m, [0, 0, 0], {"u_l": 1, "u_r": "2 * t"}, 1.0, engine="native")
    assert len(list(folder.glob("dcml-*.so"))) == 2


def test_a_library_others_could_have_written_is_never_loaded(monkeypatch, tmp_path, no_cached_handles):
    folder = _cache(monkeypatch, tmp_path)
    m = model(DIFF_DRIVE)
    simulate(m, [0, 0, 0], {"u_l": 1, "u_r": 2}, 1.0, engine="native")
    (library,) = folder.glob("dcml-*.so")
    planted = tmp_path / "planted"
    planted.write_bytes(b"not a library")  # what another user could have put there
    planted.chmod(0o666)
    os.replace(planted, library)  # a new file: the loaded library's pages stay as they were
    monkeypatch.setattr(native_build, "_LOADED", {})
    tr = simulate(m, [0, 0, 0], {"u_l": 1, "u_r": 2}, 1.0, engine="native")
    assert tr.engine == "native"
    assert library.read_bytes()[:4] == b"\x7fELF"  # rebuilt in place, private again
    assert not os.stat(library).st_mode & (stat.S_IWGRP | stat.S_IWOTH)


def test_a_shared_cache_folder_is_not_used(monkeypatch, tmp_path, no_cached_handles):
    folder = _cache(monkeypatch, tmp_path)
    folder.mkdir(parents=True)
    folder.chmod(0o777)
    tr = simulate(model(DIFF_DRIVE), [0, 0, 0], {"u_l": 1, "u_r": 2}, 1.0, engine="native")
    assert tr.engine == "native"
    assert list(folder.iterdir()) == []  # built for this process elsewhere, nothing written here
    link = tmp_path / "elsewhere"
    folder.chmod(0o700)
    folder.rmdir()
    link.mkdir(mode=0o700)
    folder.symlink_to(link)
    monkeypatch.setattr(native_build, "_LOADED", {})
    simulate(model(DIFF_DRIVE), [0, 0, 0], {"u_l": 1, "u_r": 2}, 1.0, engine="native")
    assert list(link.iterdir()) == []  # a symbolic link is not followed


def test_the_cache_keeps_the_most_recently_used_libraries(monkeypatch, tmp_path, no_cached_handles):
    folder = _cache(monkeypatch, tmp_path)
    monkeypatch.setattr(native_build, "KEEP_LIBRARIES", 2)
    m = model(DIFF_DRIVE)
    laws = ["1 + t", "1 + 2 * t", "1 + 3 * t"]  # another law, another library

    def run(law: str) -> None:
        simulate(m, [0, 0, 0], {"u_l": 1, "u_r": law}, 0.1, engine="native")

    run(laws[0])
    (first,) = folder.glob("dcml-*.so")
    run(laws[1])
    os.utime(first, ns=(1, 1))  # long unused
    monkeypatch.setattr(native_build, "_LOADED", {})
    run(laws[0])  # loaded from the cache: now the most recently used
    assert first.exists() and os.stat(first).st_mtime_ns > 1
    run(laws[2])  # a third library: the least recently used one (the second law's) goes
    kept = set(folder.glob("dcml-*.so"))
    assert len(kept) == 2 and first in kept
    assert [p.name for p in folder.iterdir() if not p.name.startswith("dcml-")] == []
    monkeypatch.setattr(native_build, "_LOADED", {})
    run(laws[1])  # the removed one is built again when it is wanted
    assert len(list(folder.glob("dcml-*.so"))) == 2


def test_pruning_touches_only_this_users_libraries(tmp_path):
    for name in ("dcml-a.so", "dcml-b.so", "dcml-c.so", "notes.txt"):
        (tmp_path / name).write_bytes(b"x")
    os.utime(tmp_path / "dcml-a.so", ns=(1, 1))
    (tmp_path / "dcml-link.so").symlink_to(tmp_path / "notes.txt")
    os.utime(tmp_path / "dcml-b.so", ns=(2, 2))
    removed = native_build.prune(tmp_path, keep=tmp_path / "dcml-a.so", limit=2)  # a is kept although the oldest
    assert [p.name for p in removed] == ["dcml-b.so"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dcml-a.so", "dcml-c.so", "dcml-link.so", "notes.txt"]


def test_a_library_built_for_one_process_leaves_no_folder_behind(monkeypatch, tmp_path, no_cached_handles):
    folder = _cache(monkeypatch, tmp_path)
    folder.mkdir(parents=True)
    folder.chmod(0o777)  # shared: not used
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    monkeypatch.setattr(native_build.tempfile, "tempdir", str(scratch))
    tr = simulate(model(DIFF_DRIVE), [0, 0, 0], {"u_l": 1, "u_r": "3 - t"}, 1.0, engine="native")
    assert tr.engine == "native" and list(scratch.iterdir()) == []


# -- every folder above the cache, and what killed builds leave (issue 20, A3) -------------------------
OTHER_UID = 12345


def _loaded_from(m, law: str) -> str:
    """Where the library of this law of the actions came from: the cache's file, or a build for this process."""
    simulate(m, [0, 0, 0], {"u_l": 1, "u_r": law}, 0.1, engine="native")
    (lib,) = native_build._LOADED.values()
    return lib.path


@pytest.mark.parametrize(
    ("mode", "owner", "used"),
    [(0o755, None, True), (0o1777, None, True), (0o777, None, False), (0o775, None, False), (0o755, OTHER_UID, False)],
    ids=["private", "sticky", "world-writable", "group-writable", "another-user-s"],
)
def test_the_cache_is_used_only_below_folders_nobody_else_can_change(
    monkeypatch, tmp_path, no_cached_handles, mode, owner, used
):
    """Another user who may write a folder above the cache (without the sticky bit) can rename the
    cache away and put a folder of their own, with their library, in its place."""
    above = tmp_path / "above"
    above.mkdir()
    folder = _cache(monkeypatch, above / "xdg")
    m = model(DIFF_DRIVE)
    cached = _loaded_from(m, "1 + t")
    assert cached.startswith(str(folder))  # the control: a trusted chain is used
    os.chmod(above, mode)
    if owner is not None:
        os.chown(above, owner, owner)
    try:
        monkeypatch.setattr(native_build, "_LOADED", {})
        path = _loaded_from(m, "1 + t")
    finally:
        os.chmod(above, 0o755)
        os.chown(above, os.getuid(), os.getgid())
    assert (path == cached) is used, path


@pytest.mark.parametrize("target_mode", [0o755, 0o777], ids=["private-target", "world-writable-target"])
def test_a_link_above_the_cache_is_checked_where_it_leads(monkeypatch, tmp_path, no_cached_handles, target_mode):
    real = tmp_path / "real"
    real.mkdir()
    (tmp_path / "link").symlink_to(real, target_is_directory=True)
    folder = _cache(monkeypatch, tmp_path / "link" / "xdg")
    m = model(DIFF_DRIVE)
    _loaded_from(m, "2 + t")  # built into the cache while the chain is trusted
    os.chmod(real, target_mode)
    try:
        monkeypatch.setattr(native_build, "_LOADED", {})
        path = _loaded_from(m, "2 + t")
    finally:
        os.chmod(real, 0o755)
    assert path.startswith(str(folder)) is (target_mode == 0o755), path


def test_leftover_build_folders_are_removed_when_old_and_this_user_s(monkeypatch, tmp_path, no_cached_handles):
    """A build killed before its cleanup leaves `.build-*` behind; the next build removes the old ones
    (not one under way, not another user's, not a link)."""
    folder = _cache(monkeypatch, tmp_path)
    m = model(DIFF_DRIVE)
    _loaded_from(m, "3 + t")
    old = time.time() - native_build.STALE_BUILD - 60
    for name in (".build-killed", ".build-running", ".build-foreign"):
        (folder / name).mkdir()
        (folder / name / "dcml_sim.c").write_text("/* a part of a build */\n")
    (folder / ".build-link").symlink_to(tmp_path / "elsewhere")
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / "elsewhere" / "keep").write_text("x")
    os.chown(folder / ".build-foreign", OTHER_UID, OTHER_UID)
    for name in (".build-killed", ".build-foreign"):
        os.utime(folder / name, (old, old))
    os.utime(folder / ".build-link", (old, old), follow_symlinks=False)
    monkeypatch.setattr(native_build, "_LOADED", {})
    _loaded_from(m, "4 + t")  # a new library: built, then the folder pruned
    left = sorted(p.name for p in folder.iterdir() if p.name.startswith(".build-"))
    assert left == [".build-foreign", ".build-link", ".build-running"]
    assert (tmp_path / "elsewhere" / "keep").exists()


def test_without_a_safe_folder_to_build_in_the_native_engine_says_why(monkeypatch, tmp_path, no_cached_handles):
    folder = _cache(monkeypatch, tmp_path / "xdg")
    folder.mkdir(parents=True)
    folder.chmod(0o777)  # the cache: not used
    shared = tmp_path / "shared-tmp"
    shared.mkdir()
    shared.chmod(0o777)  # nor a temporary folder others may rename things in
    monkeypatch.setattr(native_build.tempfile, "tempdir", str(shared))
    with pytest.raises(SimulationError, match=r"nor the temporary folder .* is safe from other users"):
        simulate(model(DIFF_DRIVE), [0, 0, 0], {"u_l": 1, "u_r": "5 - t"}, 1.0, engine="native")
    assert list(shared.iterdir()) == []
    tr = simulate(model(DIFF_DRIVE), [0, 0, 0], {"u_l": 1, "u_r": "5 - t"}, 1.0)
    assert tr.engine == "scipy" and "safe from other users" in tr.engine_note
