"""SVG cut files: ``width``/``height`` in mm with a matching ``viewBox`` (1 user unit = 1 mm).

One ``<g>`` per operation layer, ``id`` = the layer name (``ENGRAVE``, ``PERFORATE``,
``CUT``, ``PANELS``; also marked as Inkscape layers), stroked in the layer's colour
at hairline width, no fill; engrave first, through cuts last, inner cuts before
outlines. Polylines are ``<path>`` elements with absolute ``M``/``L``/``Z`` commands;
``y`` is flipped (SVG points down), so a point ``(x, y)`` of the layout is written
at ``(x, height - y)``.
"""

from __future__ import annotations

import json
import re
import xml.etree.ElementTree as ET
from pathlib import Path
from xml.sax.saxutils import escape, quoteattr

import numpy as np

from kiriskin.errors import DataFormatError
from kiriskin.fab.layout import HAIRLINE_MM, LAYER_COLOURS, Layout
from kiriskin.fab.writers import Drawing
from kiriskin.fileio import atomic_open

EXTENSIONS = ("svg",)
SVG_NS = "http://www.w3.org/2000/svg"
INKSCAPE_NS = "http://www.inkscape.org/namespaces/inkscape"


def _num(v: float) -> str:
    s = f"{v:.9f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def _path_d(points: np.ndarray, closed: bool, height: float) -> str:
    cmds = [f"{'M' if i == 0 else 'L'}{_num(x)} {_num(height - y)}" for i, (x, y) in enumerate(points)]
    return " ".join(cmds) + (" Z" if closed else "")


def to_string(layout: Layout, *, stroke_width: float = HAIRLINE_MM, labels: bool = True) -> str:
    W, H = layout.width_mm, layout.height_mm
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           f'<svg xmlns="{SVG_NS}" xmlns:inkscape="{INKSCAPE_NS}" version="1.1" '
           f'width="{_num(W)}mm" height="{_num(H)}mm" viewBox="0 0 {_num(W)} {_num(H)}">',
           f"<title>{escape(layout.name)}</title>",
           f"<desc>{escape(json.dumps(layout.summary()))}</desc>"]
    names = list(layout.layers)
    if layout.labels and labels and "ENGRAVE" not in names:
        names.insert(0, "ENGRAVE")
    for name in names:
        colour = LAYER_COLOURS[name]
        out.append(f'<g id="{name}" inkscape:groupmode="layer" inkscape:label="{name}" fill="none" '
                   f'stroke="{colour}" stroke-width="{_num(stroke_width)}" stroke-linecap="butt" '
                   f'stroke-linejoin="miter">')
        if name == "ENGRAVE" and labels:
            for lb in layout.labels:
                out.append(f'<text x="{_num(lb.position[0])}" y="{_num(H - lb.position[1])}" '
                           f'font-size="{_num(lb.height / 0.7)}" font-family="monospace" text-anchor="middle" '
                           f'dominant-baseline="central" fill="{colour}" stroke="none">{escape(lb.text)}</text>')
        for pl in layout.layers.get(name, ()):
            out.append(f'<path d="{_path_d(pl.points, pl.closed, H)}"/>')
        out.append("</g>")
    out.append("</svg>")
    return "\n".join(out) + "\n"


def write(layout: Layout, path: Path, *, stroke_width: float = HAIRLINE_MM, labels: bool = True) -> Path:
    """Write ``layout`` as SVG (``stroke_width`` in mm; hairline by default)."""
    text = to_string(layout, stroke_width=stroke_width, labels=labels)
    with atomic_open(path, "w", encoding="utf-8") as fh:
        fh.write(text)
    return Path(path)


_MM = re.compile(r"^\s*([0-9.eE+-]+)\s*mm\s*$")
_TOKENS = re.compile(r"[MLZmlz]|[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def _parse_d(d: str) -> list[tuple[np.ndarray, bool]]:
    """Absolute ``M``/``L``/``Z`` paths (what :func:`write` produces)."""
    out, cur, closed, cmd, nums = [], [], False, None, []
    for tok in _TOKENS.findall(d):
        if tok in "MLZmlz":
            if tok in "ml":
                raise DataFormatError(f"SVG path data: relative command {tok!r} is not supported by this reader "
                                      "(only absolute M, L, Z, as kiriskin writes)")
            if tok == "M" and cur:
                out.append((np.array(cur), closed))
                cur, closed = [], False
            if tok in "Zz":
                closed = True
            cmd = tok
            continue
        nums.append(float(tok))
        if len(nums) == 2:
            cur.append(nums)
            nums = []
    if cur:
        out.append((np.array(cur), closed))
    return out


def read(path: Path) -> Drawing:
    """Read an SVG written by :func:`write` back into layout coordinates (mm, y up)."""
    root = ET.parse(path).getroot()
    w, h = root.get("width", ""), root.get("height", "")
    mw, mh = _MM.match(w), _MM.match(h)
    if not (mw and mh):
        raise DataFormatError(f"{path}: width/height must be in mm, got {w!r}, {h!r}")
    vb = [float(v) for v in root.get("viewBox", "").replace(",", " ").split()]
    W, H = float(mw.group(1)), float(mh.group(1))
    if len(vb) != 4 or abs(vb[2] - W) > 1e-9 or abs(vb[3] - H) > 1e-9 or vb[0] != 0 or vb[1] != 0:
        raise DataFormatError(f"{path}: viewBox {vb} does not match width/height {W} x {H} mm")
    dr = Drawing(size=(W, H))
    for g in root.iter(f"{{{SVG_NS}}}g"):
        name = g.get("id")
        lines = dr.layers.setdefault(name, [])
        for el in g:
            tag = el.tag.split("}")[-1]
            if tag == "path":
                for pts, closed in _parse_d(el.get("d", "")):
                    pts = pts.copy()
                    pts[:, 1] = H - pts[:, 1]
                    lines.append((pts, closed))
            elif tag == "text":
                dr.texts.append((el.text or "", (float(el.get("x")), H - float(el.get("y"))),
                                 0.7 * float(el.get("font-size")), name))
    return dr
