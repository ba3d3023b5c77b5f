"""The benchmarks run on today's API: a few of them, at sizes of seconds (make bench runs them whole).

bench_fe and bench_sim's thin tube once called the simulator with keywords it no longer took, and
make bench stopped at the first; these runs would have caught it."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"


def _run(*argv: str) -> str:
    r = subprocess.run([sys.executable, str(BENCH / argv[0]), *argv[1:]], capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    return r.stdout


@pytest.mark.slow
def test_bench_fe_runs_both_backends(ccx):
    out = _run("bench_fe.py", "--mesh", "8", "--ideal-folds", "--increments", "2")
    assert "shell (CalculiX)" in out and "bar-and-hinge" in out and "ratio shell / bar-and-hinge" in out


@pytest.mark.slow
def test_bench_sim_runs_the_thin_tube():
    out = _run("bench_sim.py", "--thin-only", "--skip-baseline", "--full-mm", "0.25")
    assert "to 0.25 mm: reached 0.250 mm (completed)" in out


@pytest.mark.slow
def test_bench_maps_runs_every_mode(tmp_path):
    out = _run("bench_maps.py", "--n", "60", "--mech-n", "2", "--mech-repeat", "1", "--big", "0",
               "--dir", str(tmp_path))
    assert "dask LocalCluster (2 workers)" in out and "mechanism map" in out


@pytest.mark.slow
def test_bench_friction_refinement_counts_peaks_at_data_intervals():
    out = _run("bench_friction_refinement.py", "--designs", "AP", "--densities", "2", "--n-axial", "2",
               "--stroke", "2.5", "--roughness", "0", "--sample-mm", "0.25,0.5")
    rows = [line for line in out.splitlines() if line.startswith("| AP |")]
    assert "peaks every increment | peaks every 0.25 mm | peaks every 0.5 mm |" in out and len(rows) == 1
    cells = [c.strip() for c in rows[0].strip().strip("|").split("|")]
    assert cells[-3:] == ["0 / 0", "-", "0 / 0"]  # 2 per mm: no 0.25 mm logger
