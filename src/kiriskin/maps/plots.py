"""Paper-style design maps (paper Fig. 6 and Fig. 11) from a map Dataset.

One panel per quantity over two swept parameters; inadmissible points black,
undefined values (no positive εx, no mechanism, ``ν`` with ``εx = 0``) grey; ``ν``,
``εy`` and the derived asymmetries on a diverging colour map centred at 0; colour bars
labelled with the quantity and its units. With four swept parameters the map is
nested (boxes of boxes): the outer two parameters choose the box, the inner two vary
inside it. Markers show chosen designs (catalogue names or :class:`Design` objects)
where they lie in the plotted plane. Uses ``matplotlib.figure.Figure`` (no pyplot
state, no global backend change).
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from kiriskin import catalogue
from kiriskin.design import Design
from kiriskin.errors import KiriskinError
from kiriskin.maps.spec import PARAM_INFO, SAMPLE_DIM, base_values

DEFAULT_QUANTITIES = ("eps_x", "eps_y", "nu", "h1", "h2", "h3", "h4", "A1", "A2", "A3", "A4")
DIVERGING = ("nu", "eps_y", "asym_A", "asym_h")
UNDEFINED_GREY = "0.62"
#: Colours of categorical (flag) variables by meaning; paper Fig. 11 for the verdicts.
FLAG_COLOURS = {"none": "white", "infinitesimal": "#f4a6c0", "finite": "#8b0000", "undetermined": "0.62",
                "inadmissible": "black"}


def _flags(da):
    """Colour map, norm, ticks and names of a categorical variable (``flag_values`` attrs)."""
    from matplotlib import colors

    values = da.attrs.get("flag_values")
    if values is None:
        return None
    values = [int(v) for v in np.atleast_1d(values)]
    names = str(da.attrs.get("flag_meanings", "")).split()
    if len(names) != len(values):
        names = [str(v) for v in values]
    order = np.argsort(values)
    vals = [values[i] for i in order]
    names = [names[i] for i in order]
    cmap = colors.ListedColormap([FLAG_COLOURS.get(n, f"C{i}") for i, n in enumerate(names)])
    bounds = [v - 0.5 for v in vals] + [vals[-1] + 0.5]
    return cmap.with_extremes(bad=UNDEFINED_GREY), colors.BoundaryNorm(bounds, cmap.N), vals, names


def _label(ds, name: str) -> str:
    a = ds[name].attrs
    sym = a.get("symbol") or name
    units = a.get("units", "1")
    return f"{sym} [{'–' if units == '1' else units}]"


def _axis_label(ds, dim: str) -> str:
    info = PARAM_INFO.get(dim, {"symbol": dim, "units": "1"})
    tie = ds[dim].attrs.get("tie") if dim in ds.coords else None
    sym = info["symbol"] if not tie else " = ".join(PARAM_INFO[p]["symbol"] for p in tie.split(" = "))
    return f"{sym} [{'rad' if info['units'] == 'rad' else '–'}]"


#: ν is coloured on ± this percentile of |ν| over a panel's defined points (symmetric about 0): ν
#: diverges where εx → 0, and a range reaching those values (−20 …) leaves the bulk of the panel white.
#: The larger |ν| take the end colours (arrows on the colour bar).
NU_RANGE_PERCENTILE = 85.0


def _norm(name: str, vals: np.ndarray, diverging: Sequence[str]):
    from matplotlib import colors

    finite = vals[np.isfinite(vals)]
    if finite.size == 0:
        return colors.Normalize(0, 1)
    lo, hi = float(finite.min()), float(finite.max())
    if name == "nu":  # robust and symmetric: see NU_RANGE_PERCENTILE
        return colors.CenteredNorm(0.0, max(float(np.percentile(np.abs(finite), NU_RANGE_PERCENTILE)), 1e-12))
    if name in diverging:
        m = max(abs(lo), abs(hi), 1e-12)
        return colors.TwoSlopeNorm(0.0, -m if lo >= 0 else lo, m if hi <= 0 else hi) if lo < 0 < hi \
            else colors.CenteredNorm(0.0, m)
    if hi <= lo:
        hi = lo + 1e-12
    return colors.Normalize(lo, hi)


def _extend(vals: np.ndarray, norm) -> str:
    """The colour bar's arrows: the ends beyond which some of ``vals`` lie (their colours clipped)."""
    finite = vals[np.isfinite(vals)]
    if finite.size == 0 or norm.vmin is None:
        return "neither"
    below, above = bool(finite.min() < norm.vmin), bool(finite.max() > norm.vmax)
    return {(True, True): "both", (True, False): "min", (False, True): "max"}.get((below, above), "neither")


def _masks(sub, order) -> list[tuple[np.ndarray, str]]:
    """The map's masks: per boolean variable with the attribute ``mask_where_false`` (its label, e.g.
    the friction evaluator's ``opened``), the points where it is False, in the plotted order."""
    out = []
    for name in sub.data_vars:
        label = sub[name].attrs.get("mask_where_false")
        if label and sub[name].dtype == bool:
            out.append((~sub[name].transpose(*order).values.astype(bool), str(label)))
    return out


def _edges(c: np.ndarray) -> np.ndarray:
    """Cell edges around centres ``c`` (half-way between neighbours, as ``shading="nearest"``)."""
    c = np.asarray(c, float)
    if c.size == 1:
        return np.array([c[0] - 0.5, c[0] + 0.5])
    mid = 0.5 * (c[1:] + c[:-1])
    return np.r_[2 * c[0] - mid[0], mid, 2 * c[-1] - mid[-1]]


#: How a masked point is drawn (:func:`_masks`): hatched on white, named in the figure's legend.
MASK_STYLE = {"facecolor": "white", "edgecolor": "0.35", "hatch": "////", "linewidth": 0.0}


def _hatch(ax, where: np.ndarray, xe: np.ndarray, ye: np.ndarray) -> None:
    """Hatch the cells ``where[j, i]`` of a grid with edges ``xe`` (i) and ``ye`` (j)."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Rectangle

    cells = [Rectangle((xe[i], ye[j]), xe[i + 1] - xe[i], ye[j + 1] - ye[j]) for j, i in zip(*np.nonzero(where))]
    if cells:
        ax.add_collection(PatchCollection(cells, match_original=False, zorder=2, **MASK_STYLE))


def _marker_points(markers, dims) -> list[tuple[str, float, float]]:
    out = []
    for m in markers or ():
        d = catalogue.get(m) if isinstance(m, str) else m
        if not isinstance(d, Design):
            raise KiriskinError(f"markers must be catalogue names or Design objects, got {m!r}")
        v = base_values(d)
        out.append((d.label(), v[dims[0]], v[dims[1]]))
    return out


def _mosaic(arr: np.ndarray) -> np.ndarray:
    """(oy, ox, iy, ix) → 2-D mosaic with one NaN-free separator (masked) between boxes."""
    oy, ox, iy, ix = arr.shape
    out = np.full((oy * (iy + 1) - 1, ox * (ix + 1) - 1), np.nan)
    mask = np.ones(out.shape, dtype=bool)
    for a in range(oy):
        for b in range(ox):
            r, c = a * (iy + 1), b * (ix + 1)
            out[r:r + iy, c:c + ix] = arr[a, b]
            mask[r:r + iy, c:c + ix] = False
    return np.ma.array(out, mask=mask)


def _evaluator_plot(ds) -> tuple[str, ...]:
    """The variables the map's evaluator draws by default (:attr:`~kiriskin.maps.registry.Evaluator.plot`)."""
    from kiriskin.maps.registry import get

    name = ds.attrs.get("evaluator")
    if not name:
        return ()
    try:
        return tuple(get(str(name)).plot)
    except KiriskinError:
        return ()


def plot_map(ds, quantities: Sequence[str] | None = None, *, dims: Sequence[str] | None = None,
             select: dict | None = None, markers: Sequence | None = None, ncols: int = 4,
             title: str | None = None, path: str | Path | Sequence[str | Path] | None = None,
             diverging: Sequence[str] = DIVERGING, panel_size: float = 2.6):
    """Draw a design map; return the :class:`matplotlib.figure.Figure` (and save it to ``path``).

    Parameters
    ----------
    ds : xarray.Dataset
        A map from :func:`kiriskin.maps.run` / :func:`kiriskin.maps.open_map`.
    quantities : names of variables, one panel each (default: εx, εy, ν, h1..h4, A1..A4).
    dims : the plotted dimensions: 2 (x, y) or 4 (outer x, outer y, inner x, inner y).
        Default: the first 2 (or 4) dimensions; other dimensions are fixed by ``select``
        (``{dim: value}``, nearest) or at their middle value.
    markers : catalogue names or designs to mark (default: the study's markers).
    path : file name(s); the suffix picks the format (``.png``, ``.pdf``).
    """
    from matplotlib import colormaps, colors
    from matplotlib.figure import Figure

    quantities = tuple(quantities or [q for q in DEFAULT_QUANTITIES if q in ds]
                       or [q for q in _evaluator_plot(ds) if q in ds]
                       or [q for q in ds.data_vars if "flag_values" in ds[q].attrs])
    if not quantities:
        raise KiriskinError(f"nothing to draw: name quantities from {sorted(ds.data_vars)}")
    for q in quantities:
        if q not in ds:
            raise KiriskinError(f"quantity must be one of {sorted(ds.data_vars)}, got {q!r}")
    all_dims = [d for d in ds["admissible"].dims]
    if SAMPLE_DIM in all_dims:
        return _plot_samples(ds, quantities, markers, ncols, title, path, diverging, panel_size)
    if dims is None:
        dims = all_dims[:4] if len(all_dims) >= 4 else all_dims[:2]
    dims = list(dims)
    if len(dims) not in (2, 4) or any(d not in all_dims for d in dims):
        raise KiriskinError(f"dims must satisfy '2 or 4 of {all_dims}', got {dims!r}")
    sel = dict(select or {})
    sub = ds
    for d in all_dims:
        if d not in dims:
            sub = sub.sel({d: sel[d]}, method="nearest") if d in sel else sub.isel({d: ds.sizes[d] // 2})
    if markers is None:
        import json

        markers = json.loads(ds.attrs.get("study", "{}")).get("markers", [])
    nested = len(dims) == 4
    order = [dims[1], dims[0]] if not nested else [dims[1], dims[0], dims[3], dims[2]]
    adm = sub["admissible"].transpose(*order).values
    masks = [(m & adm, label) for m, label in _masks(sub, order)]
    masked = np.zeros(adm.shape, bool)
    for m, _ in masks:
        masked |= m

    n = len(quantities)
    nc = min(ncols, n)
    nr = -(-n // nc)
    fig = Figure(figsize=(panel_size * nc * 1.25, panel_size * nr * 1.05), layout="constrained")
    axes = fig.subplots(nr, nc, squeeze=False)
    black = colors.ListedColormap(["black"])
    for k, q in enumerate(quantities):
        ax = axes[k // nc][k % nc]
        vals = sub[q].transpose(*order).values.astype(float)
        vals = np.where(adm & ~masked, vals, np.nan)
        cmap = colormaps["RdBu_r" if q in diverging else "viridis"].copy()
        cmap = cmap.with_extremes(bad=UNDEFINED_GREY)
        norm = _norm(q, vals, diverging)
        flags = _flags(sub[q])
        if flags:
            cmap, norm = flags[0], flags[1]
        if nested:
            img = _mosaic(vals)
            inad = _mosaic(np.where(adm, np.nan, 1.0))
            mappable = ax.imshow(img, origin="lower", cmap=cmap, norm=norm, interpolation="nearest",
                                 aspect="auto")
            ax.imshow(np.ma.masked_invalid(inad.filled(np.nan)), origin="lower", cmap=black,
                      interpolation="nearest", aspect="auto")
            ax.imshow(np.ma.masked_where(~img.mask, np.ones(img.shape)), origin="lower",
                      cmap=colors.ListedColormap(["white"]), interpolation="nearest", aspect="auto")
            if masked.any():
                hm = _mosaic(np.where(masked, 1.0, np.nan))
                _hatch(ax, np.isfinite(hm.filled(np.nan)), np.arange(hm.shape[1] + 1) - 0.5,
                       np.arange(hm.shape[0] + 1) - 0.5)
            oy, ox, iy, ix = vals.shape
            ax.set_xticks([b * (ix + 1) + (ix - 1) / 2 for b in range(ox)],
                          [f"{v:.2g}" for v in sub[dims[0]].values], fontsize=7)
            ax.set_yticks([a * (iy + 1) + (iy - 1) / 2 for a in range(oy)],
                          [f"{v:.2g}" for v in sub[dims[1]].values], fontsize=7)
            ax.set_facecolor("white")
            ax.set_xlabel(f"{_axis_label(ds, dims[0])} (boxes); {_axis_label(ds, dims[2])} in box", fontsize=7)
            ax.set_ylabel(f"{_axis_label(ds, dims[1])} (boxes); {_axis_label(ds, dims[3])} in box", fontsize=7)
        else:
            xs, ys = sub[dims[0]].values, sub[dims[1]].values
            mappable = ax.pcolormesh(xs, ys, np.ma.masked_invalid(vals), cmap=cmap, norm=norm,
                                     shading="nearest", rasterized=True)
            ax.set_facecolor(UNDEFINED_GREY)
            ax.pcolormesh(xs, ys, np.ma.masked_where(adm, np.ones_like(vals)), cmap=black,
                          shading="nearest", rasterized=True)
            _hatch(ax, masked, _edges(xs), _edges(ys))
            for label, mx, my in _marker_points(markers, dims):
                if xs.min() <= mx <= xs.max() and ys.min() <= my <= ys.max():
                    ax.plot([mx], [my], marker="o", ms=5, mfc="white", mec="red", mew=1.2)
                    ax.annotate(label, (mx, my), xytext=(4, 4), textcoords="offset points", fontsize=7,
                                color="red")
            ax.set_xlabel(_axis_label(ds, dims[0]), fontsize=8)
            ax.set_ylabel(_axis_label(ds, dims[1]), fontsize=8)
        ax.tick_params(labelsize=7)
        ax.set_title(_label(ds, q).split(" [")[0], fontsize=9)
        cb = fig.colorbar(mappable, ax=ax, shrink=0.9, extend="neither" if flags else _extend(vals, norm))
        cb.set_label(_label(ds, q), fontsize=8)
        if flags:
            cb.set_ticks(flags[2], labels=flags[3])
        cb.ax.tick_params(labelsize=7)
    for k in range(n, nr * nc):
        axes[k // nc][k % nc].set_visible(False)
    if masks:  # say what the hatching is, beside what black and grey are
        from matplotlib.patches import Patch

        handles = [Patch(label=label, **MASK_STYLE) for m, label in masks if m.any()]
        if handles:
            handles += [Patch(facecolor="black", label="inadmissible"),
                        Patch(facecolor=UNDEFINED_GREY, label="undefined (no prediction)")]
            fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), nc), fontsize=8,
                       frameon=False)
    fig.suptitle(title or ds.attrs.get("description") or ds.attrs.get("title", ""), fontsize=10)
    if path is not None:
        save_figure(fig, path)
    return fig


def _plot_samples(ds, quantities, markers, ncols, title, path, diverging, panel_size):
    from matplotlib import colormaps, colors
    from matplotlib.figure import Figure

    coords = [c for c in ds.coords if c != SAMPLE_DIM][:2]
    if len(coords) < 2:
        raise KiriskinError("a sampled map needs at least two swept parameters to draw")
    adm = ds["admissible"].values
    x, y = ds[coords[0]].values, ds[coords[1]].values
    n = len(quantities)
    nc = min(ncols, n)
    nr = -(-n // nc)
    fig = Figure(figsize=(panel_size * nc * 1.25, panel_size * nr * 1.05), layout="constrained")
    axes = fig.subplots(nr, nc, squeeze=False)
    for k, q in enumerate(quantities):
        ax = axes[k // nc][k % nc]
        vals = np.where(adm, ds[q].values.astype(float), np.nan)
        cmap = colormaps["RdBu_r" if q in diverging else "viridis"].copy()
        cmap = cmap.with_extremes(bad=UNDEFINED_GREY)
        ax.scatter(x[~adm], y[~adm], c="black", s=4, rasterized=True)
        norm = _norm(q, vals, diverging)
        m = ax.scatter(x[adm], y[adm], c=vals[adm], cmap=cmap, norm=norm, s=4,
                       plotnonfinite=True, rasterized=True)
        ax.set_xlabel(_axis_label(ds, coords[0]), fontsize=8)
        ax.set_ylabel(_axis_label(ds, coords[1]), fontsize=8)
        ax.set_title(_label(ds, q).split(" [")[0], fontsize=9)
        fig.colorbar(m, ax=ax, extend=_extend(vals, norm)).set_label(_label(ds, q), fontsize=8)
    for k in range(n, nr * nc):
        axes[k // nc][k % nc].set_visible(False)
    fig.suptitle(title or ds.attrs.get("description", ""), fontsize=10)
    if path is not None:
        save_figure(fig, path)
    return fig


def save_figure(fig, path: str | Path | Sequence[str | Path], dpi: int = 150) -> list[Path]:
    """Save atomically to one or more files (format from each suffix: ``.png``, ``.pdf``, ``.svg``;
    :func:`kiriskin.figures.save_figure`)."""
    from kiriskin.figures import save_figure as save

    return save(fig, path, dpi=dpi)
