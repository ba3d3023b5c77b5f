"""``kiriskin mesh DESIGN --theta ... -o FILE.stl|.obj|.glb|.vtu|.vtk|.pvd``: 3D model of the folded state."""

from __future__ import annotations

import json


def register(sub) -> None:
    p = sub.add_parser("mesh", help="triangle mesh of the folded cell, sheet or tube (STL, OBJ, glTF, VTK, PVD)")
    p.add_argument("design", metavar="DESIGN", help="catalogue name or design file (.toml, .json)")
    p.add_argument("--theta", default="star",
                   help="panel rotation: radians, 20deg, 'star' (max eps_x, default) or 'max' (min lambda)")
    p.add_argument("--what", choices=("cell", "sheet", "tube"), default="sheet",
                   help="what to mesh: the periodic cell, an N x M sheet or a tube (default sheet: 3 x 3 cells)")
    p.add_argument("--n", type=int, default=3, help="sheet: cells along x (default 3)")
    p.add_argument("--m", type=int, default=3, help="sheet: cells along y (default 3)")
    p.add_argument("--n-circ", type=int, default=4, help="tube: cells around (default 4)")
    p.add_argument("--n-axial", type=int, default=5, help="tube: cells along the axis (default 5)")
    p.add_argument("--L", default=None, help="panel size with unit (default: the design's own size; 25mm for a normalised design)")
    p.add_argument("--thickness", default=None,
                   help="skin thickness, e.g. 0.05mm: one closed watertight solid where no two pieces lie on "
                        "each other (else, and with --pieces or --panel-thickness, every piece a closed solid)")
    p.add_argument("--pieces", action="store_true", help="with --thickness: every piece its own closed solid")
    p.add_argument("--panel-thickness", default=None, help="panels' own thickness, e.g. 0.5mm (needs --thickness)")
    p.add_argument("--frames", type=int, default=11, help=".pvd: number of states from 0 to --theta (default 11)")
    p.add_argument("-o", "--output", required=True, help="output: .stl .obj .ply .glb .vtu .vtk, or .pvd (series)")
    p.add_argument("--json", action="store_true", help="print a JSON summary")
    p.set_defaults(func=run)


def run(args) -> int:
    import numpy as np

    from kiriskin.designio import load_one
    from kiriskin.fab import mesh as fm
    from kiriskin.fab.cliargs import length_mm, theta_value

    from kiriskin.cli._common import require_folder, warn_no_mechanism

    require_folder(args.output, "-o/--output")
    d = load_one(args.design)
    warn_no_mechanism(d, "the mesh shows")
    theta = theta_value(args.theta, d)
    L = None if args.L is None else length_mm(args.L, "--L")
    t = None if args.thickness is None else length_mm(args.thickness, "--thickness")
    tp = None if args.panel_thickness is None else length_mm(args.panel_thickness, "--panel-thickness")

    solid = False if args.pieces else None

    def build(th):
        if args.what == "tube":
            return fm.tube_mesh(d, th, args.n_circ, args.n_axial, L=L, thickness=t, panel_thickness=tp,
                                solid=solid)
        n, m = (1, 1) if args.what == "cell" else (args.n, args.m)
        return fm.sheet_mesh(d, th, n, m, L=L, thickness=t, panel_thickness=tp, solid=solid)

    if args.output.lower().endswith(".pvd"):
        meshes = [build(float(th)) for th in np.linspace(0.0, theta, max(int(args.frames), 2))]
        path = fm.write_series(meshes, args.output)
        msh = meshes[-1]
    else:
        msh = build(theta)
        path = fm.write_mesh(msh, args.output)
    pieces = int(len(np.unique(msh.piece)))
    one = bool(msh.meta.get("solid"))
    closed = fm.closed_pieces(msh) if t is not None and not one else 0
    read = fm.reader_view(msh)  # what trimesh, slicers and viewers find: equal coordinates merged
    info = {"file": str(path), "design": d.label(), "what": args.what, "theta": theta,
            "points": msh.n_points, "triangles": int(len(msh.triangles)), "pieces": pieces,
            "closed_pieces": closed, "solid": one, "watertight": read.watertight,
            "bodies": read.bodies, "closed_bodies": read.closed_bodies,
            "winding_consistent": read.winding_consistent, "nonmanifold_edges": read.nonmanifold_edges,
            "merged_points": read.points}
    if args.json:
        print(json.dumps(info))
    else:
        print(f"wrote {path}: {info['points']} points, {info['triangles']} triangles at theta = {theta:.4f} rad"
              + _note(read, t, one, pieces, closed, why_not_one=not args.pieces and tp in (None, t)))
    return 0


def _note(read, t, one: bool, pieces: int, closed: int, *, why_not_one: bool) -> str:
    """The summary of what a reader finds in the file (equal coordinates merged, as trimesh,
    slicers and viewers do): bodies, closed ones, winding, edges of three or more faces."""
    if one and read.watertight and read.bodies == read.closed_bodies == 1:
        return " (one closed solid: watertight)"
    bodies = "one body" if read.bodies == 1 else f"{read.bodies} bodies"
    many = (f", {read.nonmanifold_edges} non-manifold edges (3 or more faces: pieces touching there)"
            if read.nonmanifold_edges else "")
    if t is None:
        wound = "consistently wound" if read.winding_consistent else "winding not consistent"
        return f" (read with equal points merged: {read.points} points, {bodies}, {wound}{many})"
    why = ": pieces lie on each other at this theta" if why_not_one else ""
    return (f" ({closed} of {pieces} pieces closed solids as built; read with equal points merged they make "
            f"{bodies}, {read.closed_bodies} of them closed solids{many}: not one watertight solid{why})")
