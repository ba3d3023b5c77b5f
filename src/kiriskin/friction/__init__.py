"""Friction from geometry: the paper's drag test predicted from a design (``docs/friction.md``).

One module per concept::

    params   DragSetup: the test's parameters, their defaults and sources (foam, µ, roughness, gap)
    tube     predict_tube: the 5 × 4 tube opened, held by the rod and dragged along the foam
    trace    the prediction as lab CSV files, reduced by the lab friction reduction
    strip    predict_strip: the fast periodic-strip predictor, many designs per solve
    plots    the figure of a prediction
    backend  predict(specimen, drag): the one entry from kiriskin.specimen
    map_eval the "friction" map evaluator (registers itself with kiriskin.maps)
    rft      granular resistive force theory (Li et al. 2013, Treers et al. 2021) over facets
    sand     predict_sand: the opened tube buried in dry grains, dragged up and down
    medium   medium_from_name("foam" | "sand"): a DragSetup or a Sand

The contact mechanics are :mod:`kiriskin.sim.contact`'s; this package only sets up the test.
"""

from kiriskin.friction.backend import predict
from kiriskin.friction.params import DragSetup
from kiriskin.friction.strip import StripSetup, predict_strip
from kiriskin.friction.tube import predict_tube

__all__ = ["DragSetup", "StripSetup", "predict", "predict_strip", "predict_tube"]
