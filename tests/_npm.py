"""npm packages the tests need (the Khronos glTF validator, FOLD's own library): installed with
``npm install --prefix`` into pytest's cache directory (once per clean machine; the temporary
directory without the cache plugin), run by small node
scripts the tests write. Skipped with the reason only when node or npm is absent."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest

from _debian import install_lock

#: the npm packages and the versions the tests were written against
PINNED = {"gltf-validator": "2.0.0-dev.3.10", "fold": "0.12.0"}


def npm_prefix(config, package: str) -> Path:
    """A folder whose ``node_modules`` holds ``package`` at its pinned version (installing it once)."""
    node, npm = shutil.which("node"), shutil.which("npm")
    if node is None or npm is None:
        pytest.skip(f"node/npm are not installed: cannot run the npm package {package!r}")
    version = PINNED[package]
    name = f"npm-{package}-{version}"
    if getattr(config, "cache", None) is not None:
        prefix = Path(config.cache.mkdir(name))
    else:  # pytest -p no:cacheprovider (make test-min): a folder of the temporary directory
        import tempfile

        prefix = Path(tempfile.gettempdir()) / f"kiriskin-{name}"
        prefix.mkdir(exist_ok=True)
    manifest = prefix / "node_modules" / package / "package.json"

    def installed() -> bool:
        return manifest.is_file() and json.loads(manifest.read_text()).get("version") == version

    if installed():
        return prefix
    with install_lock(name):  # one npm install into this folder at a time (pytest -n's workers)
        if not installed():  # another worker may have installed it while this one waited
            _npm_install(npm, prefix, package, version, manifest)
    return prefix


def _npm_install(npm: str, prefix: Path, package: str, version: str, manifest: Path) -> None:
    proc = subprocess.run([npm, "install", "--prefix", str(prefix), "--no-audit", "--no-fund",
                           f"{package}@{version}"], capture_output=True, text=True, timeout=600)
    if proc.returncode != 0 or not manifest.is_file():
        pytest.fail(f"npm install {package}@{version} failed (exit {proc.returncode}): {proc.stderr[-500:]}")


def run_node(prefix: Path, script: str, *args: str, timeout: float = 300) -> dict:
    """Run a node ``script`` (text) with ``prefix/node_modules`` resolvable; its stdout is one JSON value."""
    path = prefix / "kiriskin_check.js"
    path.write_text(script)
    proc = subprocess.run([shutil.which("node"), str(path), *args], capture_output=True, text=True,
                          timeout=timeout, cwd=prefix)
    assert proc.returncode == 0, f"node {path.name} failed (exit {proc.returncode}): {proc.stderr[-2000:]}"
    return json.loads(proc.stdout)
