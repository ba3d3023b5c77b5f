"""``kiriskin calibrate``: the bar-and-hinge model fitted to a user's own tension test
(:mod:`kiriskin.calibrate.fit`), its figure (:mod:`kiriskin.calibrate.plots`); the calibrated
preset is written and read by :mod:`kiriskin.sim.presetio`."""

from kiriskin.calibrate.fit import PARAMETERS, Calibration, calibrate, default_fold_k, model_curve

__all__ = ["PARAMETERS", "Calibration", "calibrate", "default_fold_k", "model_curve"]
