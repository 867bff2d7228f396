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
