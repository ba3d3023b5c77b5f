"""The one-page report builder: comparisons, missing steps said plainly, the predicted-friction hook."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from kiriskin import report_html as rh

ROOT_TOL = 1e-12


def test_row_difference_only_between_numbers():
    assert rh.Row("q", 0.17, 0.2).difference == pytest.approx(0.03, abs=1e-15)
    assert rh.Row("q", "yes", True).difference is None and rh.Row("q", None, 1.0).difference is None
    assert rh.Row("q", True, 1.0).difference is None


def test_study_a_threshold_is_the_root_of_alpha_x():
    root, area_peak = rh._wy_threshold()
    assert root == pytest.approx((1.0 - 0.3 - 0.3) / 2.0, abs=ROOT_TOL)  # Ly - 2 wy - l1 - l3 = 0
    assert 0.0 < area_peak < root


def test_empty_folder_says_what_is_missing_and_links_nothing_absent(tmp_path):
    page = rh.write_index_html(tmp_path, mechanism_verdicts=False).read_text(encoding="utf-8")
    assert "<img" not in page
    assert page.count("was not produced in this run") >= 10
    # Table 1: the catalogue equals the paper's parameters and every label is reproduced
    table1 = page[page.index('id="table1"'):page.index('id="fig4"')]
    assert table1.count("class=ok>equal") == 5 and "DIFFERENT" not in table1
    assert table1.count("class=bad") == 0
    for href in re.findall(r'href="([^"#][^"]*)"', page):
        assert (tmp_path / href).exists(), href


def test_fig11_verdicts_beside_the_paper(tmp_path):
    page = rh.write_index_html(tmp_path).read_text(encoding="utf-8")
    fig11 = page[page.index('id="fig11"'):page.index('id="fab"')]
    assert fig11.count("<td class=num>finite</td><td class=num>finite</td>") == 2
    assert fig11.count("differs") == 1  # (0.18, 0.28, 0.22, 0.16): see docs/mechanism.md


def test_predicted_friction_hook_shows_figure_and_column(tmp_path):
    from PIL import Image

    (tmp_path / "friction").mkdir()
    Image.new("RGB", (20, 10), (200, 30, 30)).save(tmp_path / rh.PREDICTED_FRICTION[0])
    (tmp_path / rh.PREDICTED_FRICTION[1]).write_text(json.dumps([{"set": "AN", "anisotropy": 1.2345,
                                                                   "model": "5 x 4 tube", "stroke_mm": 5.0}]))
    (tmp_path / "lab").mkdir()
    cols = ["set", "up_mean_N", "down_mean_N", "anisotropy", "anisotropy_ci95", "peaks_up", "peaks_down"]
    (tmp_path / "lab" / "friction_summary.csv").write_text(
        "# comment\n" + ",".join(cols) + "\nAN,0.5,-0.7,1.3,0.03,6,9\nSP,0.3,-0.3,1.0,0.03,4.5,4\n")
    page = rh.write_index_html(tmp_path, mechanism_verdicts=False).read_text(encoding="utf-8")
    assert f'src="{rh.PREDICTED_FRICTION[0]}"' in page and "not available in this build" not in page
    fig9 = page[page.index('id="fig9"'):page.index('id="fig11"')]
    assert "1.2345" in fig9 and "1.3000" in fig9
    # peak counts read as counts (the page printed "6.0000"; issue 28 item 13)
    assert "<td class=num>6</td><td class=num>9</td>" in fig9 and "<td>4.5</td><td class=num>4</td>" in fig9
    assert "6.0000" not in fig9 and "4.5000" not in fig9
    # the predicted column says its stroke and that the lab rows beside it are generated (issue 28 item 14)
    assert "(5 x 4 tube), its tubes dragged 5 mm per stroke" in fig9 and "README's example, are 30 mm" in fig9
    assert "SYNTHETIC</span> examples, not measurements" in fig9


def test_study_a_map_max_eps_x_does_not_depend_on_wx(tmp_path):
    from kiriskin.maps import presets, store

    store.save(store.run(presets.get("study-a", num=9), progress=False, workers=1), tmp_path / "maps" / "study-a.nc")
    assert rh._wx_spread(tmp_path / "maps" / "study-a.nc") == pytest.approx(0.0, abs=1e-15)
    page = rh.write_index_html(tmp_path, mechanism_verdicts=False).read_text(encoding="utf-8")
    assert "spread of max εx along w̄x" in page


def test_closed_form_error_reads_the_simulator_csv_columns(tmp_path):
    """The report reads ``kiriskin simulate`` CSVs as they are written now (units in the names)."""
    import numpy as np

    from kiriskin import catalogue
    from kiriskin.kinematics import design_state
    from kiriskin.report_html import _closed_form_error
    th = np.linspace(0.05, 0.3, 4)
    ex = design_state(catalogue.get("SN"), th).eps_x
    rows = [{"theta_rad": repr(float(t)), "eps_x": repr(float(e) + 1e-3)} for t, e in zip(th, ex)]
    assert _closed_form_error(rows, "SN") == pytest.approx(1e-3, rel=1e-9)


def _figures(page: str) -> list[tuple[str, list[str]]]:
    """Every ``<figure>`` of the page: its image and the PDF links of its caption."""
    return [(re.search(r'<img src="([^"]+)"', f).group(1), re.findall(r'href="([^"]+\.pdf)"', f))
            for f in re.findall(r"<figure>.*?</figure>", page, re.S)]


def test_every_figure_of_the_report_links_its_pdf(tmp_path):
    """Figures are saved through one helper, which writes a PDF beside each while the demo (or
    build_fast) runs its steps: every figure on the page links a PDF of the same stem that opens."""
    from _debian import pdf_pages

    index = rh.build_fast(tmp_path)
    figs = _figures(index.read_text(encoding="utf-8"))
    assert len(figs) >= 6
    for img, pdfs in figs:
        assert pdfs == [str(Path(img).with_suffix(".pdf").as_posix())], (img, pdfs)
        assert pdf_pages(tmp_path / pdfs[0]) == 1


def test_animation_and_cut_preview_get_their_pdfs(tmp_path):
    """The two figures not drawn by a plotting function: the folding GIF (its PDF is the farthest
    folded frame) and the cut-layout preview (its PDF is the cut file's)."""
    from _debian import pdf_pages

    from kiriskin import catalogue
    from kiriskin.fab import pictures
    from kiriskin.figures import pdf_beside

    gif = tmp_path / "ap_cell.gif"
    pictures.animate(catalogue.get("AP"), gif, frames=2, dpi=20, size=1.5)
    assert gif.is_file() and not gif.with_suffix(".pdf").exists()  # outside a report: the GIF only
    with pdf_beside():
        pictures.animate(catalogue.get("AP"), gif, frames=2, dpi=20, size=1.5)
    assert pdf_pages(gif.with_suffix(".pdf")) == 1
    rel = rh._cut_preview(tmp_path, "sn", "cell")
    assert pdf_pages(tmp_path / Path(rel).with_suffix(".pdf")) == 1


def test_figures_are_saved_through_one_helper():
    """No module but :mod:`kiriskin.figures` (and the laser-PDF writer, a cut file, not a figure)
    calls ``savefig``: a new figure cannot miss its report PDF."""
    import kiriskin

    root = Path(kiriskin.__file__).parent
    allowed = {root / "figures.py", root / "fab" / "writers" / "pdf.py"}
    callers = [p.relative_to(root).as_posix() for p in root.rglob("*.py")
               if p not in allowed and ".savefig(" in p.read_text(encoding="utf-8")]
    assert callers == []


def test_every_figure_a_step_wrote_is_on_the_page(tmp_path):
    """The friction step's tube and map figures, the other mechanism-mode figures and the other GIFs were
    written but not on the page (issue 28 item 14): each one present is shown; none absent is linked."""
    from PIL import Image

    rels = [rh.PREDICTED_FRICTION[0], "friction/tube_AP.png", "friction/map_study-d.png", "mechanism/modes_SN.png",
            "mechanism/modes_AP.png", "mechanism/modes_NM.png", "fab/an_cell.gif", "fab/sn_cell.gif"]
    for rel in rels:
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        Image.new("RGB", (20, 10), (200, 30, 30)).save(tmp_path / rel)
    page = rh.write_index_html(tmp_path, mechanism_verdicts=False).read_text(encoding="utf-8")
    for rel in rels:
        assert page.count(f'<img src="{rel}"') == 1, rel
    assert "not a figure of the paper" in page
    for href in re.findall(r'src="([^"]*)"', page):
        assert (tmp_path / href).exists(), href


def test_the_papers_findings_are_scored_on_the_page(tmp_path):
    # the demo's friction step scores them on its strip (and tubes); the page shows its table, escaped
    from kiriskin import catalogue
    from kiriskin.friction.report import findings_table
    from kiriskin.friction.strip import predict_strip

    (tmp_path / "friction").mkdir()
    strip = predict_strip([catalogue.get(n) for n in ("SN", "SP", "AN", "AP")])
    findings_table(tmp_path / "friction", strip, {})
    page = rh.write_index_html(tmp_path, mechanism_verdicts=False).read_text(encoding="utf-8")
    fig9 = page[page.index('id="fig9"'):page.index('id="fig11"')]
    assert "The paper's findings, scored." in fig9 and "type-2 pop-ups point along +x" in fig9
    assert fig9.count("<b>not testable</b>") == 3 and "<b>contradicted</b>" in fig9
    assert "AN: larger force and denser peaks going down" in fig9


def test_equal_peak_counts_are_not_more_peaks_either_way():
    from kiriskin.friction.findings import score

    tube = {"up": 1.0, "down": 0.5, "anisotropy": 0.5, "events_per_mm": 1.0, "events": 9}
    rows = {r.number: r for r in score(None, {"AP": dict(tube, peaks_up=3.0, peaks_down=3.0)})}
    assert rows[5].verdict == "contradicted" and "in part only" in rows[5].evidence
    rows = {r.number: r for r in score(None, {"AP": dict(tube, peaks_up=4.0, peaks_down=3.0)})}
    assert rows[5].verdict == "reproduced"


def _four_tubes(events: dict) -> dict:
    """Tube numbers of SN, SP, AN, AP with these slip event counts over 10 mm of travel."""
    return {n: {"up": 1.0, "down": 1.0, "anisotropy": 1.0, "events": e, "events_per_mm": e / 10.0}
            for n, e in events.items()}


@pytest.mark.parametrize("events, verdict", [
    (dict(SN=0, SP=0, AN=0, AP=0), "not testable"),    # no stick-slip at all: nothing slips more
    (dict(SN=3, SP=0, AN=4, AP=1), "not testable"),    # the auxetic tubes slip more, too rarely to tell
    (dict(SN=12, SP=2, AN=9, AP=0), "reproduced"),
    (dict(SN=0, SP=8, AN=9, AP=0), "contradicted"),    # SP slips more, often enough
    (dict(SN=2, SP=2, AN=9, AP=0), "not testable"),    # SN = SP with 2 events each: no rate either way
    (dict(SN=6, SP=6, AN=9, AP=0), "contradicted"),    # equal, and often enough: not "much more frequent"
    (dict(SN=0, SP=3, AN=1, AP=20), "contradicted"),   # AP slips more, often enough; SP's pair undecided
])
def test_stick_slip_frequency_needs_events_in_the_tube_called_more_frequent(events, verdict):
    from kiriskin.friction.findings import MIN_EVENTS, score

    assert MIN_EVENTS == 5  # the cases above are written for it
    row = {r.number: r for r in score(None, _four_tubes(events))}[1]
    assert row.verdict == verdict, row.evidence
    if verdict == "not testable":
        assert "too few events to compare rates" in row.evidence


def _crawl_doc(same_catalogue: bool) -> dict:
    """A small ``locomotion/crawl.json`` as the locomotion step writes it (two designs, three media)."""
    media = {"foam_load": {"label": "foam, own weight (basis load)"}, "foam_gap": {"label": "foam, fixed gap"},
             "sand": {"label": "sand"}}
    eff = {("SN", "foam_load"): 0.0, ("SN", "foam_gap"): 0.0, ("SN", "sand"): 0.0,
           ("AP", "foam_load"): 1e-12, ("AP", "foam_gap"): -0.00821, ("AP", "sand"): 0.00432}
    runs = [{"design": d, "medium_key": k, "stroke_mm": 20.18, "efficiency": e, "displacement_per_cycle_mm": 20.18 * e,
             "direction": None if abs(e) < 1e-5 else ("+x" if e > 0 else "-x"), "assumptions": ["quasi-static"]}
            for (d, k), e in eff.items()]
    sand_best = {"design": "AP" if same_catalogue else "SN", "efficiency": 0.00432, "direction": "+x"}
    return {"designs": ["SN", "AP"], "media": media, "cycles": 1, "zero_motion_tol": 1e-5, "runs": runs,
            "best": {"foam_load": None, "foam_gap": {"design": "AP", "efficiency": -0.00821, "direction": "-x"},
                     "sand": sand_best},
            "same_best": {"media": ["foam_gap", "sand"], "same": same_catalogue, "same_direction": False},
            "map": {"study": "study-d", "resolution": 3, "dims": ["lam2", "lam1"],
                    "figures": {"foam_gap": "crawl_map_foam.png", "sand": "crawl_map_sand.png"},
                    "best": {"foam_gap": {"lam2": 0.785, "lam1": 0.02, "efficiency": 0.0105, "direction": "+x"},
                             "sand": None},
                    "same_best": {"media": ["foam_gap", "sand"], "same": None, "same_direction": None}},
            "key_assumptions": ["The skin's friction is its own <weight>'s fraction."]}


def _crawl_section(page: str) -> str:
    return page[page.index('id="crawl"'):page.index('id="fig11"')]


@pytest.mark.parametrize("same", [True, False])
def test_crawl_section_shows_the_table_maps_best_designs_and_assumptions(tmp_path, same):
    from PIL import Image

    folder = tmp_path / "locomotion"
    folder.mkdir()
    (folder / "crawl.json").write_text(json.dumps(_crawl_doc(same)), encoding="utf-8")
    (folder / "crawl.md").write_text("| design |\n|---|\n| AP |\n", encoding="utf-8")
    for stem in ("crawl_map_foam", "crawl_map_sand"):
        Image.new("RGB", (20, 10), (200, 30, 30)).save(folder / f"{stem}.png")
    page = rh.write_index_html(tmp_path, mechanism_verdicts=False).read_text(encoding="utf-8")
    assert page.index('id="fig9"') < page.index('id="crawl"') < page.index('id="fig11"')
    sec = _crawl_section(page)
    assert "Crawling: foam and sand" in sec and "not produced in this run" not in sec
    table = sec[sec.index("<table>"):sec.index("</table>")]
    assert table.count("<tr>") == 3 and "<th>foam, fixed gap</th>" in table
    assert table.count("no motion (|efficiency| &lt; 1e-05)") == 4  # SN everywhere, AP on the foam under its weight
    assert "−0.00821 (−0.166 mm per cycle, -x)" in table and "0.00432 (0.0872 mm per cycle, +x)" in table
    # the two maps side by side, in the order of the JSON
    imgs = re.findall(r'<img src="([^"]+)"[^>]*width="(\d+)"', sec)
    assert imgs == [("locomotion/crawl_map_foam.png", str(rh.CRAWL_MAP_WIDTH)),
                    ("locomotion/crawl_map_sand.png", str(rh.CRAWL_MAP_WIDTH))]
    assert 2 * rh.CRAWL_MAP_WIDTH < 1100  # the page's width: they fit on one line
    # one sentence, generated from the JSON's best designs
    words = re.search(r"<p><b>Best on (.*?)</p>", sec).group(1)
    assert words.count(". ") == 0 and words.startswith("foam, fixed gap and sand</b>")
    assert "AP (−0.00821 per stroke, -x) and " + ("AP" if same else "SN") + " (0.00432 per stroke, +x)" in words
    assert ("the same design, but going the other way" if same else "not the same designs") in words
    assert "lam2 = 0.785, lam1 = 0.02 (0.0105 per stroke, +x) and no design that moves" in words
    assert "nothing to compare" in words
    assert "<li>The skin&#x27;s friction is its own &lt;weight&gt;&#x27;s fraction.</li>" in sec
    for href in re.findall(r'(?:href|src)="([^"#][^"]*)"', sec):
        assert (tmp_path / href).exists(), href


def test_crawl_section_says_when_the_step_did_not_run(tmp_path):
    sec = _crawl_section(rh.write_index_html(tmp_path, mechanism_verdicts=False).read_text(encoding="utf-8"))
    assert f"{rh.CRAWL_JSON} was not produced in this run (the locomotion step did not run)" in sec
    assert "<img" not in sec and "<table" not in sec
    (tmp_path / "locomotion").mkdir()
    (tmp_path / rh.CRAWL_JSON).write_text("{not json", encoding="utf-8")  # a half-written file reads as missing
    sec = _crawl_section(rh.write_index_html(tmp_path, mechanism_verdicts=False).read_text(encoding="utf-8"))
    assert "was not produced in this run" in sec and "<table" not in sec
