"""Saving matplotlib figures: atomically, and with a PDF beside every PNG/SVG while a report is written.

Every figure kiriskin writes goes through :func:`save_figure` (the format from each path's suffix,
``.png``, ``.svg``, ``.pdf`` or ``.gif`` for a still). Inside :func:`pdf_beside` — the demo runs its
steps inside it — each PNG/SVG also gets a vector PDF of the same figure next to it, with the same
stem (``designs/SN.png`` → ``designs/SN.pdf``), which the report links; outside it only the paths
asked for are written.

>>> import tempfile, pathlib
>>> from matplotlib.figure import Figure
>>> fig = Figure(); _ = fig.add_subplot().plot([0, 1], [1, 0])
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> with pdf_beside():
...     _ = save_figure(fig, d / "line.png", dpi=50)
>>> sorted(p.name for p in d.iterdir())
['line.pdf', 'line.png']
"""

from __future__ import annotations

import contextlib
import contextvars
from pathlib import Path
from typing import Iterator, Sequence

from kiriskin.errors import KiriskinError, bad_value
from kiriskin.fileio import atomic_path

#: The formats :func:`save_figure` writes, by suffix.
FORMATS: tuple[str, ...] = ("png", "svg", "pdf")
#: Formats that get a PDF beside them inside :func:`pdf_beside`.
PDF_BESIDE: tuple[str, ...] = ("png", "svg")

_beside: contextvars.ContextVar[bool] = contextvars.ContextVar("kiriskin_pdf_beside", default=False)


@contextlib.contextmanager
def pdf_beside(enabled: bool = True) -> Iterator[None]:
    """Within the block, every PNG/SVG :func:`save_figure` writes also gets a PDF of the same stem."""
    token = _beside.set(bool(enabled))
    try:
        yield
    finally:
        _beside.reset(token)


def pdf_beside_enabled() -> bool:
    """Whether figures are being saved with a PDF beside them (:func:`pdf_beside`)."""
    return _beside.get()


def save_figure(fig, path: str | Path | Sequence[str | Path], *, dpi: float | None = None,
                format: str | None = None, **savefig) -> list[Path]:  # noqa: A002 (matplotlib's name)
    """Save ``fig`` atomically to ``path`` (one path or several; the format from each suffix, or
    ``format`` for every path), plus, inside :func:`pdf_beside`, a PDF beside each PNG/SVG that is
    not asked for already. ``dpi`` and the other keywords go to ``Figure.savefig``
    (``bbox_inches`` …). Returns the files written."""
    paths = [Path(path)] if isinstance(path, (str, Path)) else [Path(p) for p in path]
    fmt = {p: (format or p.suffix.lstrip(".")).lower() for p in paths}
    for p in paths:
        if fmt[p] not in FORMATS:
            raise bad_value("figure path", "'ends in .png, .pdf or .svg'", str(p), KiriskinError)
    if _beside.get():
        asked = {p for p in paths if fmt[p] == "pdf"}
        extra = [q for q in dict.fromkeys(p.with_suffix(".pdf") for p in paths if fmt[p] in PDF_BESIDE)
                 if q not in asked]
        fmt.update({q: "pdf" for q in extra})
        paths += extra
    for p in paths:
        with atomic_path(p) as tmp:
            fig.savefig(tmp, format=fmt[p], dpi=dpi, **savefig)
    return paths
