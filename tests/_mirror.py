"""The tube's mirror law, the check shared by the tests of its contact points and of its foams."""

from __future__ import annotations

import numpy as np


def assert_tube_mirror_law(setup, tol: float, n_axial: int = 3) -> None:
    """AP dragged with ``setup`` and its mirror image dragged the other way first: the same drag, mirrored
    (rod forces opposite, normal forces equal, to ``tol`` of the largest)."""
    from kiriskin import catalogue
    from kiriskin.friction.tube import predict_tube

    ap = catalogue.get("AP")
    a = predict_tube(ap, setup, n_axial=n_axial)
    b = predict_tube(ap.mirrored(), setup.with_(first="down"), n_axial=n_axial)
    assert a.message == b.message == ""
    assert len(a.force_N) == len(b.force_N)
    np.testing.assert_allclose(b.force_N, -a.force_N, atol=tol * np.max(np.abs(a.force_N)))
    np.testing.assert_allclose(b.normal_N, a.normal_N, atol=tol * np.max(np.abs(a.normal_N)))
