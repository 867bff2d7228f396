"""The chains of the identification tests, each with a smooth motion of its actuated joints.

``CASES[name]()`` gives a :class:`Case`: the chain, the motion qa(t) (with its exact
derivatives) and the q_guess that picks the assembly mode (None: the chain's closed form).
The 3-PSP cuts come from ``psp3_pin`` (tests may use it; noc itself does not).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import fivebar
import floatingrod
import fourbar
import numpy as np

import noc

ROBOTS = Path(__file__).resolve().parents[3] / "robots"


@dataclass(frozen=True)
class Case:
    """A chain, its motion qa(t) -> (qa, dqa, ddqa) each (N, na), and the q_guess to use."""

    chain: noc.ClosedChain
    motion: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]
    guess: np.ndarray | None

    def sample(self, n: int, duration: float = 1.0):
        """(qa, dqa, ddqa) at n times over [0, duration]."""
        return self.motion(np.linspace(0.0, duration, n))


def sinusoids(qa0, amplitude, omega, phase=None):
    """qa(t) = qa0 + A sin(w t + phi) with its exact derivatives, (N, na) each."""
    qa0, amplitude, omega = (np.asarray(x, dtype=float) for x in (qa0, amplitude, omega))
    phase = np.zeros_like(qa0) if phase is None else np.asarray(phase, dtype=float)

    def motion(t):
        t = np.asarray(t, dtype=float)[:, None]
        s, c = np.sin(omega * t + phase), np.cos(omega * t + phase)
        return qa0 + amplitude * s, amplitude * omega * c, -amplitude * omega**2 * s

    return motion


@functools.cache
def psp3(cut: str) -> Case:
    from psp3_pin import Psp3

    chain = Psp3().chain(cut)
    # heave and tilts of a few cm, about 1 g of acceleration
    return Case(chain, sinusoids([0.5, 0.5, 0.5], [0.04, 0.05, 0.03],
                                 2 * np.pi * np.array([1.0, 1.3, 1.7]), [0.1, 1.0, 2.0]), None)


@functools.cache
def four_bar() -> Case:
    m = fourbar.model()
    q0 = noc.ClosedChain(m, noc.find_closures(m), ["crank"]).complete(
        np.array([0.3]), fourbar.guess(0.3))
    chain = noc.ClosedChain(m, noc.find_closures(m), ["crank"], q_reference=q0)
    return Case(chain, sinusoids([0.3], [0.8], [2 * np.pi * 1.5]), q0)


@functools.cache
def five_bar(kind: str = "weld") -> Case:
    m = fivebar.model(kind)
    qa0 = np.array([-1.2, -2.0])
    q0 = fivebar.configuration(m, qa0)
    chain = noc.ClosedChain(m, noc.find_closures(m), fivebar.ACTUATED, q_reference=q0)
    return Case(chain, sinusoids(qa0, [0.3, 0.25], 2 * np.pi * np.array([1.0, 1.6]),
                                 [0.0, 0.5]), q0)


@functools.cache
def delta() -> Case:
    chain = noc.chain_from_urdf(ROBOTS / "delta" / "delta.urdf",
                                closures=ROBOTS / "delta" / "delta.yaml")
    return Case(chain, sinusoids(np.zeros(3), [0.30, 0.25, 0.30],
                                 2 * np.pi * np.array([2.0, 2.5, 3.0]), [0.0, 1.0, 2.0]),
                chain.q_reference)


@functools.cache
def floating_rod() -> Case:
    m = floatingrod.model()
    qa0 = np.array([0.4, 0.6])
    chain = noc.ClosedChain(m, noc.find_closures(m), floatingrod.ACTUATED,
                            completion=lambda s: floatingrod.closed_form(m, s),
                            q_reference=floatingrod.closed_form(m, qa0))
    return Case(chain, sinusoids(qa0, [0.25, 0.3], 2 * np.pi * np.array([1.1, 1.7]),
                                 [0.0, 0.7]), None)


CASES: dict[str, Callable[[], Case]] = {
    "psp3-spherical": lambda: psp3("spherical"),
    "psp3-platform": lambda: psp3("platform"),
    "psp3-floating": lambda: psp3("floating"),
    "fourbar": four_bar,
    "fivebar-weld": lambda: five_bar("weld"),
    "fivebar-point": lambda: five_bar("point"),
    "delta": delta,
    "floating-rod": floating_rod,
}


def friction_for(chain: noc.ClosedChain) -> noc.Friction:
    """Uneven viscous and Coulomb friction on the actuated joints."""
    return noc.Friction(viscous={j: 0.5 + 0.7 * k for k, j in enumerate(chain.actuated)},
                        coulomb={j: 0.2 + 0.3 * k for k, j in enumerate(chain.actuated)})


def rel(a, b) -> float:
    """The largest difference relative to the largest |b| (at least 1e-300)."""
    return float(np.abs(np.asarray(a) - np.asarray(b)).max() / max(np.abs(b).max(), 1e-300))


def true_parameters(chain: noc.ClosedChain, seed: int = 0) -> np.ndarray:
    """A consistent "true" set unlike the chain's: each massive body 10 % heavier (all ten
    parameters) plus an off-centre point mass of 10 % of its mass; massless bodies stay so.

    A point mass adds a rank-one positive pseudo-inertia, so the set is consistent, and
    strictly so where the nominal body's is (its off-centre position lifts a planar body off
    the boundary).
    """
    import pinocchio as pin

    rng = np.random.default_rng(seed)
    theta = noc.parameters(chain).reshape(-1, 10).copy()
    for k in range(len(theta)):
        if theta[k, 0] > 0.0:
            c = 0.02 * rng.standard_normal(3)
            theta[k] = 1.1 * theta[k] + pin.Inertia(0.1 * theta[k, 0], c, np.zeros((3, 3))
                                                    ).toDynamicParameters()
    return theta.reshape(-1)


def true_friction(chain: noc.ClosedChain) -> tuple[noc.Friction, np.ndarray]:
    """Viscous and Coulomb friction of the actuated joints, and its parameters (2 na,)."""
    fric = friction_for(chain)
    return fric, noc.parameters(chain, friction=fric)[-2 * chain.na:]
