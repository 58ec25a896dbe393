import numpy as np
import pytest

from components import test_structure as ts
from components.fe import FEModel
from components.materials import Material
from components.mesh import box_union_mesh

STEEL = Material("steel", E=210e9, nu=0.3, rho=7800.0, eta=0.01)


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
