"""The paper's six friction findings (Section 5.2), scored against kiriskin's predictions.

The paper drags the opened 5 × 4 tubes with panels up and down a rough PE foam and reports six
findings. :func:`score` judges each one on the predictions at hand — the periodic strip
(:func:`~kiriskin.friction.strip.predict_strip`, steady sliding, no bulge, no stick–slip) and
whichever tubes were dragged (:func:`~kiriskin.friction.tube.predict_tube`) — as **reproduced**,
**contradicted** or **not testable** (with the reason), and gives the numbers it judged on. The
criteria are fixed here, before any result is looked at:

1. *Stick–slip much more frequent for the auxetic SN, AN than for SP, AP*: slip events per mm of
   travel (the simulator's, both strokes) of SN above SP's and of AN above AP's. Needs the four tubes,
   and at least :data:`MIN_EVENTS` events in the tube of each pair that the comparison calls the more
   frequent: the auxetic one for "reproduced", the other for "contradicted" (fewer cannot tell one
   rate from another, and drags without stick–slip cannot tell which design slips more: the finding
   is then not testable on those drags).
2. *Larger mean force for the auxetic tubes*: the mean |force| of both strokes' steady parts of SN
   above SP's and of AN above AP's. Needs the four tubes (the strip has no bulge).
3. *SN and SP comparable up and down*: both anisotropies within :data:`COMPARABLE` of 1. On the
   tubes if SN and SP were dragged, else on the strip (where the mirror law makes it exact).
4. *AN: larger force going down*, where its small pop-ups engage: AN's anisotropy above 1 (and, on
   a tube, its peaks denser down than up).
5. *AP: larger force going up*, its large pop-ups engaging: AP's anisotropy below 1 (and, on a
   tube, more peaks up than down).
6. *Anisotropy much smaller than Rafsanjani et al.'s kirigami, stick–slip both ways*: not testable —
   kiriskin holds no measured anisotropy of another skin to compare with (the public sources give
   theirs in figures, or in another direction).

Orientation (:data:`ORIENTATION`): "up" is the tube moving along +x, the cell's x and the tube's
axis; the tips of the type-2 pop-ups point along +x and lead when the tube moves up, those of type
4 along −x (docs/geometry.md). The paper does not say how its tubes were mounted; a finding on the
other side of 1 may be an orientation the paper did not state, and the table says so.

>>> from kiriskin import catalogue
>>> from kiriskin.friction.strip import predict_strip
>>> strip = predict_strip([catalogue.get(n) for n in ("SN", "SP", "AN", "AP")])
>>> [row.verdict for row in score(strip)]
['not testable', 'not testable', 'reproduced', 'contradicted', 'reproduced', 'not testable']
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

#: Slip events a frequency comparison needs in the tube it calls the more frequent (finding 1).
MIN_EVENTS: int = 5
#: "Comparable up and down": an anisotropy within this of 1 (finding 3).
COMPARABLE: float = 0.1
#: The orientation convention of every verdict, in words.
ORIENTATION: str = ("up is the tube moving along +x (its axis); the tips of the type-2 pop-ups point along +x and "
                    "lead when the tube moves up, those of type 4 along -x")
#: The paper's findings (Section 5.2), in its words as this project summarises them.
FINDINGS: tuple[str, ...] = (
    "stick-slip much more frequent for the auxetic SN, AN than for SP, AP",
    "larger mean force for the auxetic tubes (they bulge into the foam)",
    "SN and SP comparable up and down",
    "AN: larger force and denser peaks going down, where the small pop-ups engage",
    "AP: larger force and more peaks going up, the large pop-ups engaging",
    "anisotropy much smaller than Rafsanjani et al.'s kirigami, stick-slip both ways",
)


@dataclass(frozen=True)
class Finding:
    """One scored finding: ``number`` (1–6), the paper's ``finding``, the ``verdict`` ("reproduced",
    "contradicted" or "not testable"), the ``evidence`` in words with its numbers, and the ``source``
    of the numbers ("strip", "tubes" or "")."""

    number: int
    finding: str
    verdict: str
    evidence: str
    source: str

    def to_dict(self) -> dict:
        return asdict(self)


def tube_numbers(pred, summary: dict | None = None) -> dict:
    """What the scores read of one tube prediction: ``up``/``down`` mean |force| of the second half of
    each stroke (N), ``anisotropy`` (down over up), slip events per mm of travel; with ``summary``
    (:func:`kiriskin.friction.trace.summary`) the lab reduction's steady means and anisotropy instead,
    and its peaks per stroke."""
    out = {}
    for key, d in (("up", 1), ("down", -1)):
        f = np.abs(pred.force_N[pred.direction == d])
        out[key] = float(np.mean(f[len(f) // 2:])) if len(f) else float("nan")
    out["anisotropy"] = out["down"] / out["up"] if out["up"] > 0 else float("nan")
    travel = float(np.sum(np.abs(np.diff(pred.displacement_mm)))) if len(pred.displacement_mm) > 1 else 0.0
    events = sum(len(v) for v in pred.slip_events.values())
    out["events"] = events
    out["events_per_mm"] = events / travel if travel > 0 else float("nan")
    if summary is not None:  # the lab reduction's steady means, as the report's tables give them
        out["peaks_up"], out["peaks_down"] = summary.get("peaks_up"), summary.get("peaks_down")
        up, down = summary.get("up_mean_N"), summary.get("down_mean_N")
        if up is not None and down is not None and np.isfinite(up) and np.isfinite(down) and up != 0:
            out["up"], out["down"], out["anisotropy"] = abs(up), abs(down), abs(down) / abs(up)
    return out


def _fmt(v) -> str:
    return "n/a" if v is None or not np.isfinite(v) else f"{v:.3g}"


def score(strip=None, tubes: dict | None = None) -> list[Finding]:
    """The six findings judged on a :class:`~kiriskin.friction.strip.StripResult` (any designs; those
    named SN, SP, AN, AP are read) and ``tubes``: ``{name: tube_numbers(...)}`` for the tubes dragged."""
    tubes = dict(tubes or {})
    a_strip = {}
    if strip is not None:
        for d, a in zip(strip.designs, strip.anisotropy):
            if d.name in ("SN", "SP", "AN", "AP") and np.isfinite(a):
                a_strip[d.name] = float(a)
    have = lambda *names: all(n in tubes for n in names)  # noqa: E731
    rows = []

    # 1 and 2: the four tubes
    if have("SN", "SP", "AN", "AP"):
        ev = {n: tubes[n]["events_per_mm"] for n in ("SN", "SP", "AN", "AP")}
        text = "slip events per mm: " + ", ".join(f"{n} {_fmt(v)}" for n, v in ev.items())
        verdicts, few = [], []
        for aux, other in (("SN", "SP"), ("AN", "AP")):
            more = aux if ev[aux] > ev[other] else other  # the tube the comparison calls the more frequent
            count = tubes[more].get("events")
            if count is not None and count < MIN_EVENTS:
                verdicts.append("not testable")
                few.append(f"{aux}/{other}")
            else:
                verdicts.append("reproduced" if more == aux else "contradicted")
        if "contradicted" in verdicts:
            verdict = "contradicted"
        elif few:
            verdict = "not testable"
            text += (f"; {' and '.join(few)}: fewer than {MIN_EVENTS} slip events in the tube that slips more "
                     f"(in each, where they tie): too few events to compare rates")
        else:
            verdict = "reproduced"
        rows.append(Finding(1, FINDINGS[0], verdict, text, "tubes"))
        mean = {n: 0.5 * (tubes[n]["up"] + tubes[n]["down"]) for n in ("SN", "SP", "AN", "AP")}
        ok = mean["SN"] > mean["SP"] and mean["AN"] > mean["AP"]
        rows.append(Finding(2, FINDINGS[1], "reproduced" if ok else "contradicted",
                            "mean force magnitude (N): " + ", ".join(f"{n} {_fmt(v)}" for n, v in mean.items()), "tubes"))
    else:
        why = "needs the four tubes SN, SP, AN, AP dragged"
        rows.append(Finding(1, FINDINGS[0], "not testable", why + " (the strip slides steadily: no stick-slip)", ""))
        rows.append(Finding(2, FINDINGS[1], "not testable", why + " (the strip has no bulge)", ""))

    # 3: symmetric designs
    if have("SN", "SP"):
        a = {n: tubes[n]["anisotropy"] for n in ("SN", "SP")}
        src = "tubes"
    elif "SN" in a_strip and "SP" in a_strip:
        a = {n: a_strip[n] for n in ("SN", "SP")}
        src = "strip"
    else:
        a = None
    if a is None:
        rows.append(Finding(3, FINDINGS[2], "not testable", "needs SN and SP (strip or tubes)", ""))
    else:
        ok = all(abs(v - 1.0) <= COMPARABLE for v in a.values())
        note = " (the strip's mirror law makes a symmetric design's exactly 1)" if src == "strip" else ""
        rows.append(Finding(3, FINDINGS[2], "reproduced" if ok else "contradicted",
                            "anisotropy down/up: " + ", ".join(f"{n} {_fmt(v)}" for n, v in a.items())
                            + f", comparable within {COMPARABLE:g}" + note, src))

    # 4 and 5: the asymmetric designs' direction
    for number, name, want_down in ((4, "AN", True), (5, "AP", False)):
        text = FINDINGS[number - 1]
        parts, verdicts, srcs = [], [], []
        for src, a in (("strip", a_strip.get(name)), ("tube", tubes.get(name, {}).get("anisotropy"))):
            if a is None or not np.isfinite(a):
                continue
            larger_down = a > 1.0
            verdicts.append(larger_down == want_down)
            parts.append(f"{src} anisotropy {_fmt(a)} (larger force {'down' if larger_down else 'up'})")
            srcs.append(src + "s" if src == "tube" else src)
        t = tubes.get(name, {})
        pu, pd = t.get("peaks_up"), t.get("peaks_down")
        if pu is not None and pd is not None:
            verdicts.append(pd != pu and (pd > pu) == want_down)  # equal counts are not "more" either way
            parts.append(f"tube peaks per stroke up {_fmt(pu)}, down {_fmt(pd)}")
        if not verdicts:
            rows.append(Finding(number, text, "not testable", f"needs {name} (strip or tube)", ""))
            continue
        if not all(verdicts) and any(verdicts):
            parts.append("in part only")
        rows.append(Finding(number, text, "reproduced" if all(verdicts) else "contradicted", "; ".join(parts),
                            " and ".join(srcs)))

    rows.append(Finding(6, FINDINGS[5], "not testable",
                        "kiriskin holds no measured anisotropy of another kirigami skin to compare with: Rafsanjani et "
                        "al. (Sci. Robot. 2018) give their forward and backward friction in figures only, Branyan et "
                        "al. (Front. Robot. AI 2022) lateral-to-cranial ratios above 4, another direction", ""))
    return rows


def markdown(rows: list[Finding], caption: str) -> str:
    """The scored findings as a Markdown table under ``caption``, with the orientation convention."""
    lines = [caption, "", f"Orientation: {ORIENTATION}.", "",
             "| # | the paper found | kiriskin | verdict |", "|---|---|---|---|"]
    for r in rows:
        src = f" ({r.source})" if r.source else ""
        lines.append(f"| {r.number} | {r.finding} | {r.evidence}{src} | **{r.verdict}** |")
    return "\n".join(lines) + "\n"


def docs_table(strip, tubes: dict, setup, n_axial: int) -> str:
    """The table of ``docs/friction.md``: the findings scored on ``strip`` and on the tube predictions
    ``tubes`` (``{name: TubePrediction}``) dragged with ``setup`` on ``n_axial`` × 4 tubes."""
    foam = "a flat foam" if setup.roughness_rms == 0 else f"a rough foam ({setup.roughness_rms:g} mm RMS)"
    caption = (f"Scored on the periodic strip (default setup) and on {n_axial} x 4 tubes of SN, SP, AN, AP opened "
               f"to the paper's 8 % axial strain, dragged {setup.stroke_mm:g} mm up and down on {foam} at "
               f"{setup.per_mm:g} increments per mm (the coarse drags of tests/test_friction_tube.py; "
               f"not the paper's 5 x 4 tubes and 30 mm strokes on rough foam).")
    return markdown(score(strip, {n: tube_numbers(p) for n, p in tubes.items()}), caption)


def tubes_table(tubes: dict) -> str:
    """A Markdown table of tube predictions (``{name: TubePrediction}``): the second-half means of each
    stroke, the anisotropy, the mean normal force, slip events, pop-downs and the energy created."""
    lines = ["| design | up (N) | down (N) | anisotropy down/up | mean normal (N) | slip events up / down | pops down "
             "| energy created |", "|---|---|---|---|---|---|---|---|"]
    for name, p in tubes.items():
        t = tube_numbers(p)
        down = -t["down"]
        pops = 0 if p.popped_down is None else len(p.popped_down)
        created = float("nan") if p.energy is None else p.energy.created
        lines.append(f"| {name} | {t['up']:.4g} | {down:.4g} | {t['anisotropy']:.3g} | {float(np.mean(p.normal_N)):.3g} | "
                     f"{len(p.slip_events.get('up', []))} / {len(p.slip_events.get('down', []))} | {pops} | "
                     f"{created:.3f} |")
    return "\n".join(lines) + "\n"


def crease_table(strips: dict, tubes: dict) -> str:
    """A Markdown table of how the predictions move from one fold stiffness to another:
    ``strips = {label: StripResult}`` and ``tubes = {label: {name: TubePrediction}}``, two labels each
    (the first the reference), the same designs in each. Per design: the strip's anisotropy and normal
    force, the tube's up force, anisotropy and mean normal force, each as ``first → second``."""
    (a, sa), (b, sb) = strips.items()
    (_, ta), (_, tb) = tubes.items()
    da = {d["design"]: d for d in sa.to_dicts()}
    db = {d["design"]: d for d in sb.to_dicts()}
    lines = [f"| design | strip: anisotropy down/up ({a} → {b}) | strip: normal (N) | tube: up (N) "
             "| tube: anisotropy down/up | tube: mean normal (N) |", "|---|---|---|---|---|---|"]
    for name in ta:
        x, y = tube_numbers(ta[name]), tube_numbers(tb[name])
        na, nb = float(np.mean(ta[name].normal_N)), float(np.mean(tb[name].normal_N))
        lines.append(f"| {name} | {da[name]['anisotropy']:.4f} → {db[name]['anisotropy']:.4f} "
                     f"| {da[name]['normal_N']:.4g} → {db[name]['normal_N']:.4g} | {x['up']:.4g} → {y['up']:.4g} "
                     f"| {x['anisotropy']:.3f} → {y['anisotropy']:.3f} | {na:.3g} → {nb:.3g} |")
    return "\n".join(lines) + "\n"
