"""kiriskin.fe: shell finite-element models of kirigami skins, solved with CalculiX (``ccx``).

A separate subpackage: the rest of kiriskin never imports it (but :mod:`kiriskin.compare` and the
CLI). It reads the flat geometry from :mod:`kiriskin.geometry` and the specimen and its material
from :mod:`kiriskin.specimen`, never from :mod:`kiriskin.sim`;
it writes Abaqus-style ``.inp`` decks that CalculiX 2.20 runs, runs ``ccx`` and reads its
``.dat`` / ``.frd`` results back.

Layers (one module per concept; imports point one way)::

    backend              run(specimen, loading, shell=Shell(), ccx=Ccx()): the one entry from kiriskin.specimen
    runner               Ccx (how ccx runs); find and run ccx: threads, progress bar, failures -> CalculixError
    results              readers of the .dat tables and the ASCII .frd file
    deck                 the shell model (nodes, S6 elements, sections, equations) and its .inp text
    mesh                 conforming S6 triangle meshes of convex polygons (own mesher)
    validation           strips and struts with closed-form answers (elastica, Euler)
    pieces               Shell (the discretisation); the panels', flaps' and crease strips' pieces and sections
    build                the one builder: the pieces over the specimen's topology -> FEModel
                         (the periodic cell is the 1 x 1 layout)
    cell                 the cell's periodic ties through two macro-strain nodes, its folded seed
    layout               a sheet's grips; a tube wrapped, its seam copies merged, its cap sets
    analysis             the cell's stretch (NLGEOM), buckling imperfection in two passes, dynamic
                         fallback; the observables of ``kiriskin simulate``; FEResult
    layout_run           sheets pulled at their end pivots, tubes between their caps; observables
    vtk                  VTU / PVD output for ParaView (meshio, the ``fab`` extra)
    crease               the perforated crease's moment-rotation law: plate-theory bracket, CalculiX virtual test

Units: mm, N, MPa, as in :mod:`kiriskin.sim`. See ``docs/fe.md``.
"""


def __getattr__(name: str):
    # the backend's one entry (kiriskin.fe.backend) and its two option objects, imported when first asked for
    if name == "run":
        from kiriskin.fe.backend import run

        return run
    if name == "Shell":
        from kiriskin.fe.pieces import Shell

        return Shell
    if name == "Ccx":
        from kiriskin.fe.runner import Ccx

        return Ccx
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
