"""The one translator from command-line flags to what the library runs.

Every command that builds a specimen — ``simulate``, ``buckle``, ``fe``, ``compare`` — turns its
flags into a :class:`~kiriskin.specimen.Specimen` (:func:`specimen_of`: the layout, the material,
a fabricated tube's compliance), a loading (:func:`loading_of`), a
:class:`~kiriskin.sim.stepping.Stepping` (:func:`stepping_of`) and, for the bar-and-hinge model,
its preset (:func:`preset_of`) here, so that a tube built from Python with the same objects is
the command line's tube. Flags a command does not have read as absent.
"""

from __future__ import annotations


def _get(args, name: str, default=None):
    return getattr(args, name, default)


#: The flags of a fabricated tube's compliance, in the order they are named.
COMPLIANCE_FLAGS = (("--rigid-specimen", "rigid_specimen"), ("--end-strip", "end_strip"),
                    ("--tape-band", "tape_band"), ("--crease-factor", "crease_factor"))


def compliance_flags(args) -> list[str]:
    """The compliance flags given."""
    return [flag for flag, dest in COMPLIANCE_FLAGS if _get(args, dest) not in (None, False)]


def add_preset_argument(p) -> None:
    """The ``--preset FILE.toml`` flag of the commands that build a specimen."""
    p.add_argument("--preset", default=None, metavar="FILE.toml",
                   help="a preset file (kiriskin calibrate --preset-out): its material, a tube's compliance and "
                        "the bar-and-hinge model (fold stiffness ...) replace the defaults; flags still apply")


def preset_file_of(args):
    """The :class:`~kiriskin.sim.calibration.Preset` of ``--preset FILE`` (read once), or ``None``."""
    path = _get(args, "preset")
    if not path:
        return None
    loaded = _get(args, "_preset_file")
    if loaded is None or loaded[0] != path:
        from kiriskin.sim.presetio import read_preset

        loaded = (path, read_preset(path))
        setattr(args, "_preset_file", loaded)
    return loaded[1]


def material_of(args):
    """PETG with stiffening panels, or the thin substrate alone (``--no-panels``); a preset file's
    material (``--preset``), which ``--no-panels`` must agree with."""
    from kiriskin.errors import DesignError
    from kiriskin.specimen import PETG, PETG_THIN

    file = preset_file_of(args)
    if file is not None:
        if _get(args, "no_panels") and file.material.has_panels:
            raise DesignError(f"--no-panels with --preset {args.preset}, whose material has stiffening panels")
        return file.material
    return PETG_THIN if _get(args, "no_panels") else PETG


def layout_of(args):
    """``--cell``, ``--sheet N M`` or ``--tube`` (``--axial``/``--circ`` or ``--tube-cells N M``, ``--ends``,
    ``--section``)."""
    from kiriskin.specimen import Cell, Sheet, Tube

    if _get(args, "sheet"):
        return Sheet(*args.sheet)
    if not _get(args, "tube"):
        return Cell()
    n, m = _get(args, "tube_cells") or (_get(args, "axial", 5), _get(args, "circ", 4))
    file = preset_file_of(args)
    section = _get(args, "section") or (None if file is None else file.tube_section)
    return Tube(n, m, ends=_get(args, "ends") or "hinged", section=section)


def compliance_of(args, layout, material):
    """A tube with panels is the paper's specimen (:class:`~kiriskin.specimen.Compliance` defaults) with
    the flags put in: ``--rigid-specimen`` first, then each compliance; ``--ends clamped`` has no
    elastic strip unless ``--end-strip`` is given; ``--subdivide R > 1`` alone: the rigid specimen.
    Anything else has none (the flags are refused there by name)."""
    from kiriskin.errors import DesignError
    from kiriskin.specimen import Compliance

    given = compliance_flags(args)
    if layout.kind != "tube" or not material.has_panels:
        if given:
            raise DesignError("--rigid-specimen, --end-strip, --tape-band and --crease-factor apply to --tube with "
                              f"panels only (given: {', '.join(given)})")
        return None
    sub = _get(args, "subdivide")
    plates = sub is not None and sub > 1  # plate meshes: no specimen compliance
    file = preset_file_of(args)
    fabricated = file.compliance if file is not None and file.compliance is not None else Compliance()
    base = Compliance.rigid() if _get(args, "rigid_specimen") or (plates and not given) else fabricated
    strip = args.end_strip if _get(args, "end_strip") is not None else \
        (0.0 if layout.ends == "clamped" else base.end_strip)
    tape = base.tape_band if _get(args, "tape_band") is None else args.tape_band
    crease = base.crease_factor if _get(args, "crease_factor") is None else args.crease_factor
    return Compliance(end_strip=strip, tape_band=tape, crease_factor=crease)


def specimen_of(args, design, *, fabricated: bool = True, imperfection: float | None = None):
    """The :class:`~kiriskin.specimen.Specimen` the flags describe. ``fabricated``: a tube with panels
    is the fabricated specimen (:func:`compliance_of`; ``simulate``); ``False``: rigidly bonded (the
    commands without compliance flags: ``buckle``, ``fe``, ``compare``). ``imperfection``: the
    reference shape's size (default the specimen's). ``--preset FILE`` gives the material, the size, a
    tube's section and a fabricated tube's compliance (each flag still applies over it)."""
    from kiriskin.specimen import Specimen

    layout, material = layout_of(args), material_of(args)
    compliance = compliance_of(args, layout, material) if fabricated else None
    kw = {} if imperfection is None else {"imperfection": imperfection}
    file = preset_file_of(args)
    if file is not None:
        kw["size"] = file.L
    return Specimen(design, layout, material=material, compliance=compliance, **kw)


def model_of(args, specimen):
    """The bar-and-hinge model (:class:`~kiriskin.sim.calibration.BarHinge`) of :func:`preset_of`."""
    return preset_of(args, specimen).model


def preset_of(args, specimen):
    """The bar-and-hinge preset of the specimen (:func:`kiriskin.sim.backend.preset_for`; with
    ``--preset FILE``, the file's model) with ``--fold-k``, ``--ridge-ratio`` and, for sheets and tubes,
    ``--subdivide`` put in its model (a
    sheet's default is N5B8 panels)."""
    from kiriskin.sim.backend import preset_for

    file = preset_file_of(args)
    preset = preset_for(specimen, None if file is None else file.model).overridden(
        fold_k=_get(args, "fold_k"), ridge_ratio=_get(args, "ridge_ratio"))
    sub = _get(args, "subdivide")
    if specimen.layout.kind == "sheet":
        return preset.with_(subdivide=sub or 1)
    return preset.overridden(subdivide=sub) if specimen.layout.kind == "tube" else preset


def stepping_of(args):
    """``--increments``, ``--arc-length``, ``--branch`` (Newton: past a bifurcation, the primary or the
    stable branch) and, for tubes, ``--snap`` (never with the arc-length method; unset: the tube's model
    decides)."""
    from kiriskin.sim.stepping import ANALYSIS

    from kiriskin.errors import DesignError

    arc = bool(_get(args, "arc_length"))
    snap = _get(args, "snap")
    branch = _get(args, "branch") or "primary"
    if arc and branch != "primary":
        raise DesignError("--branch stable follows Newton's path (displacement control), not --arc-length")
    return ANALYSIS.with_(increments=_get(args, "increments") or ANALYSIS.increments,
                          control="arc-length" if arc else "displacement",
                          snap=None if snap is None else bool(snap) and not arc, branch=branch)


#: A tube's pull when none is given (mm): the paper's 2 cm.
DEFAULT_PULL_MM: float = 20.0


def loading_of(args, layout):
    """``--displacement`` (a pull), else ``--strain`` (a stretch; a tube: its 2 cm pull unless a strain is
    given)."""
    from kiriskin.specimen import Pull, Stretch

    disp, strain = _get(args, "displacement"), _get(args, "strain")
    if disp is not None:
        return Pull(disp)
    if layout.kind == "tube" and strain is None:
        return Pull(DEFAULT_PULL_MM)
    return Stretch(eps_end=strain)
