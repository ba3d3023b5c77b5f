"""The report page and the explorer in headless Chromium (Debian's ``chromium``, driven by Playwright).

Playwright drives the system browser through ``executable_path``; it never downloads one.
Chromium is installed with apt-get when absent (see ``test_fab_browser._chromium``).
"""

from __future__ import annotations

import math
from pathlib import Path
from urllib.parse import unquote, urlsplit

import numpy as np
import pytest

from kiriskin import catalogue
from kiriskin.explore import api, server
from kiriskin.kinematics import diagonals

playwright_api = pytest.importorskip("playwright.sync_api")

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--enable-unsafe-swiftshader"]  # software WebGL, so the 3D view's code runs too
#: the page shows εx with 6 decimals
DISPLAY_TOL = 5e-7 + 1e-12
TIMEOUT_MS = 20_000


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    from test_fab_browser import _chromium

    exe = _chromium()
    pw = playwright_api.sync_playwright().start()
    ctx = pw.chromium.launch_persistent_context(str(tmp_path_factory.mktemp("profile")), executable_path=exe,
                                                headless=True, args=FLAGS, accept_downloads=True,
                                                viewport={"width": 1400, "height": 1000})
    ctx.set_default_timeout(TIMEOUT_MS)
    yield ctx
    ctx.close()
    pw.stop()


def _watch(page):
    """Console errors and uncaught exceptions of a page, as a list that fills up."""
    errors = []
    page.on("console", lambda m: errors.append(f"console.{m.type}: {m.text}") if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(f"pageerror: {e}"))
    return errors


def _not_blank(png: Path) -> None:
    from PIL import Image

    rgb = np.asarray(Image.open(png).convert("RGB")).astype(int)
    ink = (rgb.sum(axis=-1) < 3 * 230).mean()
    colours = len(np.unique(rgb.reshape(-1, 3)[::97], axis=0))
    assert ink > 0.02 and colours > 50, f"screenshot looks blank: {ink:.3%} ink, {colours} colours"


@pytest.mark.slow
def test_report_page_loads_resolves_and_is_not_blank(browser, tmp_path):
    from kiriskin.report_html import build_fast

    out = tmp_path / "out"
    index = build_fast(out)
    page = browser.new_page()
    errors = _watch(page)
    page.goto(index.as_uri())
    page.wait_for_load_state("load")
    imgs = page.eval_on_selector_all("img", "els => els.map(e => [e.getAttribute('src'), e.complete, e.naturalWidth])")
    assert len(imgs) >= 5  # Fig. 4 and the four representative cells of Fig. 6
    for src, complete, width in imgs:
        assert complete and width > 0, f"figure {src} did not load"
    hrefs = page.eval_on_selector_all("a[href]", "els => els.map(e => e.getAttribute('href'))")
    ids = set(page.eval_on_selector_all("[id]", "els => els.map(e => e.id)"))
    assert hrefs
    for h in hrefs:
        if h.startswith("#"):
            assert h[1:] in ids, f"anchor {h} has no target"
        else:
            assert not urlsplit(h).scheme, f"link {h} needs a network"
            assert (out / unquote(h)).exists(), f"link {h} does not resolve"
    # every figure links its PDF (same stem), which is a PDF that opens
    from _debian import pdf_pages

    figs = page.eval_on_selector_all("figure", "els => els.map(f => [f.querySelector('img').getAttribute('src'), "
                                     "Array.from(f.querySelectorAll('a[href$=\".pdf\"]'))"
                                     ".map(a => a.getAttribute('href'))])")
    assert len(figs) == len(imgs)
    for src, pdfs in figs:
        assert pdfs == [str(Path(src).with_suffix(".pdf").as_posix())], (src, pdfs)
        assert pdf_pages(out / unquote(pdfs[0])) >= 1
    text = page.inner_text("body")
    for title in ("Table 1", "Fig. 4", "Fig. 6", "Fig. 7", "Fig. 8", "Fig. 9", "Fig. 11", "Fabrication", "Errata"):
        assert title in text
    assert "sqrt(ℓ² − h²)" in text and "not available in this build" in text  # errata, the friction hook
    shot = tmp_path / "report.png"
    page.screenshot(path=str(shot), full_page=False)
    _not_blank(shot)
    assert errors == []
    page.close()


@pytest.fixture(scope="module")
def app(tmp_path_factory):
    from kiriskin.maps import presets, store

    maps = tmp_path_factory.mktemp("maps")
    store.save(store.run(presets.get("study-a", num=6), progress=False, workers=1), maps / "a.nc")
    srv = server.start(port=0, maps_dir=maps)
    yield srv
    srv.shutdown()
    srv.server_close()


def _loaded(page):
    page.wait_for_function("document.getElementById('eps-x').dataset.value !== undefined")


@pytest.mark.slow
def test_explorer_verdict_turns_when_lam2_passes_the_bound(browser, app, tmp_path):
    page = browser.new_page()
    errors = _watch(page)
    page.goto(app.url + "?design=AP")
    _loaded(page)
    assert page.inner_text("#verdict").startswith("admissible")
    page.wait_for_function("document.querySelector('#curves svg') !== null")
    # the bound of AP's λ2 is arctan((Ly - l1) / l2) = arctan(0.8/0.7) = 0.85197 (paper Eq. (B.6))
    bound = math.atan2(0.8, 0.7)
    slider = page.locator("#s-lam2")
    assert float(slider.input_value()) == pytest.approx(0.85)
    slider.focus()
    presses = int(math.ceil((bound - 0.85) / 1e-4)) + 5  # the slider's step is 1e-4
    for _ in range(presses):
        page.keyboard.press("ArrowRight")
    assert float(slider.input_value()) > bound
    page.wait_for_function("document.getElementById('verdict').textContent.startsWith('not admissible')")
    verdict = page.inner_text("#verdict")
    assert "TR-NW" in verdict and "margin -" in verdict
    # the page says what the API says for the design it now shows
    lam2 = float(slider.input_value())
    st = api.state({"family": "asymmetric", "wx": "0", "wy": "0", "l": "0.2,0.7,0.2,0.7",
                    "lam": f"0.45,{lam2!r},0.45,0.45"})
    assert st["admissibility"]["violated"][0] == "TR-NW"
    assert all(any(i in verdict for i in c["ids"]) for c in st["admissibility"]["conditions"] if not c["satisfied"])
    assert "no 3D state" in page.inner_text("#geometry-error")
    # no motion to judge (issue 28 item 12: it said "global mechanism: yes" in green)
    mech = page.locator("#mechanism")
    assert "not judged" in mech.inner_text() and "bad" in mech.get_attribute("class")
    # and no curves of a motion it has not (they drew εx < −1; issue 28 item 12)
    page.wait_for_function("document.getElementById('curves').textContent.startsWith('No curves')")
    assert page.locator("#curves svg").count() == 0
    page.screenshot(path=str(tmp_path / "explorer.png"))
    _not_blank(tmp_path / "explorer.png")
    assert errors == []
    page.close()


@pytest.mark.slow
def test_explorer_theta_slider_shows_the_closed_form_eps_x(browser, app):
    page = browser.new_page()
    errors = _watch(page)
    page.goto(app.url + "?design=SP")
    _loaded(page)
    d = catalogue.get("SP")
    slider = page.locator("#theta")
    box = slider.bounding_box()
    shown = []
    for frac in (0.25, 0.6):
        before = page.inner_text("#eps-x")
        page.mouse.click(box["x"] + frac * box["width"], box["y"] + box["height"] / 2)
        page.wait_for_function(f"document.getElementById('eps-x').textContent !== {before!r}")
        page.wait_for_function("document.getElementById('theta-cur').textContent === "
                               "Number(document.getElementById('theta').value).toFixed(4)")
        theta = float(slider.input_value())
        assert 0 < theta < min(d.lam)
        # Eq. (3) in its original form, dx cos(αx − θ)/Lx − 1, an independent route from the API's
        dx, _, ax, _ = diagonals(d.wx, d.wy, np.array(d.l))
        closed = float(dx * np.cos(ax - theta) - 1.0)
        text = page.inner_text("#eps-x")
        assert float(text) == pytest.approx(closed, abs=DISPLAY_TOL), (theta, text, closed)
        shown.append(text)
    assert shown[0] != shown[1]
    assert errors == []
    page.close()


@pytest.mark.slow
def test_explorer_dxf_download_is_read_by_ezdxf(browser, app):
    import ezdxf

    page = browser.new_page()
    page.goto(app.url + "?design=AP")
    _loaded(page)
    with page.expect_download() as info:
        page.click("#dl-dxf")
    dl = info.value
    assert dl.suggested_filename == "ap_cell.dxf"
    doc = ezdxf.readfile(dl.path())
    assert doc.header["$INSUNITS"] == 4  # millimetres
    layers = {e.dxf.layer for e in doc.modelspace()}
    assert {"CUT", "PERFORATE"} <= layers
    # AP's tie λ1 = λ3 = λ4 is on: moving λ1 moves the other two, not λ2
    assert page.is_checked("#tie-lam-134") and page.is_checked("#tie-l-pairs")
    page.locator("#s-lam1").focus()
    for _ in range(3):
        page.keyboard.press("ArrowLeft")
    page.wait_for_function("document.getElementById('n-lam3').value === document.getElementById('n-lam1').value")
    lam = [float(page.input_value(f"#n-lam{i}")) for i in range(1, 5)]
    assert lam[0] == pytest.approx(0.4497, abs=1e-12) and lam[0] == lam[2] == lam[3] and lam[1] == 0.85
    page.close()


@pytest.mark.slow
def test_explorer_map_click_loads_the_design_of_that_point(browser, app):
    page = browser.new_page()
    errors = _watch(page)
    page.goto(app.url + "?design=SN")
    _loaded(page)
    page.wait_for_function("document.getElementById('map-file').options.length > 1")
    page.select_option("#map-file", "a.nc")
    page.wait_for_function("document.getElementById('map-var').options.length > 0")
    canvas = page.locator("#map")
    canvas.scroll_into_view_if_needed()
    box = canvas.bounding_box()
    # study (a): w̄x, w̄y on [0, 0.5] x [0, 0.5]; aim at the grid point (0.2, 0.1)
    canvas.click(position={"x": 0.4 * box["width"], "y": (1 - 0.2) * box["height"]})
    page.wait_for_function("document.getElementById('n-wx').value === '0.2'")
    want = api.map_pick(app.maps_dir, {"file": "a.nc", "wx": "0.2", "wy": "0.1"})
    ex = f"{want['show']['eps_x']:.4f}"
    page.wait_for_function(f"document.getElementById('eps-x-star').textContent === '{ex}'")
    assert float(page.input_value("#n-wy")) == pytest.approx(want["point"]["wy"], abs=1e-12)
    assert page.inner_text("#nu-star") == f"{want['show']['nu']:.4f}"
    assert errors == []
    page.close()


@pytest.mark.slow
def test_explorer_shows_nm_flat_and_says_why(browser, app):
    """NM's 3D view folded although NM cannot fold rigidly (issue 28 item 12)."""
    page = browser.new_page()
    errors = _watch(page)
    page.goto(app.url + "?design=NM")
    _loaded(page)
    page.wait_for_function("document.getElementById('geometry-error').textContent.includes('cannot fold rigidly')")
    assert page.locator("#geometry-error").is_visible()
    assert errors == []
    page.close()


def _motion_done(page, count: int) -> None:
    page.wait_for_function(f"window.kiriskinStats.motionUpdates >= {count} && "
                           "document.getElementById('motion-box').dataset.busy === 'false'", timeout=60_000)


def _shown(page, element_id: str):
    import json

    return json.loads(page.get_attribute(f"#{element_id}", "data-value"))


@pytest.mark.slow
def test_explorer_friction_panel_follows_the_design_and_the_medium(browser, app):
    from kiriskin.explore import motion

    page = browser.new_page()
    errors = _watch(page)
    page.goto(app.url + "?design=AP")
    _loaded(page)
    _motion_done(page, 1)
    foam = motion.friction({"design": "AP"})
    assert _shown(page, "fr-aniso") == foam["anisotropy"] and _shown(page, "fr-up") == foam["up_N"]
    assert _shown(page, "cr-stride") == motion.crawl({"design": "AP", "basis": "load"})["displacement_per_cycle_mm"]
    assert "no net motion" in page.inner_text("#cr-stride")  # the load basis on the flat foam: µk both ways
    page.select_option("#medium", "sand")
    _motion_done(page, 2)
    sand = motion.friction({"design": "AP", "medium": "sand", "depth": "60", "zeta": "0.33"})
    assert _shown(page, "fr-aniso") == sand["anisotropy"]
    stride = motion.crawl({"design": "AP", "medium": "sand"})["displacement_per_cycle_mm"]
    assert _shown(page, "cr-stride") == stride and page.inner_text("#cr-stride").startswith(f"{stride:.4f} mm")
    # a slider moves: the panel says it is computing, then shows the new design's sand drag
    slider = page.locator("#s-lam2")
    slider.focus()
    for _ in range(3):
        page.keyboard.press("ArrowRight")
    page.wait_for_function("document.getElementById('motion-box').dataset.busy === 'true'")
    _motion_done(page, 3)
    lam2 = slider.input_value()
    moved = motion.friction({"family": "asymmetric", "wx": "0", "wy": "0", "l": "0.2,0.7,0.2,0.7",
                             "lam": f"0.45,{lam2},0.45,0.45", "medium": "sand", "depth": "60", "zeta": "0.33"})
    assert _shown(page, "fr-aniso") == moved["anisotropy"] != sand["anisotropy"]
    assert errors == []
    page.close()
