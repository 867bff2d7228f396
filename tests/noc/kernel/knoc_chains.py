"""The chains and motions of the tests of method noc, the regressor and the threads."""

import importlib
from pathlib import Path

import numpy as np
import pytest

import noc
from noc.compiled import loader

ROBOTS = Path(__file__).resolve().parents[3] / "robots"
FIVE = ROBOTS / "fivebar"

needs_kernel = pytest.mark.skipif(loader._load()[0] is None,
                                  reason="noc._kernel is not built here (pip install .)")


def _psp3(cut):
    from psp3_pin import Psp3

    return Psp3().chain(cut)


CHAINS = {
    "psp3-spherical": lambda: _psp3("spherical"),
    "psp3-platform": lambda: _psp3("platform"),
    "psp3-floating": lambda: _psp3("floating"),
    "fivebar-urdf": lambda: noc.chain_from_urdf(str(FIVE / "fivebar.urdf"),
                                                closures=str(FIVE / "fivebar.yaml")),
    "fivebar-mjcf": lambda: noc.chain_from_mjcf(str(FIVE / "fivebar.xml")),
    "3rps-mjcf": lambda: noc.chain_from_mjcf(str(ROBOTS / "3rps" / "rps3.xml")),
    "psp3-mjcf": lambda: noc.chain_from_mjcf(str(ROBOTS / "psp3" / "psp3.xml")),
    "delta-mjcf": lambda: noc.chain_from_mjcf(str(ROBOTS / "delta" / "delta.xml")),
}


def built(name):
    chain = CHAINS[name]()
    chain.dof  # noqa: B018 (counts the mobility, as the first call of any function does)
    return chain


def motion(chain, n, amp=0.01):
    """A smooth motion of n samples near the reference, (n, na) each, no zero velocity."""
    qa0 = chain.qa_of(chain.q_reference)
    t = np.linspace(0.0, 1.0, n)[:, None]
    w = np.linspace(1.0, 2.0, chain.na)[None, :]
    qa = qa0 + amp * np.sin(w * t)
    dqa = amp * w * np.cos(w * t) + 0.003
    ddqa = -amp * w**2 * np.sin(w * t)
    return qa, dqa, ddqa


def close(a, b, rtol=1e-10):
    a, b = np.asarray(a), np.asarray(b)
    scale = max(float(np.abs(a).max()), float(np.abs(b).max()), 1e-300)
    return float(np.abs(a - b).max()) <= rtol * scale


def spied(monkeypatch, where, real):
    """Replace ``where`` (module.name) by a spy of ``real``: the list of whether each call ran
    compiled (returned a result)."""
    module, name = where.rsplit(".", 1)
    calls = []

    def spy(*a):
        out = real(*a)
        calls.append(out is not None)
        return out

    monkeypatch.setattr(importlib.import_module(module), name, spy)
    return calls


class Off:
    """A real kernel whose results of the calls named ``prefix*`` are off by 1e-9 relative."""

    def __init__(self, real, prefix):
        object.__setattr__(self, "_real", real)
        object.__setattr__(self, "_prefix", prefix)

    def __getattr__(self, name):
        attr = getattr(self._real, name)
        if not name.startswith(self._prefix):
            return attr
        return lambda *a: np.asarray(attr(*a)) * (1.0 + 1e-9)

    def __setattr__(self, name, value):  # literal, threads: on the real kernel
        setattr(self._real, name, value)
