"""Preset files: a :class:`~kiriskin.sim.calibration.Preset` as TOML, written and read back.

``kiriskin calibrate --preset-out FILE.toml`` writes the calibrated skin here;
``kiriskin simulate|buckle|fe|compare|friction --preset FILE.toml`` read it (:func:`read_preset`).
The file has the preset's ``name``, ``L`` (mm) and ``tube_section``, and the tables
``[material]`` (:class:`~kiriskin.specimen.Material`), ``[model]``
(:class:`~kiriskin.sim.calibration.BarHinge`) and, for a fabricated tube, ``[compliance]``
(:class:`~kiriskin.specimen.Compliance`). A ``[calibration]`` table (what was fitted to which
data) is kept as a record and not read into the preset. A key the preset does not have is an
error naming it; every value is validated by the objects it goes into. A key left out keeps the
value of the named kind of skin the material makes (:data:`~kiriskin.sim.calibration.PETG_PANELS`
with stiffening panels, :data:`~kiriskin.sim.calibration.PETG_NO_PANELS` without), so a file of one
line under ``[model]`` changes that one thing.

>>> from kiriskin.sim.calibration import PETG_SPECIMEN
>>> p = PETG_SPECIMEN.with_(fold_k=0.0123)
>>> back = preset_from_toml(preset_to_toml(p))
>>> back == p, back.model.fold_k
(True, 0.0123)
>>> q = preset_from_toml("[model]\\ncrease_k = 0.01917\\n")
>>> q.model == PETG_PANELS.model.with_(crease_k=0.01917)
True
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import fields, replace
from pathlib import Path

from kiriskin.errors import DesignFileError
from kiriskin.fileio import atomic_open
from kiriskin.sim.calibration import PETG_NO_PANELS, PETG_PANELS, BarHinge, Preset
from kiriskin.specimen.material import Compliance, Material

#: The top-level keys of a preset file (beside its tables).
TOP_KEYS: tuple[str, ...] = ("name", "L", "tube_section")
#: The tables of a preset file and the object each one makes (``calibration`` is a record only).
TABLES: dict[str, type] = {"material": Material, "model": BarHinge, "compliance": Compliance}
#: A table of the file that is kept as a record and not read.
RECORD_TABLE: str = "calibration"


def _table(obj) -> dict:
    out = {}
    for f in fields(obj):
        v = getattr(obj, f.name)
        if v is None:  # TOML has no null: an absent key is the field's None (fold_k, panel_thickness)
            continue
        out[f.name] = list(v) if isinstance(v, tuple) else v
    return out


def preset_to_toml(preset: Preset, record: dict | None = None) -> str:
    """The preset as TOML text; ``record`` (a dict of plain values) goes into ``[calibration]``."""
    import tomli_w

    data: dict = {"name": preset.name, "L": float(preset.L), "tube_section": preset.tube_section,
                  "material": _table(preset.material), "model": _table(preset.model)}
    if preset.compliance is not None:
        data["compliance"] = _table(preset.compliance)
    if record:
        data[RECORD_TABLE] = _plain(record)
    head = "# kiriskin preset: read it with --preset FILE (kiriskin.sim.presetio)\n"
    return head + tomli_w.dumps(data)


def _plain(v):
    """``v`` with tuples as lists and non-finite floats as strings (TOML has floats but kiriskin's
    readers expect finite ones), numpy scalars as Python values."""
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in v.items() if x is not None}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v if x is not None]
    if hasattr(v, "item") and not isinstance(v, (str, bytes)):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return str(v)
    if isinstance(v, Path):
        return str(v)
    return v


def write_preset(preset: Preset, path: str | Path, record: dict | None = None) -> Path:
    """Write the preset to ``path`` (atomically: a temporary file renamed)."""
    with atomic_open(path, encoding="utf-8") as fh:
        fh.write(preset_to_toml(preset, record))
    return Path(path)


def _make(cls, key: str, table, source: str, base=None):
    """The object of a table: ``base`` (or the class's defaults) with the table's keys put in."""
    if not isinstance(table, dict):
        raise DesignFileError(f"{source}: [{key}] must be a table, got {table!r}")
    known = {f.name for f in fields(cls)}
    for k in table:
        if k not in known:
            raise DesignFileError(f"{source}: [{key}] has no key {k!r} (known: {', '.join(sorted(known))})")
    values = {k: tuple(v) if isinstance(v, list) else v for k, v in table.items()}
    try:
        return replace(base, **values) if base is not None else cls(**values)
    except TypeError as exc:
        raise DesignFileError(f"{source}: [{key}]: {exc}") from None


def preset_from_toml(text: str, source: str = "preset") -> Preset:
    """The preset of a preset file's text (``source`` names it in errors)."""
    from kiriskin.errors import KiriskinError

    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise DesignFileError(f"{source}: not TOML ({exc})") from None
    for k in data:
        if k not in TOP_KEYS and k not in TABLES and k != RECORD_TABLE:
            raise DesignFileError(f"{source}: a preset file has no key {k!r} "
                                  f"(known: {', '.join(TOP_KEYS + tuple(TABLES) + (RECORD_TABLE,))})")
    if "model" not in data:
        raise DesignFileError(f"{source}: a preset file needs a [model] table (the bar-and-hinge model)")
    try:
        material = _make(Material, "material", data["material"], source) if "material" in data else Material()
        kind = PETG_PANELS if material.has_panels else PETG_NO_PANELS  # what a key left out keeps
        model = _make(BarHinge, "model", data["model"], source, base=kind.model)
        compliance = _make(Compliance, "compliance", data["compliance"], source) if "compliance" in data else None
        top = {k: data[k] for k in TOP_KEYS if k in data}
        top.setdefault("tube_section", kind.tube_section)
        return Preset(top.pop("name", Path(source).stem), material, model, compliance=compliance, **top)
    except DesignFileError:
        raise
    except KiriskinError as exc:
        raise DesignFileError(f"{source}: {exc}") from None


def read_preset(path: str | Path) -> Preset:
    """The preset of the file at ``path``."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise DesignFileError(f"{p}: cannot read the preset file ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise DesignFileError(f"{p}: not UTF-8 text at byte {exc.start} (a preset file is TOML)") from None
    return preset_from_toml(text, str(p))
