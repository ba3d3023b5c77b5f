"""Fabrication and 3D output: laser-cut layouts, cut-file writers, meshes, pictures.

Layers of this package (imports point one way, toward the core):

* :mod:`kiriskin.fab.layout` — laser-cut layouts in millimetres: the substrate of a
  cell or an ``n × m`` sheet (cuts, perforated fold lines), the stiffening-panel layer,
  the tube skin (end strips, closing tabs) and the octagonal end caps.
* :mod:`kiriskin.fab.writers` — one small module per cut-file format (SVG, DXF, PDF)
  behind a registry: :func:`kiriskin.fab.writers.write`.
* :mod:`kiriskin.fab.mesh` — triangle meshes of the folded sheet and tube at any θ,
  optionally with thickness (one watertight solid), and their writers (STL, OBJ, glTF, VTK, PVD).
* :mod:`kiriskin.fab.pictures` — 3D snapshots and animations (matplotlib).

Operation layers of every layout (the stable, machine-readable interface):

=========  =========  ===================================================
layer      colour     what the laser does
=========  =========  ===================================================
ENGRAVE    black      part labels, the end cap's gripper rectangle
PERFORATE  blue       dotted cuts (dashes) on fold lines, uncut bridges
CUT        red        through cuts: slits, voids, flap bases, outlines
PANELS     green      through cuts of the stiffening panels (other sheet)
=========  =========  ===================================================

ezdxf and meshio (the ``fab`` extra) are imported only inside the writers.
"""

from kiriskin.fab.layout import (  # noqa: F401
    LAYERS,
    LAYER_COLOURS,
    Label,
    Layout,
    Perforation,
    Polyline,
    caps_layout,
    cell_layout,
    panels_layout,
    perforate,
    sheet_layout,
    tube_layout,
)
