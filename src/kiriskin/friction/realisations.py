"""The tube's drag over realisations of the rough foam: a spread of the anisotropy, not one draw.

The paper's drag over 30 mm of rough foam is a chain of snaps whose branches depend on the foam's
realisation (``DragSetup.seed``) and on the increment: four foams of the default roughness gave
anisotropies from 0.49 to 0.56 for the 5 × 4 AP tube (docs/notes: drag-refinement). One drag is one
draw. :func:`predict_realisations` runs the same drag on each seed of ``seeds`` — the same test on
other strips of the same foam — and reports per seed the drag's summary
(:func:`kiriskin.friction.trace.summary`) and over the seeds whose drag completed the anisotropy's
mean, sample SD (n − 1), range and the share with the up force the larger (anisotropy < 1).

A drag that stops (its ``message``) or whose trace cannot be reduced is listed under ``stopped``
with its reason and left out of the statistics, never counted as a number.

Drags go through the maps' executor (:func:`kiriskin.maps.store.run_indexed`): ``workers`` local
threads, or a Dask ``scheduler`` (``"local"``: a LocalCluster of ``workers`` processes). Each drag
is minutes for the paper's tube; a seed's result does not depend on the executor or the order the
drags finish.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from kiriskin.errors import bad_value, require_counts

#: The most foams one call drags (each drag of the paper's tube takes minutes).
MAX_SEEDS: int = 1000


def _check_seeds(name: str, seeds: Sequence[int], value, note: str = "") -> tuple[int, ...]:
    """``seeds`` as a tuple if there are at least two, distinct and >= 0; else the error naming ``name``."""
    seeds = tuple(int(s) for s in seeds)
    if len(seeds) < 2 or len(set(seeds)) != len(seeds) or min(seeds) < 0:
        raise bad_value(name, "at least two distinct seeds >= 0" + note, value)
    if len(seeds) > MAX_SEEDS:
        raise bad_value(name, f"at most {MAX_SEEDS} seeds", value)
    return seeds


def parse_seeds(text: str) -> tuple[int, ...]:
    """Seeds from ``"0,1,2"`` or ``"0-3"`` (inclusive) or a mix (``"0-2,7"``); at least two, distinct.

    >>> parse_seeds("0-3"), parse_seeds("5,1-2")
    ((0, 1, 2, 3), (5, 1, 2))
    """
    spans: list[tuple[int, int]] = []  # (first, last) of each part
    try:
        for part in str(text).split(","):
            part = part.strip()
            lo, hi = (int(v) for v in part.split("-", 1)) if "-" in part[1:] else (int(part),) * 2
            if hi < lo:
                raise ValueError(part)
            spans.append((lo, hi))
    except ValueError:
        raise bad_value("--seeds", "comma-separated seeds or ranges (0,1,2 or 0-3), each an integer >= 0",
                        text) from None
    if sum(hi - lo + 1 for lo, hi in spans) > MAX_SEEDS:  # before a range is spelled out
        raise bad_value("--seeds", f"at most {MAX_SEEDS} seeds", text)
    seeds = [s for lo, hi in spans for s in range(lo, hi + 1)]
    return _check_seeds("--seeds", seeds, text, " (one seed is --seed)")


@dataclass(frozen=True)
class Realisations:
    """The drag of one design on each seed: ``runs`` the completed drags' summaries by seed (in the
    order of ``seeds``), ``stopped`` ``{seed: reason}`` of those that did not complete."""

    design: str
    seeds: tuple[int, ...]
    runs: dict
    stopped: dict

    @property
    def anisotropy(self) -> np.ndarray:
        """The completed drags' anisotropies, in the order of ``seeds``."""
        return np.array([self.runs[s]["anisotropy"] for s in self.seeds if s in self.runs], float)

    def to_dict(self) -> dict:
        a = self.anisotropy
        n = len(a)
        f = lambda v: None if not np.isfinite(v) else float(v)  # noqa: E731
        return {
            "design": self.design, "seeds": list(self.seeds), "completed": n,
            "stopped": {str(k): v for k, v in self.stopped.items()},
            "anisotropy_mean": f(a.mean()) if n else None,
            "anisotropy_sd": f(a.std(ddof=1)) if n > 1 else None,
            "anisotropy_min": f(a.min()) if n else None, "anisotropy_max": f(a.max()) if n else None,
            "up_larger_share": float(np.mean(a < 1.0)) if n else None,
            "runs": {str(s): self.runs[s] for s in self.seeds if s in self.runs},
        }


def _drag(specimen, setup, model, seed: int, csv: str | Path | None):
    """``(summary or None, reason or None)`` of one drag on foam ``seed``."""
    from kiriskin.errors import KiriskinError
    from kiriskin.friction.backend import predict
    from kiriskin.friction.trace import reduce_prediction, summary
    from kiriskin.specimen import Drag

    try:
        pred = predict(specimen, Drag(setup.with_(seed=seed)), model=model)
        folder = None if csv is None else Path(csv) / f"seed_{seed}"
        out = summary(pred, reduce_prediction(pred, folder))
    except KiriskinError as e:
        return None, str(e)
    if out["message"]:
        return None, out["message"]
    return out, None


def predict_realisations(specimen, setup, seeds: Sequence[int], *, model=None, workers: int = 1, scheduler=None,
                         csv: str | Path | None = None,
                         progress: Callable[[int], None] | None = None) -> Realisations:
    """Drag ``specimen`` (a :class:`~kiriskin.specimen.Specimen` with a :class:`~kiriskin.specimen.Tube`
    layout) with ``setup`` (a :class:`~kiriskin.friction.params.DragSetup`; its ``seed`` is replaced by each
    of ``seeds``) and ``model`` (the skin's bar-and-hinge model, :func:`kiriskin.friction.backend.predict`).
    ``csv``: a folder that gets each seed's traces in ``seed_S/``. ``progress(done)`` after each drag.
    """
    from kiriskin.maps.store import run_indexed

    seeds = _check_seeds("seeds", seeds, seeds)
    if specimen.layout.kind != "tube":
        raise bad_value("specimen", "a tube (Tube(...)): the foam's realisations are the tube's drag; the "
                        "strip's foam is flat", specimen.layout)
    require_counts(workers=workers)

    done = run_indexed(lambda i: _drag(specimen, setup, model, seeds[i], csv), len(seeds), scheduler=scheduler,
                       workers=int(workers), on_result=None if progress is None else (lambda i, r, k: progress(k)))
    runs = {s: out for s, (out, _) in zip(seeds, done) if out is not None}  # run_indexed keeps the seeds' order
    stopped = {s: why for s, (out, why) in zip(seeds, done) if out is None}
    name = specimen.design.name or specimen.design.label()
    return Realisations(name, seeds, runs, stopped)


def table(r: Realisations) -> str:
    """A text table: one line per seed, then the spread."""
    lines = [f"{r.design}: the drag on {len(r.seeds)} realisations of the foam",
             "  seed   up (N)    down (N)  anisotropy  slip events up/down  peaks up/down"]
    for s in r.seeds:
        if s in r.runs:
            o = r.runs[s]
            lines.append(f"  {s:4d}  {o['up_mean_N']:8.4f}  {o['down_mean_N']:8.4f}  {o['anisotropy']:10.4f}  "
                         f"{o['slip_events_up']:>9d} / {o['slip_events_down']:<9d} "
                         f"{o['peaks_up']:g} / {o['peaks_down']:g}")
        else:
            lines.append(f"  {s:4d}  stopped: {r.stopped[s]}")
    d = r.to_dict()
    if d["completed"]:
        sd = "" if d["anisotropy_sd"] is None else f", SD {d['anisotropy_sd']:.4f}"
        lines.append(f"  anisotropy over the {d['completed']} completed: mean {d['anisotropy_mean']:.4f}{sd}, "
                     f"range {d['anisotropy_min']:.4f}-{d['anisotropy_max']:.4f}; up force the larger in "
                     f"{d['up_larger_share']:.0%}")
    else:
        lines.append("  no drag completed")
    return "\n".join(lines)
