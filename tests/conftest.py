import os
import sys
from pathlib import Path

import numpy as np
import pytest

# tests/ holds helper models (fourbar.py); make them importable
sys.path.insert(0, str(Path(__file__).parent))
os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


@pytest.fixture(scope="module")
def robot():
    from psp3_pin import Psp3

    return Psp3()


@pytest.fixture(scope="module")
def nonsym():
    from common import NONSYM

    from psp3_pin import Psp3

    return Psp3(NONSYM)


@pytest.fixture(scope="module", params=["seed", "aggressive"])
def motion(request, robot):
    from psp3_pin.trajectories import aggressive, seed

    law = seed(robot.params) if request.param == "seed" else aggressive(robot.params)
    return law.sample(41)


@pytest.fixture(scope="module")
def chromium():
    """Headless chromium for the real-browser tests (see tests/browser.py)."""
    from browser import find_chromium

    return find_chromium()
