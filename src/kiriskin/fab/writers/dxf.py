"""DXF cut files (ezdxf): ``$INSUNITS = 4`` (mm), ``$MEASUREMENT = 1`` (metric).

Named layers ``ENGRAVE`` (ACI 7), ``PERFORATE`` (ACI 5, blue), ``CUT`` (ACI 1, red),
``PANELS`` (ACI 3, green), lineweight 0 (hairline); entities in the order of the
layout (engrave, perforate, inner cuts, outlines). Polylines are ``LWPOLYLINE``
(double precision, closed flag), labels ``TEXT`` centred on their position: the alignment
point is the label's centre and the insertion point the matching baseline start (estimated from
the font's average advance), so importers that ignore alignment (Inkscape) still put the label
on its panel. ``$EXTMIN``/``$EXTMAX`` are the drawing's box.

Reproducible: the same layout writes the same bytes, in any process. The creation and update
dates are fixed (2000-01-01), the fingerprint and version GUIDs and ezdxf's own metadata
constant (ezdxf's ``write_fixed_meta_data_for_testing`` option, set only while a drawing is made
and saved), and the ``CLASSES`` section sorted by class name (ezdxf adds a class for each
entity type in use by iterating a set of type names, whose order follows Python's string hash
and so changes from one process to the next), so cut files can be diffed and versioned.
"""

from __future__ import annotations

import contextlib
import threading
from pathlib import Path

import numpy as np

from kiriskin.errors import DataFormatError
from kiriskin.fab.layout import LAYER_ACI, LAYERS, Layout
from kiriskin.fab.writers import Drawing
from kiriskin.fileio import atomic_path

EXTENSIONS = ("dxf",)
MM = 4  # $INSUNITS code for millimetres
#: average advance of a character over the text height (the Standard style's txt/Arial-like font)
TEXT_ADVANCE = 0.6


_FIXED = threading.Lock()


@contextlib.contextmanager
def _fixed_metadata():
    """ezdxf writes constant dates, GUIDs and metadata inside this block (its option, restored after)."""
    import ezdxf

    with _FIXED:
        old = ezdxf.options.write_fixed_meta_data_for_testing
        ezdxf.options.write_fixed_meta_data_for_testing = True
        try:
            yield
        finally:
            ezdxf.options.write_fixed_meta_data_for_testing = old


def to_document(layout: Layout, *, labels: bool = True):
    with _fixed_metadata():
        return _document(layout, labels=labels)


def _document(layout: Layout, *, labels: bool):
    import ezdxf
    from ezdxf.enums import TextEntityAlignment

    doc = ezdxf.new("R2010", setup=True)
    doc.units = MM
    doc.header["$INSUNITS"] = MM
    doc.header["$MEASUREMENT"] = 1
    doc.header["$LUNITS"] = 2
    for name in LAYERS:
        layer = doc.layers.add(name, color=LAYER_ACI[name])
        layer.dxf.lineweight = 0
    msp = doc.modelspace()
    box = ((0.0, 0.0, 0.0), (float(layout.width_mm), float(layout.height_mm), 0.0))
    msp.reset_extents(*box)  # written to $EXTMIN/$EXTMAX on save
    doc.header["$EXTMIN"], doc.header["$EXTMAX"] = box
    if labels:
        for lb in layout.labels:
            t = msp.add_text(lb.text, height=lb.height, dxfattribs={"layer": "ENGRAVE", "style": "Standard"})
            t.set_placement(lb.position, align=TextEntityAlignment.MIDDLE_CENTER)
            # for readers that use the insertion point only: where the centred text's baseline starts
            width = TEXT_ADVANCE * lb.height * len(lb.text)
            t.dxf.insert = (lb.position[0] - 0.5 * width, lb.position[1] - 0.5 * lb.height, 0.0)
    for name, lines in layout.layers.items():
        for pl in lines:
            msp.add_lwpolyline([tuple(map(float, p)) for p in pl.points], format="xy", close=pl.closed,
                               dxfattribs={"layer": name})
    return doc


def _classes_in_order(doc) -> None:
    """The CLASS definitions ezdxf writes, registered now and sorted by ``(name, C++ class)``.

    ezdxf registers one for each entity type in use while saving, in the iteration order of a
    set of strings (hash-randomised: LAYOUT and ACDBPLACEHOLDER swap between processes);
    registering them here first (the same calls saving makes, which then add nothing) and
    sorting them makes the section the same in every process. Their order means nothing to a
    DXF reader: entities name their class.
    """
    if hasattr(doc, "commit_pending_changes"):  # ezdxf >= 1.2 commits pending changes before saving
        doc.commit_pending_changes()
    doc.classes.add_required_classes(doc.dxfversion)
    doc.classes.classes = dict(sorted(doc.classes.classes.items()))


def write(layout: Layout, path: Path, *, labels: bool = True) -> Path:
    doc = to_document(layout, labels=labels)
    with atomic_path(path) as tmp, _fixed_metadata():
        _classes_in_order(doc)
        doc.saveas(tmp)
    return Path(path)


def read(path: Path) -> Drawing:
    """Polylines (``LWPOLYLINE``, ``LINE``) and texts per layer; raises unless units are mm."""
    import ezdxf

    doc = ezdxf.readfile(str(path))
    units = doc.header.get("$INSUNITS", 0)
    if units != MM:
        raise DataFormatError(f"{path}: $INSUNITS is {units}, expected {MM} (mm)")
    dr = Drawing()
    for e in doc.modelspace():
        layer = e.dxf.layer
        kind = e.dxftype()
        if kind == "LWPOLYLINE":
            dr.layers.setdefault(layer, []).append((np.array(e.get_points("xy"), float), bool(e.closed)))
        elif kind == "LINE":
            dr.layers.setdefault(layer, []).append(
                (np.array([e.dxf.start[:2], e.dxf.end[:2]], float), False))
        elif kind == "TEXT":
            pos = e.dxf.align_point if e.dxf.hasattr("align_point") else e.dxf.insert
            dr.texts.append((e.dxf.text, (float(pos[0]), float(pos[1])), float(e.dxf.height), layer))
    return dr


def audit(path: Path):
    """ezdxf's auditor on a written file (``.has_errors``, ``.errors``)."""
    import ezdxf

    return ezdxf.readfile(str(path)).audit()
