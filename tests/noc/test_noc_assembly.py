"""noc.assemble: closing the loops from afar, with the actuated coordinates held."""

import floatingrod
import fourbar
import numpy as np
import pinocchio as pin
import pytest

import noc
from noc.assembly import residual_and_jacobian
from noc.model.closing import solve_closure
from psp3_pin import Psp3


@pytest.fixture(scope="module")
def chain():
    m = fourbar.model()
    return noc.ClosedChain(m, noc.find_closures(m), ["crank"])


def closed(chain, q, qa):
    assert np.linalg.norm(chain.residual(q)) <= 1e-12
    assert np.array_equal(q[chain.idx_qa], np.asarray(qa, dtype=float))  # held exactly


@pytest.mark.parametrize("up", [True, False])
def test_fourbar_from_a_perturbed_pose_keeps_qa_and_its_mode(chain, up, rng):
    exact = chain.complete([0.3], fourbar.guess(0.3, up))
    for _ in range(5):
        start = exact + 0.15 * rng.standard_normal(3)
        q = noc.assemble(chain, [0.3], start)
        closed(chain, q, [0.3])
        assert np.abs(q - exact).max() < 1e-10  # the same assembly mode


def test_fourbar_from_the_straight_singular_pose(chain):
    # q = 0: the linkage stretched along x, a stationary point of the residual (Phi_u has
    # lost its x rank); the restarts leave it
    assert np.linalg.norm(chain.residual(np.zeros(3))) == pytest.approx(0.2)
    q = noc.assemble(chain, [0.0], np.zeros(3))
    closed(chain, q, [0.0])


def test_redundant_closures_do_not_stop_it():
    m = fourbar.model()
    twice = noc.find_closures(m) * 2  # six rows of rank 2
    chain = noc.ClosedChain(m, twice, ["crank"], q_reference=fourbar.guess(0.3))
    q = noc.assemble(chain, [0.7], fourbar.guess(0.3) + 0.2)
    closed(chain, q, [0.7])
    assert noc.assemble(chain, [0.7]) == pytest.approx(q, abs=1e-10)  # from q_reference


def test_psp3_welds_agree_with_the_closed_form(rng):
    robot = Psp3()
    chain = robot.chain("platform")  # 12 weld rows, 15 coordinates
    a = np.array([0.52, 0.47, 0.50])
    exact = robot.configuration(a, "platform")
    start = pin.integrate(chain.model, exact, 0.05 * rng.standard_normal(chain.nv))
    q = noc.assemble(chain, a, start)
    closed(chain, q, a)
    assert np.abs(pin.difference(chain.model, q, exact)).max() < 1e-10


def test_a_free_flyer_chain_stays_on_the_manifold(rng):
    m = floatingrod.model()
    chain = noc.ClosedChain(m, noc.find_closures(m), list(floatingrod.ACTUATED))
    s = np.array([0.1, 0.25])
    exact = floatingrod.closed_form(chain.model, s)
    start = pin.integrate(chain.model, exact, 0.05 * rng.standard_normal(chain.nv))
    q = noc.assemble(chain, s, start)
    closed(chain, q, s)
    assert pin.isNormalized(chain.model, q, 1e-14)
    assert np.abs(pin.difference(chain.model, q, exact)).max() < 1e-9


def test_out_of_reach_is_not_converged_with_the_residual():
    # a rocker of 0.3 m: with the crank at 0 the coupler's tip is 0.6 m from the rocker's
    # pivot, out of the rocker and coupler's reach (at least 0.9 m): a gap of 0.3 m
    m = pin.buildModelFromXML(fourbar.URDF.replace(f'<origin xyz="{fourbar.ROCKER} 0 0"/>',
                                                   '<origin xyz="0.3 0 0"/>'))
    # the reference: closed at crank = pi (the passive joints moved), so that the chain's own
    # reference pose is not the closest closed pose to an open one (which lies elsewhere)
    start = noc.ClosedChain(m, noc.find_closures(m), ["crank"])
    ref = solve_closure(start, np.array([np.pi, 0.3, 0.3]), start.idx_u, 1e-13, 200)
    assert ref[0] == np.pi and np.linalg.norm(start.residual(ref)) < 1e-12
    short = noc.ClosedChain(m, noc.find_closures(m), ["crank"], q_reference=ref)
    with pytest.raises(noc.NotConverged) as info:
        noc.assemble(short, [0.0])
    assert info.value.residual == pytest.approx(0.3, abs=1e-6)
    assert info.value.q[0] == 0.0 and "residual 0.3" in str(info.value)
    closed(short, noc.assemble(short, [np.pi]), [np.pi])  # reachable there


def test_jacobian_matches_finite_differences_with_welds(rng):
    robot = Psp3()
    chain = robot.chain("platform")
    q = pin.integrate(chain.model, robot.configuration(np.full(3, 0.5), "platform"),
                      0.2 * rng.standard_normal(chain.nv))
    r, P = residual_and_jacobian(chain, q)
    assert r == pytest.approx(chain.residual(q), abs=1e-15)
    h = 1e-6
    for _ in range(3):
        dv = rng.standard_normal(chain.nv)
        fd = (chain.residual(pin.integrate(chain.model, q, h * dv))
              - chain.residual(pin.integrate(chain.model, q, -h * dv))) / (2 * h)
        assert np.abs(fd - P @ dv).max() < 1e-8


def test_bad_inputs(chain):
    with pytest.raises(noc.ShapeError, match="qa"):
        noc.assemble(chain, [0.1, 0.2])
    with pytest.raises(noc.ShapeError, match="qa"):
        noc.assemble(chain, [np.nan])
    with pytest.raises(noc.ShapeError, match="q_guess"):
        noc.assemble(chain, [0.1], np.zeros(2))
    with pytest.raises(noc.ShapeError, match="tol"):
        noc.assemble(chain, [0.1], tol=-1.0)
    with pytest.raises(noc.InvalidChain, match="noc.ClosedChain"):
        noc.assemble(fourbar.model(), [0.1])
