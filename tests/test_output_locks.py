"""Issue 18: every output written by rename takes the target's exclusive lock (the map stores'
policy): a second run on the same target is refused with one line naming it, or waits with
``--wait``; two runs started together never interleave and leave what one run leaves."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from kiriskin import fileio
from kiriskin.cli import main
from kiriskin.errors import KiriskinError, OutputBusyError

SRC = str(Path(__file__).resolve().parents[1] / "src")
#: how long a queued (--wait) run is watched to still be waiting (s)
QUEUED_S = 1.5


def _env():
    return dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""), OMP_NUM_THREADS="1")


def _kiriskin(*argv, cwd):
    return subprocess.Popen([sys.executable, "-m", "kiriskin", *argv], cwd=cwd, env=_env(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


class Holder:
    """Another process holding the lock of ``target`` until :meth:`release`."""

    def __init__(self, target: Path):
        code = ("import sys; from kiriskin.fileio import target_lock\n"
                f"with target_lock({str(target)!r}):\n"
                "    print('locked', flush=True); sys.stdin.read()\n")
        self.p = subprocess.Popen([sys.executable, "-c", code], env=_env(), stdin=subprocess.PIPE,
                                  stdout=subprocess.PIPE, text=True)
        assert self.p.stdout.readline().strip() == "locked"

    def release(self):
        self.p.stdin.close()
        assert self.p.wait(timeout=60) == 0


def test_writers_refuse_a_target_another_process_is_writing(tmp_path):
    target = tmp_path / "an.fold"
    h = Holder(target)
    try:
        with pytest.raises(OutputBusyError, match=r"an\.fold is being written by another kiriskin run.*--wait"):
            with fileio.atomic_open(target) as fh:
                fh.write("x")
        with pytest.raises(OutputBusyError):
            with fileio.atomic_path(target):
                pass
        assert isinstance(OutputBusyError("x"), KiriskinError)
        other = tmp_path / "other.fold"  # another target is free
        with fileio.atomic_open(other) as fh:
            fh.write("y")
        assert other.read_text() == "y"
        assert sorted(p.name for p in tmp_path.iterdir()) == ["other.fold"]  # no lock file among the outputs
    finally:
        h.release()
    with fileio.atomic_open(target) as fh:  # released: free again
        fh.write("z")
    assert target.read_text() == "z"


def test_cli_refuses_in_one_line_and_waits_with_wait(tmp_path, capsys):
    target = tmp_path / "an.fold"
    h = Holder(target)
    try:
        assert main(["export", "AN", "--fold", str(target)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and str(target) in err and "--wait" in err, err
        assert not target.exists()
        w = _kiriskin("export", "AN", "--fold", str(target), "--wait", cwd=tmp_path)
        time.sleep(QUEUED_S)
        assert w.poll() is None and not target.exists()  # queued behind the holder
    finally:
        h.release()
    out, err = w.communicate(timeout=300)
    assert w.returncode == 0, err
    assert target.exists() and "wrote" in out


def test_reentrant_within_a_process(tmp_path):
    t = tmp_path / "a.csv"
    with fileio.target_lock(t):
        with fileio.atomic_open(t) as fh:  # a command that holds its output's lock writes it
            fh.write("a")
        with fileio.target_lock(t):
            pass
    assert t.read_text() == "a"
    assert fileio.lock_file(t) == fileio.lock_file(tmp_path / "." / "a.csv")


@pytest.mark.slow
def test_two_streamed_simulations_on_one_csv_never_interleave(tmp_path):
    """Two ``simulate --csv`` on one target started together: each completes alone or is refused;
    the CSV is the one a single run writes, byte for byte; with --wait both complete in turn."""
    argv = ["simulate", "SN", "--cell", "--increments", "12"]
    ref = tmp_path / "ref.csv"
    p = _kiriskin(*argv, "--csv", str(ref), cwd=tmp_path)
    assert p.wait(timeout=600) == 0, p.stderr.read()
    target = tmp_path / "c.csv"
    runs = [_kiriskin(*argv, "--csv", str(target), cwd=tmp_path) for _ in range(2)]
    res = [(r.wait(timeout=600), *r.communicate()) for r in runs]
    assert any(rc == 0 for rc, _, _ in res), res
    for rc, _, err in res:
        if rc != 0:
            assert rc == 2 and "being written by another kiriskin run" in err and len(err.strip().splitlines()) == 1
    assert target.read_bytes() == ref.read_bytes()
    target.unlink()
    runs = [_kiriskin(*argv, "--csv", str(target), "--wait", cwd=tmp_path) for _ in range(2)]
    assert [r.wait(timeout=600) for r in runs] == [0, 0]
    assert target.read_bytes() == ref.read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.csv", "ref.csv"]  # no .partial, no temporary
