import os

import matplotlib
import pytest
from hypothesis import settings

matplotlib.use("Agg")
os.environ.setdefault("MPLBACKEND", "Agg")

# CI replays the same examples every run (a red CI must mean a change broke something);
# local runs keep exploring new random examples.
# No per-example deadline in either: the properties are about values, not time, and a busy
# machine (CI at load 4) made a 200 ms deadline fail a correct example.
settings.register_profile("ci", derandomize=True, deadline=None, print_blob=True)
settings.register_profile("dev", deadline=None)
settings.load_profile("ci" if os.environ.get("CI") else "dev")


def _install_ccx() -> str:
    """The Debian ``ccx`` (calculix-ccx), installed with apt-get when absent (as ``make test`` may)."""
    from _debian import debian_tool

    return debian_tool("ccx", "calculix-ccx")


@pytest.fixture(scope="session")
def ccx() -> str:
    """Path of CalculiX ``ccx`` (installed with apt-get when missing); FE tests take it."""
    return _install_ccx()


@pytest.fixture(scope="module")
def srv():
    """The explorer's server on a free port, for one test module (tests/test_explore_*.py)."""
    from kiriskin.explore import server

    s = server.start(port=0)
    yield s
    s.shutdown()
    s.server_close()


@pytest.fixture
def drag_setups(monkeypatch):
    """The DragSetups the friction CLI hands to the tube's drag, which stops there (a list filled as the
    CLI runs): what an option reaches, without the drag."""
    import kiriskin.friction.tube as tube

    seen = []

    def fake(design, setup, **kw):
        seen.append(setup)
        raise tube.AnalysisError("stop here")

    monkeypatch.setattr(tube, "predict_tube", fake)
    return seen
