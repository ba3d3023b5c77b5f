"""Write the worked example of docs/calibrate.md: three tension trials of the SN periodic cell made by
the bar-and-hinge model itself at a known fold stiffness (1.5 × the default's), with a 3 % scale
factor per trial and 3 % white noise — SYNTHETIC, labelled so in every file (the readers and the
figure then say so), with a known answer for the fit.

    .venv/bin/python scripts/make_calibration_example.py [--out examples/calibrate/SN_cell]

The output is the same on every run (seeded); tests/test_calibrate.py checks that the files are
what this script writes and that the docs' example line is what `kiriskin calibrate` prints on them.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "examples" / "calibrate" / "SN_cell"
#: The known answer: the default's connector stiffness times this.
TRUTH_FACTOR = 1.5
#: The cell's pull (mm), samples per trial, trials, seed.
U_MAX, SAMPLES, TRIALS, SEED = 1.5, 150, 3, 20261224
#: Trial-to-trial scale factor and per-sample noise (fractions of the force).
SCATTER = NOISE = 0.03
#: Decimals written (mm, N): a test machine's resolution.
DECIMALS = {"displacement": 4, "force": 6}
LABEL = ("SYNTHETIC example made by kiriskin scripts/make_calibration_example.py from the bar-and-hinge model "
         "(fold_k = {k:.6g} N mm/rad); not a measurement")


def truth() -> float:
    """The fold stiffness the example's trials were made with (N·mm/rad)."""
    from kiriskin import catalogue
    from kiriskin.calibrate.fit import default_fold_k
    from kiriskin.sim.backend import preset_for
    from kiriskin.specimen import Cell, Specimen

    spec = Specimen(catalogue.get("SN"), Cell())
    return TRUTH_FACTOR * default_fold_k(spec, preset_for(spec))


def write(out: Path = OUT) -> list[Path]:
    from kiriskin import catalogue
    from kiriskin.calibrate.fit import model_curve
    from kiriskin.lab.writers import write_trace
    from kiriskin.sim.backend import preset_for
    from kiriskin.specimen import Cell, Specimen

    spec = Specimen(catalogue.get("SN"), Cell())
    k = truth()
    u, f, done, msg = model_curve(spec, preset_for(spec).with_(fold_k=k), U_MAX)
    if not done:
        raise SystemExit(f"the model run stopped: {msg}")
    rng = np.random.default_rng(SEED)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    for i in range(TRIALS):
        x = np.linspace(0.0, u[-1], SAMPLES)
        F = (1 + SCATTER * rng.standard_normal()) * np.interp(x, u, f) + NOISE * f[-1] * rng.standard_normal(x.size)
        files.append(write_trace(out / f"trial{i + 1}.csv", x * 1e-3, F, metadata={"": LABEL.format(k=k)},
                                 decimals=DECIMALS))
    return files


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args()
    for p in write(args.out):
        print(f"wrote {p}")


if __name__ == "__main__":
    main()
