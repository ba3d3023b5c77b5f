"""Central finite differences of the contact forces: the independent route of the contact tangent tests."""

from __future__ import annotations

import numpy as np

from kiriskin.sim.contact.law import respond


def fd_tangent(setup, x, off, state, slip, step: float) -> np.ndarray:
    """``-∂f/∂x`` per contact node (n, 3, 3) by central differences of :func:`respond` at positions ``x``,
    checking that no node changes between stick and slip across the steps (``slip`` the base state's)."""
    K = np.zeros((len(x), 3, 3))
    for j in range(3):
        e = np.zeros(3)
        e[j] = step
        rp = respond(setup, x + e, off, state, tangent=False)
        rm = respond(setup, x - e, off, state, tangent=False)
        assert np.array_equal(rp.slip, slip) and np.array_equal(rm.slip, slip)
        K[:, :, j] = -(rp.force - rm.force) / (2 * step)
    return K


def surfaces(plane, wavelength: float, correlation: float) -> dict:
    """The tangent tests' three surfaces over ``plane``: the plane, a sinusoid of ``wavelength`` and a
    random profile of ``correlation`` length (mm)."""
    from kiriskin.sim.contact import RandomProfile, RoughPlane, SinusoidalProfile

    return {
        "plane": plane,
        "sinusoid": RoughPlane(plane=plane, profile=SinusoidalProfile(amplitude=0.2, wavelength=wavelength,
                                                                      direction=(1, 0.3, 0))),
        "random": RoughPlane(plane=plane, profile=RandomProfile(rms=0.1, correlation_length=correlation, seed=3,
                                                                extent=20.0, n_modes=64)),
    }


def anchors_around(plane, y: np.ndarray, size: float, rng) -> np.ndarray:
    """Slip anchors at ``size`` (mm) from the points ``y`` (surface frame) in random directions of ``plane``:
    a tangential elastic gap of that size (stick when it is small, slip when it is large)."""
    t1, t2, _ = plane.frame
    dirs = rng.normal(size=(len(y), 2))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    return y + size * (dirs[:, :1] * t1 + dirs[:, 1:] * t2)
