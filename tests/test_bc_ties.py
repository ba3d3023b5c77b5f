"""LinearTie: a node's dofs as a linear combination of other nodes' (the constraint map, its errors)."""

import numpy as np
import pytest

from kiriskin.errors import KiriskinError
from kiriskin.sim.bc import LinearTie, Support, dof_map


def test_linear_tie_rows_are_its_terms_and_chain_through_other_ties():
    """Node 2's x is node 0's minus half node 1's; node 3's x follows node 2's (so node 0's and node 1's);
    the other dofs stay unknowns of their own."""
    bcs = (LinearTie(2, ((0, 1.0), (1, -0.5)), "x"), LinearTie(3, ((2, 1.0),), "x"))
    dm = dof_map(4, bcs)
    q = np.arange(1.0, dm.n_free + 1)
    z = dm.expand(q, 0.0).reshape(4, 3)
    assert z[2, 0] == pytest.approx(z[0, 0] - 0.5 * z[1, 0])
    assert z[3, 0] == pytest.approx(z[2, 0])
    assert dm.n_free == 12 - 2


@pytest.mark.parametrize("tie", [LinearTie(1, ((1, 1.0),)), LinearTie(1, ((0, 1.0), (0, 1.0))), LinearTie(1, ())])
def test_linear_tie_needs_other_different_references(tie):
    with pytest.raises(KiriskinError, match="LinearTie"):
        dof_map(3, (tie,))


def test_a_tied_dof_cannot_also_be_supported():
    with pytest.raises(KiriskinError, match="constrained twice|already constrained"):
        dof_map(3, (Support(np.array([1]), "x"), LinearTie(1, ((0, 1.0),))))
