"""Debian tools the tests need (ccx, chromium, pdfinfo): found on the PATH, else installed with apt-get as
``make test`` on a clean machine must; skipped with the reason when that cannot be done."""

from __future__ import annotations

import contextlib
import fcntl
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import pytest


@contextlib.contextmanager
def install_lock(name: str):
    """An exclusive lock across processes (``pytest -n``'s workers) around an install: two workers
    that both miss a tool would otherwise run apt-get (or npm into one folder) at once, and the
    second fails on dpkg's lock or a half-written folder."""
    path = Path(tempfile.gettempdir()) / f"kiriskin-tests-{name}.lock"
    with open(path, "a") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def debian_tool(exe: str, package: str) -> str:
    """Path of ``exe``, installing the Debian ``package`` with apt-get when it is absent."""
    found = shutil.which(exe)
    if found:
        return found
    if shutil.which("apt-get") is None or os.geteuid() != 0:
        pytest.skip(f"{exe} is not installed and cannot be installed here (needs root and apt-get)")
    with install_lock("apt"):  # one apt-get at a time; another worker may have installed it meanwhile
        return shutil.which(exe) or _apt_install(exe, package)


def _apt_install(exe: str, package: str) -> str:
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    try:
        subprocess.run(["apt-get", "update"], check=True, capture_output=True, timeout=900, env=env)
        subprocess.run(["apt-get", "install", "-y", package], check=True, capture_output=True, timeout=1800,
                       env=env)
    except (subprocess.CalledProcessError, subprocess.TimeoutExpired) as exc:
        out = getattr(exc, "stderr", b"") or b""
        pytest.skip(f"{package} could not be installed with apt-get: {exc}; {out.decode(errors='replace')[-300:]}")
    found = shutil.which(exe)
    if not found:
        pytest.skip(f"apt-get install {package} finished but no {exe} binary is on the PATH")
    return found


def pdf_pages(path) -> int:
    """Pages of a PDF as poppler's ``pdfinfo`` reads it (Debian ``poppler-utils``); fails the test if
    the file does not open as a PDF."""
    exe = debian_tool("pdfinfo", "poppler-utils")
    with open(path, "rb") as fh:
        assert fh.read(5) == b"%PDF-", f"{path} does not start with a PDF header"
    run = subprocess.run([exe, str(path)], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, f"pdfinfo cannot open {path}: {run.stderr.strip()}"
    pages = [ln.split(":", 1)[1] for ln in run.stdout.splitlines() if ln.startswith("Pages:")]
    assert pages, f"pdfinfo gives no page count for {path}"
    return int(pages[0])
