import numpy as np
import pytest

from components.parts import cross_structure as ts
from components.fe import FEModel
from components.fe.materials import Material
from components.fe.mesh import box_union_mesh

STEEL = Material("steel", E=210e9, nu=0.3, rho=7800.0, eta=0.01)


@pytest.fixture(scope="session", autouse=True)
def component_cache(tmp_path_factory):
    """Reduced parts are cached in a folder of the test session, never in the user's cache (subprocesses
    inherit it). The xdist workers of one run share it: a part one reduces (the car body, 27 s) the other
    loads, and the cache writes each entry atomically, so two workers writing one key both leave it whole."""
    import os

    base = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        base = base.parent  # the run's folder, above each worker's popen-gw<N>
    folder = base / "uci_cache"
    folder.mkdir(exist_ok=True)
    with pytest.MonkeyPatch.context() as mp:  # restored when the session ends
        mp.setenv("UCI_CACHE", str(folder))
        yield


@pytest.fixture(scope="session")
def structure():
    """The coarse test structure (h = 20 mm, hex2), E_rel = 1e-4."""
    return ts.build(h=0.02, e_rel=1e-4)


@pytest.fixture
def bar():
    """A 0.2 × 0.04 × 0.02 m steel bar, hex2, coarse."""
    return FEModel(box_union_mesh([("bar", (0, 0, 0), (0.2, 0.04, 0.02))], 0.02), STEEL, order=2)


def rng():
    return np.random.default_rng(1234)
