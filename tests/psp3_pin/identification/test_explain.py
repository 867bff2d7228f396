"""The 3-PSP's base parameters derived by hand (psp3_pin.identification.explain), checked by
two independent routes: the closed-chain regressor (noc.regressor, accelerations) and the
energy regressors of Pinocchio (no accelerations, no closure-force elimination), and against
noc.base_parameters (pivoted QR) when it exists."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import noc
from psp3_pin import Psp3
from psp3_pin.identification.explain import (
    PHYSICAL_RANK,
    null_directions,
    physical_names,
    physical_regrouping,
    roles,
)
from psp3_pin.model import CUTS

ROBOT = Psp3()
#: The rank of each cut's regressor: 22 physical base parameters plus the spherical links'.
RANKS = {"floating": 22, "spherical": 30, "platform": 36}


def _states(chain, n, seed):
    rng = np.random.default_rng(seed)
    a = 0.5 + rng.uniform(-0.08, 0.08, (n, 3))
    return a, rng.normal(0, 1.0, (n, 3)), rng.normal(0, 10.0, (n, 3))


@pytest.fixture(scope="module", params=CUTS)
def cut_data(request):
    cut = request.param
    chain = ROBOT.chain(cut)
    a, da, dda = _states(chain, 60, 7)
    Y = noc.regressor(chain, a, da, dda).reshape(-1, len(noc.parameter_names(chain)))
    # energy regressor: E(q, dq) = e . theta; differences between states remove constants
    model, data = chain.model, chain.model.createData()
    rows = []
    for k in range(len(a)):
        s = noc.State.from_actuated(chain, a[k], da[k])
        rows.append(np.ravel(pin.computeKineticEnergyRegressor(model, data, s.q, s.dq))
                    + np.ravel(pin.computePotentialEnergyRegressor(model, data, s.q)))
    E = np.array(rows)
    return cut, chain, Y, E[1:] - E[0]


def _rank(M):
    s = np.linalg.svd(M, compute_uv=False)
    return int(np.sum(s > 1e-10 * s[0]))


def test_rank_by_the_regressor_and_by_the_energy(cut_data):
    cut, chain, Y, E = cut_data
    assert _rank(Y) == RANKS[cut]
    assert _rank(E) == RANKS[cut]  # the energy route: same identifiable space


def test_the_hand_null_directions_are_invisible(cut_data):
    cut, chain, Y, E = cut_data
    text, N = null_directions(chain, cut)
    assert len(text) == N.shape[0] > 20
    assert np.abs(Y @ N.T).max() < 1e-12 * np.abs(Y).max()
    assert np.abs(E @ N.T).max() < 1e-12 * np.abs(E).max()


def test_the_physical_base_parameters_are_identifiable_combinations(cut_data):
    cut, chain, Y, E = cut_data
    R = physical_regrouping(chain, cut)
    assert R.shape == (PHYSICAL_RANK, Y.shape[1]) and _rank(R) == PHYSICAL_RANK
    assert len(physical_names(cut)) == PHYSICAL_RANK
    # each row lies in the row space of the regressor (and of the energy regressor)
    for M in (Y, E):
        assert _rank(np.vstack([M / np.abs(M).max(), R])) == _rank(M)
    if cut == "floating":  # only the physical bodies: the 22 are all of them
        assert RANKS[cut] == PHYSICAL_RANK


def test_planted_fault_a_wrong_rule_is_caught(cut_data):
    """A slider's first moment is invisible, its mass is not: claiming the mass is caught."""
    cut, chain, Y, E = cut_data
    idx = {n: k for k, n in enumerate(noc.parameter_names(chain))}
    wrong = np.zeros(Y.shape[1])
    wrong[idx["a2.m"]] = 1.0
    assert np.abs(Y @ wrong).max() > 1e-3 * np.abs(Y).max()
    wrong = np.zeros(Y.shape[1])  # collar first moments are not the platform's
    wrong[idx[f"{roles(cut)['collar2']}.mx"]], wrong[idx[f"{roles(cut)['platform']}.mx"]] = 1, -1
    assert np.abs(E @ wrong).max() > 1e-6 * np.abs(E).max()


def test_the_physical_values_are_the_same_on_the_three_cuts():
    """A random physical robot (sliders, collars, platform: the same bodies in the same frames
    on every cut) has the same 22 base values on every cut, and they predict each cut's
    forces: the cut changes the tree, not what the data can see."""
    rng = np.random.default_rng(11)

    def body():
        m = rng.normal(0, 1, (3, 3))
        return pin.Inertia(rng.uniform(0.1, 2.0), rng.normal(0, 0.05, 3), m @ m.T * 1e-2)
    bodies = {f"{kind}{i}": body() for kind in ("slider", "collar") for i in (1, 2, 3)}
    bodies["platform"] = body()
    values, forces = {}, {}
    a, da, dda = _states(None, 5, 3)
    for cut in CUTS:
        chain = ROBOT.chain(cut)
        names = noc.parameter_names(chain)
        theta = np.zeros(len(names))
        for role, joint in roles(cut).items():
            if role in bodies:
                k = names.index(f"{joint}.m")
                theta[k:k + 10] = bodies[role].toDynamicParameters()
        values[cut] = physical_regrouping(chain, cut) @ theta
        forces[cut] = np.einsum("nip,p->ni", noc.regressor(chain, a, da, dda), theta)
    for cut in CUTS:
        np.testing.assert_allclose(values[cut], values["floating"], rtol=1e-14, atol=1e-14)
        np.testing.assert_allclose(forces[cut], forces["floating"], rtol=1e-10,
                                   atol=1e-10 * np.abs(forces["floating"]).max())


def test_noc_base_parameters_agree_with_the_hand_derivation(cut_data):
    cut, chain, Y, E = cut_data
    base = noc.base_parameters(chain)
    assert base.rank == RANKS[cut]
    text, N = null_directions(chain, cut)
    # every invisible direction is invisible to the base parameters, every hand row is a
    # combination of them
    assert np.abs(base.regrouping @ N.T).max() < 1e-9
    R = physical_regrouping(chain, cut)
    assert _rank(np.vstack([base.regrouping, R])) == base.rank
    role = roles(cut)
    for i in (1, 2, 3):
        for key in ("mx", "my", "mz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz"):
            assert f"{role[f'slider{i}']}.{key}" in base.unidentifiable
    if cut == "floating":  # the same combinations, named alike
        assert base.names[:3] == [f"a{i}.m + b{i}.m" for i in (1, 2, 3)]
        assert "platform_free.Ixx + b1.Ixx + b2.Ixx + b3.Ixx" in base.names
