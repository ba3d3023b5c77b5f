"""Storage and execution: NetCDF round trip, SIGKILL resume, Dask equals serial."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from kiriskin.maps import presets, store
from kiriskin.maps.spec import Study
from kiriskin.maps.store import StoreError


def _files(root: Path) -> dict[str, bytes | dict]:
    """Every file's bytes; metadata (``zarr.json``) parsed, since zarr 3.0 (the declared minimum)
    lists the consolidated members in no fixed order."""
    return {str(p.relative_to(root)): json.loads(p.read_bytes()) if p.name == "zarr.json" else p.read_bytes()
            for p in sorted(root.rglob("*")) if p.is_file()}


def test_consolidated_metadata_lists_done(tmp_path):
    store.run(presets.get("study-b").with_resolution(5), tmp_path / "s.zarr", workers=1, progress=False)
    meta = json.loads((tmp_path / "s.zarr" / "zarr.json").read_bytes())["consolidated_metadata"]["metadata"]
    assert store.DONE in meta and meta[store.DONE]["shape"] == [len(store.done_blocks(tmp_path / "s.zarr"))]


def test_netcdf_round_trip_keeps_values_coords_attrs_and_spec(tmp_path):
    study = presets.get("study-c", num=17)
    ds = store.run(study, workers=2, block_points=40, progress=False)
    path = store.save(ds, tmp_path / "c.nc")
    back = store.open_map(path)
    xr.testing.assert_identical(back, ds)  # values, coords, attrs of every variable
    assert back.admissible.dtype == bool and back.first_violation.dtype == np.int8
    assert store.study_of(back) == study
    assert json.loads(back.attrs["study"])["axis"][1]["params"] == "lam1 = lam3 = lam4"


def test_zarr_store_equals_memory_and_refuses_other_study(tmp_path):
    study = presets.get("study-a", num=21)
    mem = store.run(study, workers=1, progress=False)
    z = store.run(study, tmp_path / "a.zarr", workers=2, block_points=50, progress=False)
    xr.testing.assert_identical(z.load(), mem.assign_attrs(block_points=50))
    with pytest.raises(StoreError, match="different study"):
        store.run(study.with_resolution(11), tmp_path / "a.zarr", progress=False)
    # run again: nothing recomputed
    seen = []
    store.run(study, tmp_path / "a.zarr", on_block=seen.append, progress=False)
    assert seen == []


def test_cli_style_nc_output_removes_partial_store(tmp_path):
    out = store.run_to_file(presets.get("study-b", num=9), tmp_path / "b.nc", workers=1, progress=False)
    assert out.exists() and not (tmp_path / "b.nc.partial.zarr").exists()
    assert store.open_map(out).sizes == {"l1": 9, "l2": 9}


_CHILD = """
import sys
from kiriskin.maps import presets, store
store.run(presets.get("study-a", num={num}), sys.argv[1], workers=1, block_points={bp}, progress=False)
"""


@pytest.mark.slow
def test_sigkill_mid_sweep_then_resume_gives_identical_store(tmp_path):
    num, bp = 90, 27  # 300 blocks
    killed = tmp_path / "killed.zarr"
    proc = subprocess.Popen([sys.executable, "-c", _CHILD.format(num=num, bp=bp), str(killed)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.time() + 60
    before = 0
    while time.time() < deadline:
        time.sleep(0.2)
        chunks = killed / "_done" / "c"
        if chunks.is_dir() and len(list(chunks.iterdir())) >= 30:
            break
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL
    done = store.done_blocks(killed)
    before = int(done.sum())
    assert 0 < before < done.size, f"kill was not mid-sweep ({before} of {done.size} blocks)"
    with pytest.raises(StoreError, match="resume"):
        store.open_map(killed)
    recomputed = []
    store.run(presets.get("study-a", num=num), killed, workers=2, block_points=999, on_block=recomputed.append,
              progress=False)
    assert sorted(recomputed) == [i for i in range(done.size) if not done[i]]  # finished chunks not redone
    fresh = tmp_path / "fresh.zarr"
    store.run(presets.get("study-a", num=num), fresh, workers=1, block_points=bp, progress=False)
    assert _files(killed) == _files(fresh)  # byte-identical store, no leftovers


@pytest.mark.slow
def test_dask_localcluster_of_two_workers_equals_serial(tmp_path):
    import dask
    from dask.distributed import Client

    study = presets.get("study-d", num=41).with_(derived=(("r", "h2 / h4"),))
    serial = store.run(study, workers=1, block_points=100, progress=False)
    # Dask's nanny would set the trim threshold in its workers; kiriskin's cluster drops it
    assert dask.config.get(store.MALLOC_TRIM_KEY, None) is not None
    with store.local_cluster(2, dashboard_address=None) as cluster, Client(cluster) as client:
        env = client.run(lambda: os.environ.get("MALLOC_TRIM_THRESHOLD_"))
        assert list(env.values()) == [None, None] and store.warn_trimmed_workers(client) == []
        assert dask.config.get(store.MALLOC_TRIM_KEY, None) is not None  # the setting restored
        mem = store.run(study, scheduler=client, block_points=100, progress=False)
        z = store.run(study, tmp_path / "d.zarr", scheduler=cluster.scheduler_address, block_points=100,
                      progress=False)
        assert len(client.scheduler_info()["workers"]) == 2
    xr.testing.assert_identical(mem, serial)
    xr.testing.assert_identical(z.load().drop_attrs(), serial.drop_attrs())
    assert z.attrs["study"] == serial.attrs["study"]


@pytest.mark.slow
def test_workers_with_dasks_trim_threshold_are_named(caplog, monkeypatch):
    from dask.distributed import Client, LocalCluster

    monkeypatch.delenv("MALLOC_TRIM_THRESHOLD_", raising=False)  # the nanny writes it here: undone after
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        with caplog.at_level("WARNING", logger="kiriskin.maps.store"):
            slow = store.warn_trimmed_workers(client)
    assert len(slow) == 1
    assert "1 of 1 Dask workers run with MALLOC_TRIM_THRESHOLD_ set" in caplog.text
    # the plain cluster left the variable in this process's environment; kiriskin's keeps it out
    import os

    assert os.environ.get("MALLOC_TRIM_THRESHOLD_") == "65536"
    with store.local_cluster(1, dashboard_address=None) as cluster, Client(cluster) as client:
        assert store.warn_trimmed_workers(client) == []
    assert os.environ.get("MALLOC_TRIM_THRESHOLD_") == "65536"  # restored


def test_memory_is_bounded_by_block_size(tmp_path):
    import tracemalloc

    study = presets.get("study-a", num=400)  # 160 000 points
    tracemalloc.start()
    store.run(study, tmp_path / "m.zarr", workers=1, block_points=4096, progress=False)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    full = sum(v.nbytes for v in store.run(presets.get("study-a", num=400), workers=1, progress=False).values())
    assert peak < 0.5 * full, (peak, full)  # far below holding the whole result
    assert Study.from_json(store.open_map(tmp_path / "m.zarr").attrs["study"]) == study
