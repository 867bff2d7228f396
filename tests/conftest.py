import os
import sys
from pathlib import Path

import numpy as np
import pytest

# tests/ holds helper models (fourbar.py); make them importable
sys.path.insert(0, str(Path(__file__).parent))
os.environ.setdefault("MPLBACKEND", "Agg")
# every call the compiled kernel covers runs on both paths and is compared (1e-10 relative,
# noc.compiled.agree); NOC_KERNEL=python runs the suite without a kernel built
os.environ.setdefault("NOC_KERNEL", "compare")


class MissingExtra(pytest.Module):
    """A test file that cannot run here: skipped (or failed, see tests/extras.py) with why."""

    reason = ""
    fail = False

    def collect(self):
        if self.fail:
            pytest.fail(self.reason, pytrace=False)
        pytest.skip(self.reason)


def pytest_pycollect_makemodule(module_path, parent):
    """A file that needs an absent optional extra is not imported: see tests/extras.py."""
    from extras import missing

    why = missing(Path(module_path))
    if why is None:
        return None
    module = MissingExtra.from_parent(parent, path=Path(module_path))
    module.reason, module.fail = why
    return module


@pytest.fixture(autouse=True)
def _noc_kernel_read_afresh(monkeypatch):
    """NOC_KERNEL is read once and kept (noc.compiled.reset_path): read it afresh in each test.

    A test that sets or deletes it through ``monkeypatch`` gets it read again at once, and the
    value kept is forgotten again after the test, once monkeypatch has restored the variable
    (its undo runs last in, first out: the _path recorded here is restored after the variables).
    """
    from noc.compiled import loader

    loader.reset_path()
    monkeypatch.setattr(loader, "_path", None)
    def rereading(change):
        def reread(*args, **kwargs):
            change(*args, **kwargs)
            loader.reset_path()

        return reread

    monkeypatch.setenv, monkeypatch.delenv = (rereading(monkeypatch.setenv),
                                              rereading(monkeypatch.delenv))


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
