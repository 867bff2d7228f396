"""Redundant closures: the rank of Phi, L, the forces and the statically indeterminate ones.

Three chains with redundant closure rows: the planar five-bar closed by a 6-D weld (6 rows,
rank 3), the same five-bar closed by a 3-D point (3 rows, rank 2), and the parallelogram
four-bar with a third parallel link (6 rows, rank 3: one in-plane row is redundant too).
Each result is checked against routes that do not share the NOC's code: the same mechanism
with its redundant rows removed by hand (a square system on independent rows), the other
closure of the five-bar, Pinocchio's constraintDynamics, and pinv(Phi^T). Each check is also
run on a planted fault, which it must reject.
"""

import fivebar
import numpy as np
import parallelogram as pg
import pinocchio as pin
import pytest
import scipy.linalg

import noc
from noc.forces import DETERMINED_TOL

TOL = 1e-9
QA5, DQA5, DDQA5 = np.array([-1.2, -2.0]), np.array([0.7, -0.4]), np.array([1.5, -2.5])
TH, DTH, DDTH = -1.0, 0.8, -1.7


def rel(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.abs(a - b).max(initial=0.0) / max(np.abs(b).max(initial=0.0), 1.0))


def five(kind: str) -> noc.ClosedChain:
    m = fivebar.model(kind)
    return noc.ClosedChain(m, noc.find_closures(m), fivebar.ACTUATED,
                           q_reference=fivebar.configuration(m, QA5))


def para(theta: float = TH) -> noc.ClosedChain:
    m = pg.model()
    return noc.ClosedChain(m, noc.find_closures(m), ["crank"],
                           q_reference=pg.configuration(m, theta))


CASES = {
    "fivebar_weld": (lambda: five("weld"), QA5, DQA5, DDQA5, 3, 3),
    "fivebar_point": (lambda: five("point"), QA5, DQA5, DDQA5, 2, 1),
    "parallelogram": (lambda: para(), np.array([TH]), np.array([DTH]), np.array([DDTH]), 3, 3),
}


@pytest.fixture(scope="module", params=sorted(CASES))
def case(request):
    make, qa, dqa, ddqa, rank, redundant = CASES[request.param]
    chain = make()
    res = noc.inverse_dynamics_result(chain, qa, dqa, ddqa)
    return request.param, chain, (qa, dqa, ddqa), res, rank, redundant


# ------------------------------------------------------------------ independent routes


def independent_rows(P: np.ndarray, rank: int) -> np.ndarray:
    """rank rows of P that are independent (QR with column pivoting on P^T), sorted."""
    _, _, piv = scipy.linalg.qr(P.T, pivoting=True)
    return np.sort(piv[:rank])


def by_hand(chain: noc.ClosedChain, q: np.ndarray, qa_rates, rank: int):
    """The NOC on independent rows only (a square Phi_u): dq, ddq, tau_a and a lambda.

    Phi from noc.Phi ({B}), the drift from noc.drift (frames' classical accelerations),
    the rest by numpy and pin.rnea: none of the state's factorisation or anchor passes.
    The lambda returned has zeros on the removed rows: one solution among many.
    """
    dqa, ddqa = qa_rates
    P = noc.Phi(chain, q)
    rows = independent_rows(P, rank)
    Ps = P[rows]
    Pa, Pu = Ps[:, chain.idx_a], Ps[:, chain.idx_u]
    assert Pu.shape[0] == Pu.shape[1]
    dq = np.zeros(chain.nv)
    dq[chain.idx_a] = dqa
    dq[chain.idx_u] = -np.linalg.solve(Pu, Pa @ dqa)
    gamma = noc.drift(chain, q, dq)[rows]
    ddq = np.zeros(chain.nv)
    ddq[chain.idx_a] = ddqa
    ddq[chain.idx_u] = -np.linalg.solve(Pu, Pa @ ddqa + gamma)
    tree = pin.rnea(chain.model, chain.model.createData(), q, dq, ddq)
    lam_rows = np.linalg.solve(Pu.T, tree[chain.idx_u])
    tau = tree[chain.idx_a] - Pa.T @ lam_rows
    lam = np.zeros(chain.nc)
    lam[rows] = lam_rows
    return dq, ddq, tau, lam


def min_norm(chain: noc.ClosedChain, res: noc.InverseDynamicsResult) -> np.ndarray:
    """pinv(Phi^T) (M ddq + h - S^T tau_a): the minimum-norm closure forces, by numpy."""
    P = noc.Phi(chain, res.q)
    rhs = pin.rnea(chain.model, chain.model.createData(), res.q, res.dq, res.ddq)
    rhs[chain.idx_a] -= res.tau_a
    return np.linalg.pinv(P.T) @ rhs


def null_basis(P: np.ndarray, rank: int) -> np.ndarray:
    """An orthonormal basis of the null space of P^T, by numpy's SVD."""
    return np.linalg.svd(P)[0][:, rank:]


def mask_errors(P, lam, mask, rank, rng) -> tuple[float, float]:
    """How a mask fails: the largest change of a 'determined' component along null(Phi^T),
    and the smallest largest-change of an 'indeterminate' one (both relative to the step)."""
    N = null_basis(P, rank)
    moved = []
    for _ in range(4):
        step = N @ rng.standard_normal(N.shape[1])
        other = lam + step
        assert np.abs(P.T @ (other - lam)).max() < 1e-12 * max(1.0, np.abs(step).max())
        moved.append(np.abs(other - lam) / np.abs(step).max())
    moved = np.max(moved, axis=0)
    fixed = float(moved[mask].max(initial=0.0))
    free = float(moved[~mask].min(initial=np.inf))
    return fixed, free


# ------------------------------------------------------------------ the rank


def test_the_rank_is_detected_at_the_reference_and_per_state(case):
    name, chain, (qa, dqa, ddqa), res, rank, redundant = case
    m = chain.mobility
    assert (m.rank, m.dof, m.redundant, m.where) == (rank, chain.na, redundant, "reference")
    s = noc.State.from_actuated(chain, qa, dqa, ddqa)
    assert s.rank == rank == chain.nv - chain.na
    assert s.redundant_rows == redundant == chain.nc - rank
    assert np.linalg.matrix_rank(s.Phi, tol=1e-9) == rank
    assert chain.count_mobility(res.q, "first state").rank == rank


def test_the_rank_is_counted_at_the_first_state_when_the_reference_is_open():
    m = fivebar.model("weld")
    chain = noc.ClosedChain(m, noc.find_closures(m), fivebar.ACTUATED)  # neutral: open
    assert chain.mobility is None
    noc.inverse_dynamics(chain, QA5, DQA5, DDQA5, q_guess=fivebar.configuration(m, QA5))
    mob = chain.mobility
    assert (mob.rank, mob.dof, mob.redundant, mob.where) == (3, 2, 3, "first state")


# ------------------------------------------------------------------ L


def test_L_spans_exactly_the_motions_that_keep_the_closures(case):
    _, chain, _, res, rank, _ = case
    P = noc.Phi(chain, res.q)
    Lm = noc.L(chain, res.q)
    assert np.abs(P @ Lm).max() < 1e-13
    s = np.linalg.svd(Lm, compute_uv=False)
    assert s[-1] > 0.5 and Lm.shape[1] == chain.na  # full column rank (identity rows)
    # null(Phi) has dimension nv - rank = na and lies in range(L)
    V = np.linalg.svd(P)[2][rank:].T
    assert V.shape[1] == chain.na
    assert np.abs(V - Lm @ np.linalg.lstsq(Lm, V, rcond=None)[0]).max() < 1e-12
    # a planted fault: a column off the null space is caught
    bad = Lm + 1e-6 * np.eye(chain.nv, chain.na, k=-1)
    assert np.abs(P @ bad).max() > 1e-8


# ------------------------------------------------------------------ the actuator forces


def test_the_forces_equal_the_mechanism_with_the_redundant_rows_removed(case):
    _, chain, (qa, dqa, ddqa), res, rank, _ = case
    dq, ddq, tau, _ = by_hand(chain, res.q, (dqa, ddqa), rank)
    assert rel(res.dq, dq) < TOL and rel(res.ddq, ddq) < TOL
    assert rel(res.tau_a, tau) < TOL
    assert rel(noc.inverse_dynamics(chain, qa, dqa, ddqa, method="noc"), tau) < TOL
    # a planted fault: a force off by 1e-7 relative is caught
    assert not rel(res.tau_a * (1 + 1e-7), tau) < TOL


def test_the_weld_and_the_point_five_bar_are_one_mechanism():
    weld, point = five("weld"), five("point")
    a = noc.inverse_dynamics_result(weld, QA5, DQA5, DDQA5)
    b = noc.inverse_dynamics_result(point, QA5, DQA5, DDQA5)
    assert rel(a.tau_a, b.tau_a) < TOL
    # the closure forces cut on either side of the pin: the weld's acts on the pin, the
    # point's on distal link 1 from the pin, so Newton's law of the pin gives
    # lambda_weld = lambda_point + m_pin (c_ddot - g) (the in-plane force rows)
    body = weld.body_names.index("tip")  # the pin moves with the joint "tip"
    c_ddot = noc.twist_rates(weld, a.q, a.dq, a.ddq)[body, 3:]
    g = weld.model.gravity.linear
    newton = b.closure_forces + fivebar.PIN_MASS * (c_ddot - g)
    assert rel(a.closure_forces[[0, 2]], newton[[0, 2]]) < TOL
    assert not rel(a.closure_forces[[0, 2]], b.closure_forces[[0, 2]]) < TOL  # they differ


def test_constraint_dynamics_agrees(case):
    _, chain, (qa, dqa, ddqa), res, _, _ = case
    check = noc.check_constraint_dynamics(chain, qa, dqa, ddqa)
    assert check.ok(TOL), (check.acceleration_error, check.force_error)
    wrong = noc.check_constraint_dynamics(chain, qa, dqa, ddqa, tau_a=res.tau_a * (1 + 1e-6))
    assert not wrong.ok(TOL)


# ------------------------------------------------------------------ the closure forces


def test_the_closure_forces_are_the_minimum_norm_ones(case):
    _, chain, (qa, dqa, ddqa), res, rank, _ = case
    lam = res.closure_forces
    assert rel(lam, min_norm(chain, res)) < 1e-12
    check = noc.check_constraint_dynamics(chain, qa, dqa, ddqa)
    assert rel(lam, check.lambda_pinocchio[0]) < TOL  # Pinocchio's proximal lambda (mu > 0)
    # in the range of Phi: no component along the null space of Phi^T
    N = null_basis(noc.Phi(chain, res.q), rank)
    assert np.abs(N.T @ lam).max() < 1e-12 * max(1.0, np.abs(lam).max())
    # they solve the whole tree equation: M ddq + h = S^T tau_a + Phi^T lambda
    tree = pin.rnea(chain.model, chain.model.createData(), res.q, res.dq, res.ddq)
    tree[chain.idx_a] -= res.tau_a
    assert rel(noc.Phi(chain, res.q).T @ lam, tree) < 1e-12
    # a planted fault: another solution (lambda + a null vector) is not the minimum-norm one
    other = lam + N[:, 0]
    assert rel(noc.Phi(chain, res.q).T @ other, tree) < 1e-12  # still a solution
    assert not rel(other, min_norm(chain, res)) < TOL
    assert not rel(other, check.lambda_pinocchio[0]) < TOL


def test_the_null_space_basis_of_the_state(case):
    _, chain, (qa, dqa, ddqa), res, rank, redundant = case
    s = noc.State.from_actuated(chain, qa, dqa, ddqa)
    N = s.closure_force_null_space()
    assert N.shape == (chain.nc, redundant)
    assert np.abs(N.T @ N - np.eye(redundant)).max() < 1e-13
    assert np.abs(s.Phi.T @ N).max() < 1e-13


EXPECTED_MASKS = {
    # the weld's rows [f; n] in {B}: the planar loop determines f_x, f_z and n_y only
    "fivebar_weld": [True, False, True, False, True, False],
    "fivebar_point": [True, False, True],
    # the parallelogram at theta = -1: the self-stress a u on the rocker's closure and
    # -2.5 a u on the extra link's (u the links' direction) moves every in-plane component
    "parallelogram": [False] * 6,
}


def test_the_determined_mask(case, rng):
    name, chain, (qa, dqa, ddqa), res, rank, _ = case
    mask = res.closure_forces_determined
    assert mask.dtype == bool and mask.shape == (chain.nc,)
    assert mask.tolist() == EXPECTED_MASKS[name]
    s = noc.State.from_actuated(chain, qa, dqa, ddqa)
    assert s.closure_forces_determined().tolist() == mask.tolist()
    # by perturbing along the null space: determined components do not move, the others do
    P = noc.Phi(chain, res.q)
    fixed, free = mask_errors(P, res.closure_forces, mask, rank, rng)
    assert fixed < 1e-12 and free > 1e-3
    # another solution (the hand-made one, zero on the removed rows) agrees where determined
    _, _, _, lam_hand = by_hand(chain, res.q, (dqa, ddqa), rank)
    assert rel(lam_hand[mask], res.closure_forces[mask]) < TOL
    # a planted fault: a mask that calls everything determined fails the perturbation test
    fixed_bad, _ = mask_errors(P, res.closure_forces, np.ones(chain.nc, dtype=bool), rank, rng)
    assert fixed_bad > 1e-3


def test_the_parallelogram_self_stress_is_as_reasoned(rng):
    chain = para()
    q = pg.configuration(chain.model, TH)
    u = np.array([np.cos(-TH), 0.0, np.sin(-TH)])  # the links' direction in the xz plane
    ratio = pg.GROUND / pg.EXTRA  # moments about the knee: a d + b e = 0
    n = np.concatenate([u, -ratio * u])
    assert np.abs(noc.Phi(chain, q).T @ n).max() < 1e-13
    # with vertical links (u = z) the x components are determined, the z ones are not
    up = para(-np.pi / 2)
    res = noc.inverse_dynamics_result(up, [-np.pi / 2], [DTH], [DDTH])
    mask = res.closure_forces_determined
    assert mask.tolist() == [True, False, False, True, False, False]
    fixed, free = mask_errors(noc.Phi(up, res.q), res.closure_forces, mask, 3, rng)
    assert fixed < 1e-12 and free > 1e-3
    _, _, _, lam_hand = by_hand(up, res.q, ([DTH], [DDTH]), 3)
    assert rel(lam_hand[mask], res.closure_forces[mask]) < TOL
    assert not rel(lam_hand, res.closure_forces) < TOL  # another solution elsewhere
    assert noc.check_constraint_dynamics(up, [-np.pi / 2], [DTH], [DDTH]).ok(TOL)


def test_batches_carry_the_mask_per_sample():
    chain = para()
    qa = np.array([[TH], [-np.pi / 2]])
    res = noc.inverse_dynamics_result(chain, qa, [[DTH], [DTH]], [[DDTH], [DDTH]],
                                      q_guess=pg.configuration(chain.model, TH))
    assert res.closure_forces_determined.shape == (2, 6)
    assert res.closure_forces_determined[0].tolist() == [False] * 6
    assert res.closure_forces_determined[1].tolist() == [True, False, False, True, False, False]


def test_without_redundant_rows_every_component_is_determined(robot):
    chain = robot.chain("platform")  # 12 weld rows, rank 12
    res = noc.inverse_dynamics_result(chain, [0.5, 0.52, 0.48], [0.1, 0.0, -0.1], [0.0, 1.0, 0.0])
    assert res.closure_forces_determined.all() and res.closure_forces_determined.shape == (12,)
    assert chain.mobility.redundant == 0 and chain.mobility.dof == 3
    assert DETERMINED_TOL == 1e-8
