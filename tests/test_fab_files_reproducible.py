"""Issue 28, item 16: a DXF cut file is the same bytes for the same input, also from another
process. Users diff and version cut files; ezdxf registers a CLASS per entity type in use by
iterating a set of type names, so with Python's hash randomisation the CLASSES section
(LAYOUT and ACDBPLACEHOLDER) came out in a different order from one run to the next."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from kiriskin.fab import writers

ezdxf = pytest.importorskip("ezdxf")

SRC = Path(__file__).resolve().parents[1] / "src"
#: hash seeds under which ezdxf's set of type names iterated in different orders (seen: 1 vs 4)
SEEDS = ("1", "4")


def _cut_in_process(out: Path, seed: str, *args: str) -> bytes:
    env = dict(os.environ, PYTHONHASHSEED=seed, PYTHONPATH=os.pathsep.join(
        [str(SRC)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))
    subprocess.run([sys.executable, "-m", "kiriskin", "cut", *args, "-o", str(out)], env=env, check=True,
                   capture_output=True, timeout=120)
    return out.read_bytes()


@pytest.mark.parametrize("args", [("AP",), ("SN", "--what", "tube", "--n-axial", "2")])
def test_dxf_is_byte_identical_across_processes(tmp_path, args):
    a = _cut_in_process(tmp_path / "a.dxf", SEEDS[0], *args)
    b = _cut_in_process(tmp_path / "b.dxf", SEEDS[1], *args)
    assert a == b
    for fixed in (b"$FINGERPRINTGUID\n  2\n{00000000-0000-0000-0000-000000000000}",
                  b"$TDCREATE\n 40\n2451545.0"):  # the header's constants (2000-01-01)
        assert fixed in a.replace(b"\r\n", b"\n")
    # still a drawing ezdxf reads, audits clean, with the same entities as written
    doc = ezdxf.readfile(str(tmp_path / "a.dxf"))
    assert not doc.audit().has_errors
    kinds = sorted(e.dxftype() for e in doc.modelspace())
    assert kinds and set(kinds) <= {"LWPOLYLINE", "TEXT"}
    back_a, back_b = writers.read(tmp_path / "a.dxf"), writers.read(tmp_path / "b.dxf")
    assert back_a.layers.keys() == back_b.layers.keys() and back_a.texts == back_b.texts
    for layer, lines in back_a.layers.items():
        assert [(p.tolist(), c) for p, c in lines] == [(p.tolist(), c) for p, c in back_b.layers[layer]]


def test_a_second_write_in_the_same_process_changes_nothing(tmp_path):
    from kiriskin import catalogue
    from kiriskin.fab.layout import sheet_layout

    lay = sheet_layout(catalogue.get("AP"), 2, 2, L=25.0)
    a = writers.write(lay, tmp_path / "a.dxf").read_bytes()
    b = writers.write(lay, tmp_path / "b.dxf").read_bytes()
    assert a == b
    doc = ezdxf.readfile(str(tmp_path / "a.dxf"))
    names = [c.dxf.name for c in doc.classes]
    assert names == sorted(names) and "LAYOUT" in names and "ACDBPLACEHOLDER" in names


def test_pdf_has_no_creation_date(tmp_path):
    # the same reason as the DXF: matplotlib wrote the time of the write into every PDF
    from kiriskin import catalogue
    from kiriskin.fab.layout import cell_layout

    lay = cell_layout(catalogue.get("AP"), L=25.0)
    a = writers.write(lay, tmp_path / "a.pdf").read_bytes()
    assert b"/CreationDate" not in a and a.startswith(b"%PDF")
    assert writers.write(lay, tmp_path / "b.pdf").read_bytes() == a
