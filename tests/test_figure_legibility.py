"""The report's figures legible at a glance (issue 28 item 13): one test per complaint, each drawing the
figure as the demo does (coarse inputs) and asserting what a reader met: text inside the figure, legends
off the curves, tick labels that read as numbers, colour ranges that show the data, counts as integers."""

from __future__ import annotations

from types import SimpleNamespace as NS

import numpy as np
import pytest

from kiriskin import catalogue

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")


# ------------------------------------------------------------------ helpers
def _renderer(fig):
    if not hasattr(fig.canvas, "get_renderer"):  # a bare Figure (the maps draw without pyplot)
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        FigureCanvasAgg(fig)
    fig.canvas.draw()
    return fig.canvas.get_renderer()


def _outside_figure(fig, tol: float = 1.0) -> list[str]:
    """What the figure draws beyond its edges (clipped in the PNG): the axes whose tight box (title,
    labels, the tick labels drawn, a legend) leaves it, by title or label, and the figure's own texts
    and legends that do."""
    r = _renderer(fig)
    box = fig.bbox

    def out(e) -> bool:
        return e.x0 < box.x0 - tol or e.x1 > box.x1 + tol or e.y0 < box.y0 - tol or e.y1 > box.y1 + tol

    found = [ax.get_title() or ax.get_ylabel() or ax.get_label() for ax in fig.axes
             if ax.get_visible() and out(ax.get_tightbbox(r))]
    found += [t.get_text() for t in fig.texts + ([fig._suptitle] if fig._suptitle else [])
              if t.get_visible() and t.get_text() and out(t.get_window_extent(r))]
    found += [f"legend {k}" for k, leg in enumerate(fig.legends) if out(leg.get_window_extent(r))]
    return found


def _overlap(a, b, tol: float = 0.5) -> bool:
    return a.x0 < b.x1 - tol and b.x0 < a.x1 - tol and a.y0 < b.y1 - tol and b.y0 < a.y1 - tol


def _data_axes(fig):
    return [ax for ax in fig.axes if ax.get_visible() and ax.get_label() != "<colorbar>"]


# ------------------------------------------------------------------ Fig. 7: stress-strain of the cells
@pytest.fixture(scope="module")
def cells():
    """Three of the demo's periodic cells at its settings, one of them off the closed form (long label)."""
    from kiriskin.sim.analysis import run_cell
    from kiriskin.sim.calibration import PETG_PANELS
    from kiriskin.sim.stepping import Stepping

    runs = {"SN": None, "AP": None, "AN ridge 1": 1.0}
    return {label: run_cell(catalogue.get(label.split()[0]), preset=PETG_PANELS.overridden(ridge_ratio=ridge),
                            stepping=Stepping(increments=20)) for label, ridge in runs.items()}


def test_fig7_stress_strain_legend_is_off_the_curves_and_ticks_read_as_kpa(cells):
    """The legend covered a third of the curves and a tick; the symlog axis read '0, 10⁰, 10¹'."""
    import matplotlib.pyplot as plt

    from kiriskin.sim.report import stress_strain_figure

    fig = stress_strain_figure(cells, panels="free panels")
    r = _renderer(fig)
    (ax,) = _data_axes(fig)
    assert ax.get_legend() is None and len(fig.legends) == 1  # a figure legend, outside the axes
    assert not _overlap(fig.legends[0].get_window_extent(r), ax.get_tightbbox(r))
    labels = [t.get_text() for t in ax.get_yticklabels()]
    assert labels[:5] == ["0", "0.5", "1", "2", "5"] and all("$" not in s and "^" not in s for s in labels)
    top = max(float(np.nanmax(c.obs.stress)) * 1e3 for c in cells.values())
    assert ax.get_ylim()[1] >= top  # no curve leaves the axes
    assert "kPa" in ax.get_ylabel()
    assert _outside_figure(fig) == []
    plt.close(fig)


# ------------------------------------------------------------------ Fig. 8: the tube figure
def _fake_tube(n, reach, top):
    d = np.linspace(0.0, reach, n)
    return NS(obs=NS(displacement=d, force=top * (d / reach) ** 4, radial_mid=0.2 * d * (reach - d)))


def test_fig8_tube_labels_do_not_collide_every_panel_has_the_legend_and_the_title_says_which_tubes():
    """The third panel's y-label ran into the middle one, which had no legend; the demo's tube is 3 × 4 to
    10 mm where the paper's are 5 × 4 to 20 mm, and the figure did not say so."""
    import matplotlib.pyplot as plt

    from kiriskin.sim.report import DEMO_THIN_TUBE, DEMO_TUBE, demo_tube_title, tube_figure

    res = {"SN 3 × 4, panels": _fake_tube(11, 10.0, 67.0), "SN 2 × 4, no panels": _fake_tube(21, 1.0, 1.0)}
    fig = tube_figure(res, title=demo_tube_title())
    r = _renderer(fig)
    axes = _data_axes(fig)
    assert len(axes) == 3
    for left, right in zip(axes, axes[1:]):  # a panel's y-label and tick labels stay clear of its neighbour
        assert not _overlap(right.yaxis.label.get_window_extent(r), left.get_window_extent(r))
        assert not _overlap(right.yaxis.get_tightbbox(r), left.get_window_extent(r))
    (leg,) = fig.legends  # one legend for the three panels, off all of them and off the title
    assert [t.get_text() for t in leg.get_texts()] == list(res)
    for ax in axes:
        assert not _overlap(leg.get_window_extent(r), ax.get_tightbbox(r))
    assert not _overlap(leg.get_window_extent(r), fig._suptitle.get_window_extent(r))
    title = fig._suptitle.get_text()
    assert f"{DEMO_TUBE[0]} × {DEMO_TUBE[1]}" in title and f"{DEMO_TUBE[2]:g} mm" in title
    assert f"{DEMO_THIN_TUBE[0]} × {DEMO_THIN_TUBE[1]}" in title
    assert "5 × 4" in title and "20 mm" in title and "make paper" in title
    assert [t.get_text() for t in axes[0].get_yticklabels()][:4] == ["0", "0.05", "0.1", "0.2"]
    assert _outside_figure(fig) == []
    plt.close(fig)


def test_fig8_caption_says_which_tubes_and_where_the_papers_run(tmp_path):
    from kiriskin import report_html as rh

    (tmp_path / "sim").mkdir()
    (tmp_path / "sim" / "sim_tube_force_displacement.png").write_bytes(b"")
    page = rh.write_index_html(tmp_path, mechanism_verdicts=False).read_text(encoding="utf-8")
    fig8 = page[page.index('id="fig8"'):page.index('id="fig9"')]
    assert "3 × 4 cells" in fig8 and "pulled 10 mm" in fig8
    assert "5 × 4 cells pulled 20 mm" in fig8 and "make paper" in fig8


# ------------------------------------------------------------------ Fig. 6: the ν colour bar
def test_fig6_nu_panel_is_coloured_not_mostly_white():
    """The ν colour bar spanned −20…0 (ν diverges where εx → 0), so most of the panel was white."""
    from kiriskin.maps import presets, store
    from kiriskin.maps.plots import NU_RANGE_PERCENTILE, plot_map

    ds = store.run(presets.get("study-a", num=41), progress=False)
    fig = plot_map(ds, ["eps_x", "nu"])
    ax = _data_axes(fig)[1]
    assert ax.get_title() == "ν"
    mesh = ax.collections[0]
    nu = np.asarray(ds["nu"].values, float)[np.asarray(ds["admissible"].values, bool)]
    nu = nu[np.isfinite(nu)]
    norm = mesh.norm
    half = np.percentile(np.abs(nu), NU_RANGE_PERCENTILE)
    assert norm.vmin == pytest.approx(-half) and norm.vmax == pytest.approx(half)
    assert half < 5.0 < np.abs(nu).max()  # the range is the bulk's, not the divergence's
    # most of the defined points take a colour well away from the white centre of RdBu_r
    assert np.mean(np.abs(np.clip(norm(nu), 0, 1) - 0.5) > 0.1) > 0.6
    cb = next(a for a in fig.axes if a.get_label() == "<colorbar>" and a.get_position().x0 > ax.get_position().x0)
    assert cb._colorbar.extend in ("min", "max", "both")  # arrows: the clipped values are said


# ------------------------------------------------------------------ friction/map_study-d.png
@pytest.fixture(scope="module")
def friction_map_ds():
    """The demo's friction map of study (d) on a 3 × 3 grid (λ = 0.02, 0.785, 1.55): four admissible
    points, three of them with a hinge angle of 0.02 rad."""
    from kiriskin.maps import presets, store

    return store.run(presets.with_evaluator(presets.get("study-d", 3), "friction"), progress=False)


def test_friction_map_says_it_is_a_friction_map_and_masks_where_the_skin_cannot_open(friction_map_ds):
    """Titled 'paper Fig. 6(d)' though it is a friction map, and it showed forces at λ1 = 0 where the skin
    cannot open."""
    import matplotlib.pyplot as plt
    from matplotlib.collections import PatchCollection

    from kiriskin.friction.report import friction_map_figure

    ds = friction_map_ds
    adm = np.asarray(ds["admissible"].values, bool)
    opened = np.asarray(ds["opened"].values, bool)
    lam = np.minimum.outer(ds["lam2"].values, ds["lam1"].values)  # the smallest hinge angle of each point
    assert adm.sum() == 4 and not opened[adm & (lam < 0.1)].any() and opened[adm & (lam > 0.1)].all()
    assert np.isfinite(ds["up_N"].values[adm & ~opened]).all()  # the evaluator keeps the closed skin's numbers

    fig = friction_map_figure(ds)
    title = fig._suptitle.get_text()
    assert title.startswith("friction map") and "study (d)" in title and "not in the paper" in title
    axes = _data_axes(fig)
    assert [ax.get_title() for ax in axes] == ["|F↓|/|F↑|", "F↑", "F↓", "N"]
    for ax in axes:  # no colour where the skin cannot open: those cells are hatched instead
        img = ax.collections[0].get_array()
        shown = ~np.ma.getmaskarray(img).reshape(adm.T.shape)
        assert not (shown & ~opened.T).any() and shown[opened.T].all()
        hatched = [c for c in ax.collections if isinstance(c, PatchCollection)]
        assert len(hatched) == 1 and len(hatched[0].get_paths()) == int((adm & ~opened).sum())
        assert hatched[0].get_hatch()
    (leg,) = fig.legends
    names = [t.get_text() for t in leg.get_texts()]
    assert names[0].startswith("cannot open") and "inadmissible" in names
    r = _renderer(fig)
    for ax in axes:
        assert not _overlap(leg.get_window_extent(r), ax.get_tightbbox(r))
    assert _outside_figure(fig) == []
    plt.close(fig)


# ------------------------------------------------------------------ fab/an_cell.gif
def test_an_cell_gif_is_whole_in_every_frame_and_runs_to_theta_star(tmp_path, monkeypatch):
    """The GIF's right panel was cropped (cut at the 3D axes' edge), and it ran to θmax, not to the
    captioned θ*."""
    from PIL import Image

    from kiriskin.fab import pictures
    from kiriskin.fab.report import GIF_DPI
    from kiriskin.kinematics import design_max_state

    d = catalogue.get("AN")
    ts = float(design_max_state(d).theta_star)
    seen = []
    build = pictures.build_mesh
    monkeypatch.setattr(pictures, "build_mesh", lambda design, theta, *a, **k: seen.append(theta) or
                        build(design, theta, *a, **k))
    gif = pictures.animate(d, tmp_path / "an_cell.gif", "cell", frames=4, fps=8, dpi=GIF_DPI // 2, size=3.5,
                           theta_max=ts, end_name="θ*")
    assert max(seen) == pytest.approx(ts) and ts < min(d.lam)
    im = Image.open(gif)
    assert im.n_frames == 6  # there and back
    rc = matplotlib.rcParams  # the 3D axes' box in the picture, where matplotlib clips the drawing
    for k in range(im.n_frames):
        im.seek(k)
        f = np.asarray(im.convert("RGB"))
        h, w = f.shape[:2]
        rows = slice(int(np.ceil((1 - rc["figure.subplot.top"]) * h)), int((1 - rc["figure.subplot.bottom"]) * h))
        ink = np.flatnonzero((f[rows].min(axis=2) < 250).any(axis=0))  # the columns the cell is drawn in
        left, right = rc["figure.subplot.left"] * w, rc["figure.subplot.right"] * w
        assert left + 1.5 < ink.min() and ink.max() < right - 1.5, f"frame {k} is cut at the axes' edge"
        assert ink.max() - ink.min() > 0.5 * (right - left)  # and drawn large enough to see


# ------------------------------------------------------------------ designs/*.png: Fig. 4, Fig. 6's cells
#: The smallest text (px) a reader of the page can read at a glance.
MIN_TEXT_PX = 10.0


def _smallest_text_px(fig, dpi: float, shown_px: float) -> tuple[float, str]:
    """The smallest font of the figure in screen pixels when its PNG (``dpi``) is shown ``shown_px`` wide
    (never enlarged past its own width, as the page's ``max-width: 100%`` images), and that text."""
    from matplotlib.text import Text

    scale = min(1.0, shown_px / (fig.get_figwidth() * dpi))
    sizes = [(t.get_fontsize() * dpi / 72.0 * scale, t.get_text()) for t in fig.findobj(Text)
             if t.get_visible() and t.get_text().strip()]
    return min(sizes)


def test_fig4_figure_and_its_summary_box_read_at_the_page_width():
    """The Fig. 4 summary box (and the legends) were unreadable at the page's size."""
    import matplotlib.pyplot as plt

    from kiriskin.plots import design_figure
    from kiriskin.report_html import _CSS, PAGE_WIDTH

    assert f"max-width:{PAGE_WIDTH}px" in _CSS
    fig = design_figure(catalogue.get("FIG4"))
    px, text = _smallest_text_px(fig, 120, PAGE_WIDTH)  # the catalogue step's dpi
    assert px >= MIN_TEXT_PX, (px, text)
    summary = [t for t in fig.texts + [t for ax in fig.axes for t in ax.texts] if "θ*" in t.get_text()]
    assert summary and "max εx" in summary[0].get_text()
    assert _outside_figure(fig) == []
    r = _renderer(fig)  # the summary stays clear of the curves' panels
    box = summary[0].get_window_extent(r)
    assert not any(_overlap(box, ax.get_window_extent(r)) for ax in fig.axes if ax.axison and ax.name != "3d")
    plt.close(fig)


@pytest.mark.parametrize("name", ["SN", "AP", "NM"])
def test_representative_cells_on_the_page_are_cards_legible_at_their_width(name, tmp_path):
    """The representative-cell thumbnails (the whole design figure shown 480 px wide) were unreadable."""
    import matplotlib.pyplot as plt

    from kiriskin.plots import design_card
    from kiriskin.report_html import CARD_WIDTH

    fig = design_card(catalogue.get(name))
    px, text = _smallest_text_px(fig, 120, CARD_WIDTH)
    assert px >= MIN_TEXT_PX, (px, text)
    assert _outside_figure(fig) == []
    words = " ".join(t.get_text() for ax in fig.axes for t in ax.texts)
    assert name in words and ("θ*" in words or "no positive" in words)
    plt.close(fig)


def test_the_page_shows_the_cards_of_the_representative_cells(tmp_path):
    from kiriskin import report_html as rh

    (tmp_path / "designs").mkdir()
    for name in ("SN", "SP", "AN", "AP", "NM"):
        for stem in (name, f"{name}_card"):
            (tmp_path / "designs" / f"{stem}.png").write_bytes(b"")
    page = rh.write_index_html(tmp_path, mechanism_verdicts=False).read_text(encoding="utf-8")
    for name in ("SN", "SP", "AN", "AP", "NM"):
        assert f'src="designs/{name}_card.png" alt="designs/{name}_card.png" width="{rh.CARD_WIDTH}"' in page
        assert f'href="designs/{name}.png"' in page  # the whole figure, a click away
    assert 'width="480"' not in page[page.index('id="fig6"'):page.index('id="fig8"')]


# ------------------------------------------------------------------ designs/AP.png: the hinge numbers
def test_hinge_numbers_contrast_with_their_flaps_and_do_not_overlap():
    """White hinge numbers on light flaps (AP); types 1 and 3 were numbered on top of each other at the
    centre, where their tips meet."""
    import matplotlib.pyplot as plt
    from matplotlib.colors import to_rgb
    from matplotlib.path import Path as MPath

    from kiriskin.colours import HINGE_COLOURS
    from kiriskin.geometry import cell_geometry, panel_flaps
    from kiriskin.plots import contrast, draw_flat

    d = catalogue.get("AP")
    g = cell_geometry(d)
    fig, ax = plt.subplots(figsize=(3.2, 3.2))
    draw_flat(ax, d)
    numbers = [t for t in ax.texts if (t.get_gid() or "").startswith("hinge-number-")]
    assert sorted(int(t.get_text()) for t in numbers) == sorted(int(v) for v in g.hinge_type)
    flaps = list(panel_flaps(g))
    for t in numbers:
        kind = int(t.get_text())
        face = HINGE_COLOURS[kind]
        assert contrast(to_rgb(t.get_color()), face) >= 4.5, (kind, t.get_color())
        x, y = t.get_position()  # on a flap of its own type
        assert any(MPath(tri).contains_point((x, y), radius=1e-9) for k, _s, tri in flaps
                   if int(g.hinge_type[k]) == kind), (kind, x, y)
        assert t.get_path_effects()  # and outlined, for where it spills off the flap
    r = _renderer(fig)
    boxes = [t.get_window_extent(r) for t in numbers]
    assert not any(_overlap(a, b) for i, a in enumerate(boxes) for b in boxes[i + 1:])
    plt.close(fig)


# ------------------------------------------------------------------ mechanism/modes_SN.png
def test_mode_figure_names_its_axes_and_reads_at_its_width_on_the_page(tmp_path, monkeypatch):
    """mechanism/modes_SN.png had no axis labels (and its 9 pt type, on 11 in shown 480 px wide, read at
    5 px)."""
    from kiriskin.mechanism import plots
    from kiriskin.mechanism.design import design_verdict
    from kiriskin.report_html import MODES_WIDTH

    seen = {}
    monkeypatch.setattr(plots, "save_figure", lambda fig, path, **kw: seen.update(fig=fig, dpi=kw.get("dpi")))
    v = design_verdict(catalogue.get("SN"))
    plots.draw_modes(v.pivots.linear, tmp_path / "modes_SN.png", title=f"SN: {v.verdict}", unit="L")
    fig = seen["fig"]
    axes = _data_axes(fig)
    assert [(ax.get_xlabel(), ax.get_ylabel()) for ax in axes] == [("x / L", "y / L")] * 2
    px, text = _smallest_text_px(fig, seen["dpi"], MODES_WIDTH)
    assert px >= MIN_TEXT_PX, (px, text)
    assert _outside_figure(fig) == []
    r = _renderer(fig)
    assert not _overlap(axes[0].get_tightbbox(r), axes[1].get_tightbbox(r))


# ------------------------------------------------------------------ Fig. 9: peak counts
def test_peak_counts_print_as_counts_in_the_report(tmp_path):
    """Peak counts printed '6.0000': the shipped (SYNTHETIC) friction data reduced as the demo's lab step
    does, then the page."""
    import re

    from kiriskin import report_html as rh
    from kiriskin.lab.report import DATA_DIR, friction_report

    friction_report([DATA_DIR / "friction"], tmp_path / "lab")
    page = rh.write_index_html(tmp_path, mechanism_verdicts=False).read_text(encoding="utf-8")
    fig9 = page[page.index('id="fig9"'):page.index('id="crawl"')]
    table = fig9[fig9.index("<table>"):fig9.index("</table>")]
    head = re.findall(r"<th>(.*?)</th>", table)
    rows = [re.findall(r"<td[^>]*>(.*?)</td>", r) for r in re.findall(r"<tr>(.*?)</tr>", table)[1:]]
    assert rows
    for col in ("peaks per stroke up (mean)", "peaks per stroke down (mean)"):
        k = head.index(col)
        for r in rows:
            assert re.fullmatch(r"\d+(\.\d)?", r[k]), (col, r[k])  # 6 or 6.5, never 6.0000
