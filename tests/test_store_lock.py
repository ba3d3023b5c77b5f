"""Issue 18: two runs on one target never corrupt it; resume checks the blocks it trusts;
temporaries of killed runs are removed by the next run of the same target."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("xarray")
pytest.importorskip("filelock")

from kiriskin.maps import evaluate as ev  # noqa: E402
from kiriskin.maps import presets, store  # noqa: E402

SRC = str(Path(__file__).resolve().parents[1] / "src")
ARGS = ["map", "study-a", "--resolution", "200", "--workers", "1", "--block-points", "2000"]


def _spawn(cwd, out, *extra):
    env = dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""), OMP_NUM_THREADS="1")
    return subprocess.Popen([sys.executable, "-m", "kiriskin", *ARGS, "--out", str(out), *extra], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _bitwise_equal(a, b) -> None:
    """Same variables, coordinates and attrs; every array equal byte for byte."""
    assert set(a.variables) == set(b.variables)
    assert a.attrs == b.attrs
    for k in a.variables:
        x, y = np.asarray(a[k].values), np.asarray(b[k].values)
        assert x.dtype == y.dtype and x.shape == y.shape, k
        assert x.tobytes() == y.tobytes(), k


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    d = tmp_path_factory.mktemp("ref")
    p = _spawn(d, d / "ref.nc")
    out, err = p.communicate(timeout=600)
    assert p.returncode == 0, err
    return store.open_map(d / "ref.nc")


@pytest.mark.slow
@pytest.mark.parametrize("name, delay", [("c.nc", 0.0), ("c.nc", 2.5), ("c.zarr", 0.0)])
def test_two_concurrent_runs_equal_one_or_refused(tmp_path, reference, name, delay):
    target = tmp_path / name
    a = _spawn(tmp_path, target)
    time.sleep(delay)
    b = _spawn(tmp_path, target)
    res = [(p.returncode, *p.communicate(timeout=600)) for p in (a, b)]
    res = [(p.returncode, o, e) for p, (_, o, e) in zip((a, b), res)]
    ok = [r for r in res if r[0] == 0]
    refused = [r for r in res if r[0] != 0]
    assert ok, res
    for rc, _, err in refused:
        assert rc == 2 and "being written by another kiriskin run" in err and str(target) in err, err
        assert len(err.strip().splitlines()) == 1
    _bitwise_equal(store.open_map(target), reference)
    assert not (tmp_path / "c.nc.partial.zarr").exists()
    assert [p.name for p in tmp_path.iterdir() if p.name not in (name, f".{name}.lock")] == []


@pytest.mark.slow
def test_second_run_refused_while_first_holds_the_lock_then_waits(tmp_path, reference):
    target = tmp_path / "c.nc"
    with store.target_lock(target):  # stands for a first run in progress
        b = _spawn(tmp_path, target)
        _, err = b.communicate(timeout=600)
        assert b.returncode == 2 and "--wait" in err and len(err.strip().splitlines()) == 1
        assert not target.exists()
        w = _spawn(tmp_path, target, "--wait")
        time.sleep(1.5)
        assert w.poll() is None and not target.exists()  # queued behind the lock
    _, err = w.communicate(timeout=600)
    assert w.returncode == 0, err
    _bitwise_equal(store.open_map(target), reference)


def test_in_process_lock_refuses(tmp_path):
    from kiriskin.maps.store import StoreError

    s = presets.get("study-b").with_resolution(5)
    with store.target_lock(tmp_path / "s.zarr"):
        with pytest.raises(StoreError, match="being written by another kiriskin run"):
            store.run(s, tmp_path / "s.zarr", workers=1)
    store.run(s, tmp_path / "s.zarr", workers=1)
    assert store.done_blocks(tmp_path / "s.zarr").all()


def test_resume_recomputes_blocks_that_fail_their_digest(tmp_path):
    import zarr

    s = presets.get("study-b").with_resolution(9)
    ref = store.run(s, workers=1)
    path = tmp_path / "s.zarr"
    store.run(s, path, workers=1, block_points=20)
    g = zarr.open_group(str(path), mode="r+", use_consolidated=False)
    blocks = s.blocks(20)
    g["A2"][blocks[1]] = np.full(g["A2"][blocks[1]].shape, np.nan)  # damaged behind the done mark
    assert store.verify_blocks(s, path, 20, store.done_blocks(path)).tolist() == [i == 1 for i in range(len(blocks))]
    seen = []
    ds = store.run(s, path, workers=1, on_block=seen.append)
    assert seen == [1]
    np.testing.assert_array_equal(ds["A2"].values, ref["A2"].values)


def test_stores_written_with_blake2b_digests_are_checked_with_blake2b(tmp_path):
    """A store of the kiriskin before the CRC (BLAKE2b digests, no ``algorithm`` attribute) resumes
    without recomputing its sound blocks, and a damaged block is still found."""
    import zarr

    s = presets.get("study-b").with_resolution(9)
    path = tmp_path / "s.zarr"
    store.run(s, path, workers=1, block_points=20)
    g = zarr.open_group(str(path), mode="r+", use_consolidated=False)
    assert g[store.DIGEST].attrs["algorithm"] == "crc32"
    blocks = s.blocks(20)
    names = sorted(ev.variables(s))
    old = [store.block_digest({n: g[n][b] for n in names}, algorithm="blake2b") for b in blocks]
    new = [store.block_digest({n: g[n][b] for n in names}) for b in blocks]
    assert all(o != c for o, c in zip(old, new))  # the two digests differ, so the test can tell them apart
    g[store.DIGEST][:] = np.array(old, dtype=np.uint64)
    del g[store.DIGEST].attrs["algorithm"]
    done = store.done_blocks(path)
    assert not store.verify_blocks(s, path, 20, done).any()
    g["h1"][blocks[2]] = np.zeros(g["h1"][blocks[2]].shape)
    assert store.verify_blocks(s, path, 20, done).tolist() == [i == 2 for i in range(len(blocks))]
    seen = []
    store.run(s, path, workers=1, on_block=seen.append)
    assert seen == [2]


def test_killed_run_leftovers_are_removed_and_live_ones_kept(tmp_path):
    from kiriskin.fileio import atomic_open, remove_stale_temps

    target = tmp_path / "t.dxf"
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                          text=True).stdout.strip()
    stale = [tmp_path / f".t.dxf.p{dead}.abcd1234.tmp", tmp_path / ".t.dxf.Zyxw9876.tmp",
             tmp_path / ".t.abcd1234.tmp.dxf"]
    live = tmp_path / f".t.dxf.p{os.getppid()}.abcd1234.tmp"
    other = tmp_path / f".u.dxf.p{dead}.abcd1234.tmp"
    for p in stale + [live, other]:
        p.write_text("half")
    old = time.time() - 7200
    for p in stale[1:]:
        os.utime(p, (old, old))
    with atomic_open(target) as fh:
        fh.write("whole")
    assert target.read_text() == "whole"
    assert [p.exists() for p in stale] == [False, False, False]
    assert live.exists() and other.exists()
    assert remove_stale_temps(target) == []


def test_killed_store_init_removed_by_next_run(tmp_path):
    s = presets.get("study-b").with_resolution(5)
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                          text=True).stdout.strip()
    left = tmp_path / f".e.zarr.p{dead}.k2j3h4g5.init"
    left.mkdir()
    (left / "zarr.json").write_text("{}")
    legacy = tmp_path / ".k.Ab12Cd34.tmp.nc"
    legacy.write_text("x")
    legacy_init = tmp_path / ".early.zarr.x8y7z6w5.init"
    legacy_init.mkdir()
    store.run(s, tmp_path / "e.zarr", workers=1)
    store.run(s, tmp_path / "early.zarr", workers=1)
    store.run_to_file(s, tmp_path / "k.nc", workers=1)
    assert not left.exists() and not legacy.exists() and not legacy_init.exists()


def test_error_names_the_target_not_the_temporary(tmp_path, monkeypatch):
    from kiriskin.fileio import atomic_path

    target = tmp_path / "x.nc"
    with pytest.raises(PermissionError) as info:
        with atomic_path(target) as tmp:
            raise PermissionError(13, "Permission denied", str(tmp))
    assert info.value.filename == str(target)
