"""Frictional contact of a bar-and-hinge model with rigid counter-surfaces (see ``docs/contact.md``).

One module per concept::

    surfaces     Plane, RoughPlane with SinusoidalProfile / RandomProfile: gap, normal, curvature
    foundation   Winkler layer (the paper's foam), crushable and tabulated foams, tributary areas
    pasternak    a foam with a shear layer: the points' forces coupled (a complementarity problem)
    quadrature   contact points on the facets (Contact(subdivisions=s)): faces and edges, not only nodes;
                 CornerRefinement, finer points where the foam can reach
    law          Contact parameters; penalty / augmented Lagrangian normal contact, Coulomb
                 friction by return mapping, consistent (unsymmetric) tangent
    dynamics     HHT-α parameters, lumped mass, the dynamic crossing of instabilities
    driver       Step, run_steps and run_branches (its Stepping CONTACT, Inertia, Batch), ContactHistory,
                 slip events
"""

from kiriskin.sim.contact.driver import (CONTACT, Batch, ContactHistory, Inertia, Step, run_branches, run_steps,
                                        slip_events)
from kiriskin.sim.contact.dynamics import Crossing, Dynamics, lumped_mass
from kiriskin.sim.contact.foundation import CrushableFoam, Foundation, TabulatedFoam, Winkler, tributary_area
from kiriskin.sim.contact.pasternak import Pasternak
from kiriskin.sim.contact.law import Contact, ContactState, respond
from kiriskin.sim.contact.quadrature import CornerRefinement
from kiriskin.sim.contact.surfaces import Plane, RandomProfile, RoughPlane, SinusoidalProfile

__all__ = ["Plane", "RoughPlane", "SinusoidalProfile", "RandomProfile", "Winkler", "CrushableFoam", "TabulatedFoam",
           "Pasternak", "Foundation", "Contact", "Step",
           "run_steps", "run_branches", "ContactHistory", "Dynamics", "Crossing", "lumped_mass", "tributary_area",
           "ContactState", "respond", "slip_events", "Inertia", "Batch", "CONTACT", "CornerRefinement"]
