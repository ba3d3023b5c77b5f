"""CHOLMOD through cvxopt from several threads: its options are one global dict, so the calls take
turns (kiriskin.sim.ordering._CHOLMOD_LOCK); every thread gets the serial answer."""

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
import scipy.sparse as sp

from kiriskin.sim import ordering


def test_cholesky_solves_from_threads_equal_the_serial_ones():
    cvx = ordering.cvxopt_module()
    if cvx is None:
        pytest.skip("cvxopt (the cholmod extra) is not installed")
    rng = np.random.default_rng(3)
    n = 400
    A = sp.random(n, n, density=0.01, random_state=4, format="csc")
    K = (A @ A.T + sp.identity(n) * n).tocsc()
    K.sort_indices()
    lower = sp.tril(K).tocsc()
    pattern = ordering.CholeskyPattern(cvx, lower.indptr, lower.indices)
    bs = rng.standard_normal((16, n))

    def solve(b):
        f = pattern.factor(lower.data)
        return f.solve(b)

    serial = [solve(b) for b in bs]
    with ThreadPoolExecutor(4) as ex:
        threaded = list(ex.map(solve, bs))
    for x, y, b in zip(serial, threaded, bs):
        np.testing.assert_array_equal(x, y)
        np.testing.assert_allclose(K @ x, b, rtol=1e-9, atol=1e-9)


def test_a_second_thread_waits_for_the_first_ones_cholmod_options():
    """Inside the context every thread sees this module's options; a second thread does not
    enter while the first is inside (without the lock it would, and the first's exit would put
    the caller's options back under the second's factorisation)."""
    import threading
    import time

    cvx = ordering.cvxopt_module()
    if cvx is None:
        pytest.skip("cvxopt (the cholmod extra) is not installed")
    inside, events = threading.Event(), []

    def first():
        with ordering._cholmod_options(cvx.cholmod) as ch:
            inside.set()
            time.sleep(0.3)
            events.append(("first leaves", all(ch.options.get(k) == v for k, v in ordering._CHOLMOD_OPTIONS.items())))

    def second():
        inside.wait()
        with ordering._cholmod_options(cvx.cholmod) as ch:
            events.append(("second enters", all(ch.options.get(k) == v for k, v in ordering._CHOLMOD_OPTIONS.items())))

    threads = [threading.Thread(target=first), threading.Thread(target=second)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert events == [("first leaves", True), ("second enters", True)]
