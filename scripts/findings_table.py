"""Regenerate the findings, coarse-tube and strip tables of docs/friction.md (between their markers) from the code:
the strip and the four coarse tubes of tests/test_friction_tube.py, which checks the table.

    .venv/bin/python scripts/findings_table.py
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def refinement() -> str:
    """The contact-point refinement study: the strip of the paper's four designs and FIG4 and the coarse
    AP tube of tests/test_friction_tube.py at every subdivision count of REFINEMENT_SUBDIVISIONS (the
    strip with its facets' lattice alone), then the strip with its tips alone (its default) and the tube
    with tips on its facet lattice of 8 at every count of TIPS_STUDY."""
    sys.path.insert(0, str(ROOT / "tests"))
    from test_friction_tube import N_AXIAL, SETUP

    from kiriskin import catalogue
    from kiriskin.friction.params import DragSetup
    from kiriskin.friction.report import REFINEMENT_SUBDIVISIONS, TIPS_STUDY, refinement_markdown
    from kiriskin.friction.strip import StripSetup, predict_strip
    from kiriskin.friction.tube import predict_tube

    designs = [catalogue.get(n) for n in ("SN", "SP", "AN", "AP", "FIG4")]
    strips, tubes = {}, {}
    for s in REFINEMENT_SUBDIVISIONS:
        drag = SETUP.with_(subdivisions=s)
        strips[str(s)] = predict_strip(designs, StripSetup(drag=DragSetup(subdivisions=s), reach_subdivisions=None))
        tubes[str(s)] = {"AP": predict_tube(catalogue.get("AP"), drag, n_axial=N_AXIAL)}
    for s in TIPS_STUDY:
        strips[f"tips {s}"] = predict_strip(designs, StripSetup(reach_subdivisions=s))
        tubes[f"tips {s}"] = {"AP": predict_tube(catalogue.get("AP"), SETUP.with_(tip_subdivisions=s), n_axial=N_AXIAL)}
    return refinement_markdown(strips, tubes)


def increments() -> str:
    """The drag's increment study: the coarse AP tube of tests/test_friction_tube.py on the default rough
    foam at every density of INCREMENT_STUDY (tests/test_friction_increments.py checks the table)."""
    sys.path.insert(0, str(ROOT / "tests"))
    from test_friction_tube import N_AXIAL, SETUP

    from kiriskin import catalogue
    from kiriskin.friction.params import ROUGHNESS_RMS
    from kiriskin.friction.report import INCREMENT_STUDY, increments_markdown
    from kiriskin.friction.tube import predict_tube

    drag = SETUP.with_(roughness_rms=ROUGHNESS_RMS)
    return increments_markdown({ipm: predict_tube(catalogue.get("AP"), drag.with_(increments_per_mm=ipm),
                                                  n_axial=N_AXIAL) for ipm in INCREMENT_STUDY})


def main() -> int:
    sys.path.insert(0, str(ROOT / "tests"))
    from test_friction_tube import CREASE_PRESET, N_AXIAL, SETUP

    from kiriskin import catalogue
    from kiriskin.fileio import atomic_open
    from kiriskin.friction.findings import crease_table, docs_table, tubes_table
    from kiriskin.friction.strip import predict_strip
    from kiriskin.friction.tube import predict_tube

    names = ("SN", "SP", "AN", "AP")
    strip = predict_strip([catalogue.get(n) for n in names])
    tubes = {n: predict_tube(catalogue.get(n), SETUP, n_axial=N_AXIAL) for n in names}
    crease_tubes = {n: predict_tube(catalogue.get(n), SETUP, n_axial=N_AXIAL, preset=CREASE_PRESET) for n in names}
    crease_strips = {"MERLIN2 folds": strip, "crease law": predict_strip([catalogue.get(n) for n in names],
                                                                          preset=CREASE_PRESET)}
    doc = ROOT / "docs" / "friction.md"
    text = doc.read_text(encoding="utf-8")
    from kiriskin.friction.report import STRIP_DESIGNS, strip_markdown

    catalogue_strip = predict_strip([catalogue.get(n) for n in STRIP_DESIGNS])
    for key, table in (("findings", docs_table(strip, tubes, SETUP, N_AXIAL)), ("coarse-tubes", tubes_table(tubes)),
                       ("strip", strip_markdown(catalogue_strip)), ("contact-points", refinement()),
                       ("increments", increments()),
                       ("crease", crease_table(crease_strips, {"MERLIN2 folds": tubes, "crease law": crease_tubes}))):
        begin, end = f"<!-- {key}:begin -->\n", f"<!-- {key}:end -->"
        text = text[:text.index(begin) + len(begin)] + table + text[text.index(end):]
        print(table)
    with atomic_open(doc, "w", encoding="utf-8") as fh:
        fh.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
