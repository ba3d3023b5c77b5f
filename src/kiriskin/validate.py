"""The input boundary: checks every value read from a file or typed on the command line.

Readers (:mod:`kiriskin.designio`, :mod:`kiriskin.lab`, :mod:`kiriskin.maps.spec`,
``kiriskin truss``) decode their files here and check each value's type, finiteness
and range before it reaches the model, so bad input gives one line naming the file,
the key (or line and column) and the value, never a Python traceback.

* **Encodings**: UTF-8 with or without a byte-order mark; UTF-16 (with a BOM, or the
  NUL-interleaved text lab instruments export without one); lab files may also be
  Windows-1252. Anything else is refused, naming the byte and its line.
* **Numbers**: booleans are not numbers (``wx = false`` is refused), integers too
  large for a float (401 digits) and non-finite floats are refused; panel sizes lie in
  :data:`LENGTH_RANGE` (``Ly = 5e-324`` is refused), normalised lengths below
  :data:`MAX_NORMALISED`.
* **JSON**: duplicated keys, ``NaN``/``Infinity`` and integers of more than
  :data:`MAX_INT_DIGITS` digits are refused.
* **Names from data** become file names only through :func:`safe_stem`.

>>> real(0.25, "wx")
0.25
>>> real(False, "wx")
Traceback (most recent call last):
...
kiriskin.errors.DesignFileError: wx must satisfy a real number (not a boolean), got False
>>> safe_stem("../evil")
'evil'
"""

from __future__ import annotations

import json
import math
import re
import sys
import tomllib
from pathlib import Path
from typing import Any, Callable

from kiriskin.errors import DesignFileError, KiriskinError, bad_value

#: Largest integer literal accepted in a data file (a float holds ~308 decimal digits).
MAX_INT_DIGITS = 300
#: Design, study and truss files larger than this are refused before they are read (bytes).
MAX_TEXT_BYTES = 64 * 2**20
#: Lab exports larger than this are refused before they are read (bytes).
MAX_LAB_BYTES = 512 * 2**20
#: Longest name read from a file (characters).
MAX_NAME_CHARS = 200
#: Smallest positive normal double: non-zero values below it (subnormals) are refused.
TINY = sys.float_info.min


# ------------------------------------------------------------------ decoding
def _line_of(raw: bytes, pos: int) -> int:
    return raw.count(b"\n", 0, pos) + 1


def _looks_utf16(raw: bytes) -> str | None:
    """``"utf-16-le"``/``"utf-16-be"`` for BOM-less UTF-16 text (ASCII with NUL bytes interleaved)."""
    head = raw[:4096]
    if len(head) < 4 or len(head) % 2:
        head = head[: len(head) - len(head) % 2]
    if len(head) < 4:
        return None
    even, odd = head[0::2], head[1::2]
    if odd.count(0) > 0.9 * len(odd) and even.count(0) < 0.1 * len(even):
        return "utf-16-le"
    if even.count(0) > 0.9 * len(even) and odd.count(0) < 0.1 * len(odd):
        return "utf-16-be"
    return None


def decode_text(raw: bytes, source: str, *, cls: type[KiriskinError] = DesignFileError,
                fallback: str | None = None) -> tuple[str, str]:
    """Decode file bytes; return ``(text, encoding)``.

    UTF-8 (a BOM is dropped), UTF-16 (BOM or NUL-interleaved), else ``fallback``
    (e.g. ``"cp1252"`` for lab exports) if given; otherwise refused with the offending
    byte and its line.

    >>> decode_text(b"\\xef\\xbb\\xbfa=1", "f.toml")
    ('a=1', 'utf-8-sig')
    >>> decode_text("x,y".encode("utf-16"), "f.csv")[0]
    'x,y'
    >>> decode_text(b"a=\\xff", "f.toml")
    Traceback (most recent call last):
    ...
    kiriskin.errors.DesignFileError: f.toml: line 1: not UTF-8 text (byte 0xff at offset 2); save the file as UTF-8
    """
    if raw.startswith(b"\xef\xbb\xbf"):
        enc = "utf-8-sig"
    elif raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        enc = "utf-16"
    else:
        enc = _looks_utf16(raw) or "utf-8"
    try:
        text = raw.decode(enc)
    except UnicodeDecodeError as exc:
        if fallback is not None and enc == "utf-8":
            try:
                text, enc = raw.decode(fallback), fallback
            except UnicodeDecodeError:
                pass
            else:
                return _no_nul(text, source, cls), enc
        b = raw[exc.start] if exc.start < len(raw) else 0
        raise cls(f"{source}: line {_line_of(raw, exc.start)}: not {enc.upper().replace('-SIG', '')} text "
                  f"(byte 0x{b:02x} at offset {exc.start}); save the file as UTF-8") from None
    return _no_nul(text, source, cls), enc


def _no_nul(text: str, source: str, cls) -> str:
    i = text.find("\x00")
    if i >= 0:
        raise cls(f"{source}: line {text.count(chr(10), 0, i) + 1}: a NUL character (a binary file, not text)")
    return text


def read_text(path: str | Path, *, cls: type[KiriskinError] = DesignFileError, what: str = "file",
              max_bytes: int = MAX_TEXT_BYTES, fallback: str | None = None) -> tuple[str, str]:
    """Read and decode a text file: ``(text, encoding)``; size checked before reading."""
    p = Path(path)
    if not p.exists():
        raise cls(f"{what} {str(p)!r} does not exist")
    if not p.is_file():
        raise cls(f"{what} {str(p)!r} is not a regular file")
    size = p.stat().st_size
    if size > max_bytes:
        raise cls(f"{p}: the file size must satisfy <= {max_bytes} bytes for a {what}, got {size}")
    return decode_text(p.read_bytes(), str(p), cls=cls, fallback=fallback)


# ------------------------------------------------------------------ parsing
def _parse_int(text: str) -> int:
    if len(text.lstrip("-")) > MAX_INT_DIGITS:
        raise _JSONValueError(f"an integer of {len(text.lstrip('-'))} digits (at most {MAX_INT_DIGITS})")
    return int(text)


def _parse_float(text: str) -> float:
    v = float(text)
    if not math.isfinite(v):
        raise _JSONValueError(f"the number {text} overflows a float")
    return v


def _parse_constant(text: str):
    raise _JSONValueError(f"{text} (JSON numbers must be finite)")


class _JSONValueError(Exception):
    pass


def _no_duplicates(pairs):
    out = {}
    for k, v in pairs:
        if k in out:
            raise _JSONValueError(f"the key {k!r} appears twice in one object")
        out[k] = v
    return out


def loads_json(text: str, source: str, *, cls: type[KiriskinError] = DesignFileError) -> Any:
    """Parse JSON strictly: no duplicated keys, no NaN/Infinity, no giant integers.

    >>> loads_json('{"a": 1, "a": 2}', "f.json")
    Traceback (most recent call last):
    ...
    kiriskin.errors.DesignFileError: f.json: not valid JSON: the key 'a' appears twice in one object
    """
    try:
        return json.loads(text, parse_int=_parse_int, parse_float=_parse_float, parse_constant=_parse_constant,
                          object_pairs_hook=_no_duplicates)
    except _JSONValueError as exc:
        raise cls(f"{source}: not valid JSON: {exc}") from None
    except json.JSONDecodeError as exc:
        raise cls(f"{source}: not valid JSON: {exc}") from None
    except (ValueError, RecursionError) as exc:  # int-string limit, nesting depth
        raise cls(f"{source}: not valid JSON: {type(exc).__name__}: {exc}") from None


def loads_toml(text: str, source: str, *, cls: type[KiriskinError] = DesignFileError) -> dict:
    """Parse TOML (duplicated keys are a TOML error); giant integers are refused later by :func:`real`."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise cls(f"{source}: not valid TOML: {exc}") from None
    except (ValueError, RecursionError) as exc:
        raise cls(f"{source}: not valid TOML: {type(exc).__name__}: {exc}") from None


def load_file(path: str | Path, *, cls: type[KiriskinError] = DesignFileError, what: str = "file") -> Any:
    """Read a ``.toml`` or ``.json`` file through the checks above."""
    p = Path(path)
    text, _ = read_text(p, cls=cls, what=what)
    if p.suffix.lower() == ".json":
        return loads_json(text, str(p), cls=cls)
    return loads_toml(text, str(p), cls=cls)


# ------------------------------------------------------------------ values
def _show(value) -> str:
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10 ** 20:
        return f"an integer of {len(str(abs(value)))} digits"
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _err(name: str, condition: str, value, cls) -> KiriskinError:
    return cls(f"{name} must satisfy {condition}, got {_show(value)}")


def real(value, name: str, *, cls: type[KiriskinError] = DesignFileError, lo: float | None = None,
         hi: float | None = None, lo_open: bool = False, normal: bool = False) -> float:
    """A finite real number from a file value (int or float, not bool or str).

    ``normal`` also refuses subnormal floats (``5e-324``); sizes are better bounded by
    ``lo``/``hi`` (:data:`LENGTH_RANGE`), which keeps every product of them finite.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        what = "a real number (not a boolean)" if isinstance(value, bool) else "a real number"
        raise _err(name, what, value, cls)
    try:
        v = float(value)
    except OverflowError:
        raise _err(name, "a real number within the float range (|x| < 1.8e308)", value, cls) from None
    if not math.isfinite(v):
        raise _err(name, "a finite number", value, cls)
    if normal and v != 0 and abs(v) < TINY:
        raise _err(name, f"0 or |x| >= {TINY:.3g} (not a subnormal float)", value, cls)
    if lo is not None and (v < lo or (lo_open and v == lo)):
        raise _err(name, f"{name} {'>' if lo_open else '>='} {lo:g}", value, cls)
    if hi is not None and v > hi:
        raise _err(name, f"{name} <= {hi:g}", value, cls)
    return v


def real_text(text: str, name: str, *, cls: type[KiriskinError] = DesignFileError, **kw) -> float:
    """A number from a text cell or a command-line word (``"0.3"``), checked like :func:`real`."""
    s = text.strip() if isinstance(text, str) else text
    try:
        v = float(s)
    except (TypeError, ValueError):
        raise _err(name, "a number", text, cls) from None
    return real(v, name, cls=cls, **kw)


def integer(value, name: str, *, cls: type[KiriskinError] = DesignFileError, lo: int | None = None,
            hi: int | None = None) -> int:
    """An integer from a file value (int, or a float with an integral value; not bool or str)."""
    if isinstance(value, float) and math.isfinite(value) and value == int(value):
        value = int(value)
    if isinstance(value, bool) or not isinstance(value, int):
        raise _err(name, "an integer", value, cls)
    if lo is not None and value < lo:
        raise _err(name, f"an integer >= {lo}", value, cls)
    if hi is not None and value > hi:
        raise _err(name, f"an integer <= {hi}", value, cls)
    return value


def string(value, name: str, *, cls: type[KiriskinError] = DesignFileError, max_chars: int = MAX_NAME_CHARS,
           printable: bool = True) -> str:
    """A string of at most ``max_chars`` characters (no control characters if ``printable``)."""
    if not isinstance(value, str):
        raise _err(name, "a string", value, cls)
    if len(value) > max_chars:
        raise _err(name, f"a string of at most {max_chars} characters", value, cls)
    if printable and any(not ch.isprintable() for ch in value):
        raise _err(name, "printable text (no control characters or line breaks)", value, cls)
    return value


def sequence(value, name: str, *, n: int | None = None, cls: type[KiriskinError] = DesignFileError,
             max_len: int | None = None) -> list:
    """A list (array) of ``n`` items (any length if ``n`` is None, up to ``max_len``)."""
    if not isinstance(value, (list, tuple)):
        raise _err(name, f"an array of {n} values" if n else "an array", value, cls)
    if n is not None and len(value) != n:
        raise _err(name, f"an array of {n} values", value, cls)
    if max_len is not None and len(value) > max_len:
        raise _err(name, f"an array of at most {max_len} values", f"{len(value)} values")
    return list(value)


def reals(value, name: str, *, n: int | None = None, cls: type[KiriskinError] = DesignFileError,
          **kw) -> tuple[float, ...]:
    """A list of ``n`` reals, each checked by :func:`real` (named ``name[i]``, 1-based)."""
    return tuple(real(v, f"{name}[{i + 1}]", cls=cls, **kw)
                 for i, v in enumerate(sequence(value, name, n=n, cls=cls)))


# ------------------------------------------------------------------ designs
#: Panel sizes outside this range make products of lengths over- or underflow.
LENGTH_RANGE = (1e-9, 1e9)
#: Largest normalised length (w/L, l/L) accepted from a file.
MAX_NORMALISED = 1e6


def check_design_mapping(data: dict, source: str) -> dict:
    """Type-check the values of a design mapping (keys already checked); return the kwargs.

    Returns the mapping with values converted (floats, tuples), ready for
    :class:`kiriskin.design.Design`; range conditions of the model (``l > 0``,
    ``0 < lam < pi/2`` …) are left to the model.
    """
    c = DesignFileError
    q = lambda k: f"{source}: {k}"  # noqa: E731
    out: dict[str, Any] = {}
    out["family"] = string(data["family"], q("family"), cls=c)
    for k in ("wx", "wy"):
        out[k] = real(data[k], q(k), cls=c, hi=MAX_NORMALISED)
    out["l"] = reals(data["l"], q("l"), n=4, cls=c, hi=MAX_NORMALISED)
    out["lam"] = reals(data["lam"], q("lam"), n=4, cls=c)
    for k in ("Lx", "Ly"):
        if k in data:
            out[k] = real(data[k], q(k), cls=c, lo=LENGTH_RANGE[0], hi=LENGTH_RANGE[1])
    if "unit" in data:
        out["unit"] = string(data["unit"], q("unit"), cls=c)
    if "popup" in data:
        out["popup"] = tuple(integer(v, f"{q('popup')}[{i + 1}]", cls=c, lo=-1, hi=1)
                             for i, v in enumerate(sequence(data["popup"], q("popup"), n=8, cls=c)))
    if "name" in data:
        out["name"] = string(data["name"], q("name"), cls=c)
    if "description" in data:
        out["description"] = string(data["description"], q("description"), cls=c, max_chars=10_000,
                                    printable=False)
    return out


# ------------------------------------------------------------------ names and paths
_UNSAFE = re.compile(r"[^A-Za-z0-9._+-]+")


def safe_stem(name: str, default: str = "design", max_chars: int = 80) -> str:
    """A file-name stem from a name read from data: no separators, no leading dots.

    Characters other than letters, digits and ``._+-`` become ``_``; path separators
    cannot survive, so the result never leaves the folder it is joined to.

    >>> safe_stem("SN"), safe_stem("../../etc/passwd"), safe_stem("a b/c"), safe_stem("..")
    ('SN', 'etc_passwd', 'a_b_c', 'design')
    """
    s = _UNSAFE.sub("_", str(name)).strip("._") or default
    s = re.sub(r"_+", "_", s)[:max_chars].strip("._")
    return s or default


def call_checked(fn: Callable, source: str, *, cls: type[KiriskinError]):
    """Run ``fn()``; a TypeError/ValueError/OverflowError from a model constructor becomes ``cls``.

    For the last line of defence behind the schema checks: the message still names the
    file, and no traceback reaches the user.
    """
    try:
        return fn()
    except KiriskinError:
        raise
    except (TypeError, ValueError, OverflowError, IndexError, KeyError) as exc:
        raise cls(f"{source}: {type(exc).__name__}: {exc}") from None


__all__ = ["MAX_INT_DIGITS", "MAX_TEXT_BYTES", "MAX_LAB_BYTES", "LENGTH_RANGE", "decode_text", "read_text",
           "loads_json", "loads_toml", "load_file", "real", "real_text", "integer", "string", "sequence",
           "reals", "check_design_mapping", "safe_stem", "call_checked", "bad_value"]


# ------------------------------------------------------------------ studies
def check_study_mapping(data, source: str, *, cls: type[KiriskinError]) -> None:
    """Type-check a study table (TOML) before :meth:`kiriskin.maps.spec.Study.from_dict` builds it.

    Checks what the model cannot word well: ``num = "ten"``, ``values = ["a", 0.2]``,
    a boolean or giant integer where a number belongs, a table where a string belongs.
    Names, ranges and ties are left to the model (it names them).
    """
    if not isinstance(data, dict):
        raise cls(f"{source}: a study must be a table of keys, got {type(data).__name__}")
    for k in ("name", "description", "evaluator"):
        if k in data:
            string(data[k], f"{source}: {k}", cls=cls, max_chars=10_000 if k == "description" else MAX_NAME_CHARS,
                   printable=k != "description")
    if "base" in data and not isinstance(data["base"], (str, dict)):
        raise _err(f"{source}: base", "a catalogue name or a [base] table", data["base"], cls)
    if "evaluator_options" in data:
        if not isinstance(data["evaluator_options"], dict):
            raise _err(f"{source}: evaluator_options", "a table {name = \"value\"}", data["evaluator_options"], cls)
        for k, v in data["evaluator_options"].items():
            string(v, f"{source}: evaluator_options.{k}", cls=cls, max_chars=MAX_NAME_CHARS)
    if "derived" in data:
        if not isinstance(data["derived"], dict):
            raise _err(f"{source}: derived", "a table {name = \"expression\"}", data["derived"], cls)
        for k, v in data["derived"].items():
            string(v, f"{source}: derived.{k}", cls=cls, max_chars=1000)
    if "markers" in data:
        for i, m in enumerate(sequence(data["markers"], f"{source}: markers", cls=cls, max_len=1000)):
            string(m, f"{source}: markers[{i + 1}]", cls=cls)
    if "sampling" in data:
        s = data["sampling"]
        if not isinstance(s, dict):
            raise _err(f"{source}: sampling", "a [sampling] table", s, cls)
        if "method" in s:
            string(s["method"], f"{source}: sampling.method", cls=cls)
        if "n" in s:
            integer(s["n"], f"{source}: sampling.n", cls=cls, lo=1)
        if "seed" in s:
            integer(s["seed"], f"{source}: sampling.seed", cls=cls, lo=-(2**63), hi=2**63 - 1)
    from kiriskin import limits

    max_points = limits.get("points")
    if "sampling" in data and "n" in data["sampling"] and data["sampling"]["n"] > max_points:
        limits.check("points", data["sampling"]["n"], f"{source}: sampling.n")
    axes = data.get("axis", [])
    if not isinstance(axes, list):
        raise _err(f"{source}: axis", "an array of tables ([[axis]])", axes, cls)
    total = 1
    for i, ax in enumerate(axes):
        where = f"{source}: axis[{i + 1}]"
        if not isinstance(ax, dict):
            raise _err(where, "a table ([[axis]])", ax, cls)
        if "params" in ax:
            p = ax["params"]
            if isinstance(p, list):
                for j, v in enumerate(p):
                    string(v, f"{where}.params[{j + 1}]", cls=cls)
            else:
                string(p, f"{where}.params", cls=cls)
        for k in ("start", "stop", "low", "high"):
            if k in ax:
                real(ax[k], f"{where}.{k}", cls=cls, lo=-MAX_NORMALISED, hi=MAX_NORMALISED)
        if "num" in ax:
            total *= integer(ax["num"], f"{where}.num", cls=cls, lo=1)
        if "values" in ax:
            sequence(ax["values"], f"{where}.values", cls=cls, max_len=max_points)
            total *= len(reals(ax["values"], f"{where}.values", cls=cls, lo=-MAX_NORMALISED, hi=MAX_NORMALISED))
    if "sampling" not in data and total > max_points:  # checked before any grid is allocated
        limits.check("points", total, f"{source}: the number of grid points (product of the axes' num)")


# ------------------------------------------------------------------ truss frameworks
#: Largest coordinate accepted in a framework file (|x|): beyond it, squared bar lengths overflow.
MAX_COORDINATE = 1e9


def check_truss_mapping(data, source: str, *, cls: type[KiriskinError]) -> None:
    """Type-check a ``kiriskin truss`` JSON object before the framework is built.

    Catches a string coordinate, ``"bars": null``, a coordinate ``1e308`` (its squares
    overflow), booleans for integers; the framework itself checks indices and shapes.
    """
    from kiriskin import limits

    if not isinstance(data, dict):
        raise cls(f"{source}: a framework must be a JSON object, got {type(data).__name__}")
    for key in ("nodes", "bars", "fixed"):
        if key in data and not isinstance(data[key], list):
            raise _err(f"{source}: {key}", "an array", data[key], cls)
    nodes = data.get("nodes", [])
    limits.check("elements", len(nodes) + len(data.get("bars", [])), f"{source}: the number of nodes and bars")
    for i, node in enumerate(nodes):
        if not isinstance(node, list):
            raise _err(f"{source}: nodes[{i}]", "an array of coordinates", node, cls)
        for j, v in enumerate(node):
            real(v, f"{source}: nodes[{i}][{j}]", cls=cls, lo=-MAX_COORDINATE, hi=MAX_COORDINATE)
    for i, bar in enumerate(data.get("bars", [])):
        if not isinstance(bar, list):
            raise _err(f"{source}: bars[{i}]", "an array [i, j] or [i, j, [offsets]]", bar, cls)
        for j, v in enumerate(bar[:2]):
            integer(v, f"{source}: bars[{i}][{j}]", cls=cls, lo=0, hi=len(nodes) - 1 if nodes else 0)
        if len(bar) == 3:
            for j, v in enumerate(sequence(bar[2], f"{source}: bars[{i}][2]", cls=cls, max_len=3)):
                integer(v, f"{source}: bars[{i}][2][{j}]", cls=cls, lo=-1000, hi=1000)
    for i, f in enumerate(data.get("fixed", [])):
        for j, v in enumerate(sequence(f, f"{source}: fixed[{i}]", n=2, cls=cls)):
            integer(v, f"{source}: fixed[{i}][{j}]", cls=cls, lo=0)
    if "name" in data:
        string(data["name"], f"{source}: name", cls=cls)
    per = data.get("periodic")
    if per is not None:
        if not isinstance(per, dict):
            raise _err(f"{source}: periodic", 'an object {"lattice": [[...], ...]}', per, cls)
        lat = per.get("lattice")
        for i, vec in enumerate(sequence(lat, f"{source}: periodic.lattice", cls=cls, max_len=3)):
            reals(vec, f"{source}: periodic.lattice[{i}]", cls=cls, lo=-MAX_COORDINATE, hi=MAX_COORDINATE)
        if "variable_cell" in per and not isinstance(per["variable_cell"], bool):
            raise _err(f"{source}: periodic.variable_cell", "true or false", per["variable_cell"], cls)
        if "strain" in per:
            string(per["strain"], f"{source}: periodic.strain", cls=cls)
