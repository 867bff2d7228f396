"""noc.base_parameters: rank, regrouping, names, unidentifiable parameters."""

import fivebar
import fourbar
import numpy as np
import pytest
from id_chains import CASES, rel

import noc
from noc.identification.base import combination_name

CHAINS = list(CASES)


@pytest.fixture(scope="module", params=CHAINS)
def case(request):
    return CASES[request.param]()


@pytest.fixture(scope="module")
def bases():
    """name -> (base parameters with friction, the regressor at 150 new states)."""
    out = {}
    for name in CHAINS:
        case = CASES[name]()
        qa, dqa, ddqa = case.sample(150, duration=1.3)
        Y = noc.regressor(case.chain, qa, dqa, ddqa, friction=True, q_guess=case.guess)
        out[name] = (noc.base_parameters(case.chain, friction=True), Y)
    return out


def numerical_rank(W: np.ndarray, tol: float = 1e-10) -> int:
    """The rank of W (rows, p) from the SVD of its unit-norm non-zero columns."""
    norms = np.linalg.norm(W, axis=0)
    keep = norms > 1e-10 * norms.max()
    s = np.linalg.svd(W[:, keep] / norms[keep], compute_uv=False)
    return int(np.count_nonzero(s > tol * s[0]))


@pytest.mark.parametrize("name", CHAINS)
def test_rank_is_the_numerical_rank_of_the_stacked_regressor(bases, name):
    bp, Y = bases[name]
    W = Y.reshape(-1, Y.shape[-1])
    assert bp.rank == numerical_rank(W)
    # the independent columns alone have that rank too (a basis of the column space)
    assert numerical_rank(W[:, bp.independent]) == bp.rank
    assert len(bp.names) == len(bp.independent) == bp.regrouping.shape[0] == bp.rank
    assert bp.regrouping.shape[1] == len(bp.standard_names)
    assert np.array_equal(bp.regrouping[np.arange(bp.rank), bp.independent], np.ones(bp.rank))


@pytest.mark.parametrize("name", CHAINS)
def test_base_regressor_gives_the_same_forces_at_new_states(bases, name):
    bp, Y = bases[name]
    rng = np.random.default_rng(7)
    theta = rng.normal(size=(5, len(bp.standard_names)))
    tau = Y @ theta.T  # (N, na, 5)
    tau_b = bp.regressor(Y) @ bp.base(theta).T
    assert rel(tau_b, tau) < 1e-10
    # the chain's own parameters too
    case = CASES[name]()
    theta0 = noc.parameters(case.chain, friction=noc.Friction())
    assert rel(bp.regressor(Y) @ bp.base(theta0), Y @ theta0) < 1e-10


@pytest.mark.parametrize("name", CHAINS)
def test_unidentifiable_parameters_have_no_effect(bases, name):
    bp, Y = bases[name]
    idx = [bp.standard_names.index(n) for n in bp.unidentifiable]
    assert not bp.regrouping[:, idx].any()
    W = Y.reshape(-1, Y.shape[-1])
    assert np.abs(W[:, idx]).max(initial=0.0) < 1e-12 * np.abs(W).max()
    # every other standard parameter enters some base parameter
    others = [j for j in range(len(bp.standard_names)) if j not in idx]
    assert np.all(np.abs(bp.regrouping[:, others]).max(axis=0) > 0)


@pytest.mark.parametrize("name", ["psp3-spherical", "psp3-platform", "psp3-floating"])
def test_a_sliders_inertia_and_first_moment_never_enter(bases, name):
    # a slider only translates (prismatic a_i from the base): its kinetic energy is m v^2 / 2
    # and its potential energy m g z + const, so only its mass can enter the forces
    bp, _ = bases[name]
    for leg in ("a1", "a2", "a3"):
        for p in ("mx", "my", "mz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz"):
            assert f"{leg}.{p}" in bp.unidentifiable
        assert f"{leg}.m" not in bp.unidentifiable
    for leg in ("a1", "a2", "a3"):  # friction is always identifiable
        assert f"{leg}.fv" in bp.names and f"{leg}.fc" in bp.names


def test_floating_rod_carriages_translate_only(bases):
    bp, _ = bases["floating-rod"]
    for p in ("mx", "my", "mz", "Ixx", "Iyy", "Izz"):
        assert f"s1.{p}" in bp.unidentifiable and f"s2.{p}" in bp.unidentifiable


def point_mass(names, body, x, scale=1.0):
    """The standard parameters of a point mass `scale` at (x, 0, 0) on `body` (p,)."""
    v = np.zeros(len(names))
    for p, value in (("m", 1.0), ("mx", x), ("Iyy", x * x), ("Izz", x * x)):
        v[names.index(f"{body}.{p}")] += scale * value
    return v


def test_four_bar_planar_regroupings(bases):
    bp, Y = bases["fourbar"]
    names = bp.standard_names
    L1, L2, L3 = fourbar.CRANK, fourbar.COUPLER, fourbar.ROCKER
    # a point mass at the knee's axis moves alike on the crank (at (L1, 0, 0)) and the coupler
    n1 = point_mass(names, "knee", 0.0) - point_mass(names, "crank", L1)
    # the closure holds the coupler's end (L2, 0, 0) on the rocker's end (L3, 0, 0)
    n2 = point_mass(names, "knee", L2) - point_mass(names, "rocker", L3)
    W = Y.reshape(-1, len(names))
    for n in (n1, n2):
        assert np.abs(W @ n).max() < 1e-12 * np.abs(W).max()
        assert np.abs(bp.regrouping @ n).max() < 1e-12
    # the classic planar rules: knee.m onto the crank's first moment and inertia about y,
    # and rocker.mx onto the others through the loop (n2 with knee.m eliminated by n1)
    row = {names[j]: bp.regrouping[i] for i, j in enumerate(bp.independent)}
    col = names.index
    assert row["crank.mx"][col("knee.m")] == pytest.approx(L1, abs=1e-12)
    assert row["crank.Iyy"][col("knee.m")] == pytest.approx(L1**2, abs=1e-12)
    expected = {"crank.mx": L1 / L3, "crank.Iyy": L1**2 / L3, "knee.mx": L2 / L3,
                "knee.Iyy": L2**2 / L3, "rocker.Iyy": -L3}
    for lead, c in expected.items():
        assert row[lead][col("rocker.mx")] == pytest.approx(c, abs=1e-12)
    # the mass of a body on a grounded revolute at its axis, my, and every inertia but Iyy
    for body in ("crank", "rocker"):
        assert f"{body}.m" in bp.unidentifiable
    for body in ("crank", "knee", "rocker"):
        for p in ("my", "Ixx", "Ixy", "Ixz", "Iyz", "Izz"):
            assert f"{body}.{p}" in bp.unidentifiable
    assert bp.rank == 8 + 2  # 3 bodies x (mx, mz, Iyy), less the loop's relation; friction


def test_five_bar_crank_regroupings(bases):
    bp, _ = bases["fivebar-point"]
    names = bp.standard_names
    row = {names[j]: bp.regrouping[i] for i, j in enumerate(bp.independent)}
    c = fivebar.CRANK
    for leg in ("1", "2"):
        assert row[f"crank{leg}.mx"][names.index(f"elbow{leg}.m")] == pytest.approx(c, abs=1e-12)
        assert row[f"crank{leg}.Iyy"][names.index(f"elbow{leg}.m")] == pytest.approx(
            c * c, abs=1e-12)


def test_names_are_readable_combinations(bases):
    bp, _ = bases["fourbar"]
    L1, L2, L3 = fourbar.CRANK, fourbar.COUPLER, fourbar.ROCKER
    assert f"crank.Iyy + {L1**2:.4g} knee.m + {L1**2 / L3:.4g} rocker.mx" in bp.names
    assert f"rocker.Iyy - {L3:.4g} rocker.mx" in bp.names
    assert f"knee.Iyy + {L2**2 / L3:.4g} rocker.mx" in bp.names
    assert "crank.mz" in bp.names and "crank.fv" in bp.names and "crank.fc" in bp.names
    # each name is its regrouping row, written out
    for i, j in enumerate(bp.independent):
        assert bp.names[i] == combination_name(bp.regrouping[i], bp.standard_names, j)
    bp3, _ = bases["psp3-spherical"]
    assert "a2.m + b2.m" in bp3.names  # a slider and the massless collar at its ball joint
    assert "b1.m" in bp3.names  # the platform's mass alone


def test_combination_name_formats_signs_and_unit_coefficients():
    names = ["a.m", "a.mx", "b.m", "b.Iyy"]
    assert combination_name(np.array([0.0, 1.0, 1.0, -2.5]), names, 1) == "a.mx + b.m - 2.5 b.Iyy"
    assert combination_name(np.array([1.0, 0.0, -1.0, 0.123456]), names, 0) == \
        "a.m - b.m + 0.1235 b.Iyy"


def test_without_friction_and_with_another_seed(case):
    bp = noc.base_parameters(case.chain)
    assert not bp.friction and not any(n.endswith((".fv", ".fc")) for n in bp.standard_names)
    other = noc.base_parameters(case.chain, samples=120, seed=3)
    assert other.rank == bp.rank
    assert other.names == bp.names


def test_bad_arguments():
    chain = CASES["psp3-spherical"]().chain
    with pytest.raises(noc.ShapeError, match="samples must be an integer >= 30"):
        noc.base_parameters(chain, samples=10)
    with pytest.raises(noc.ShapeError, match="samples"):
        noc.base_parameters(chain, samples=100.0)
    with pytest.raises(noc.ShapeError, match=r"tol must be a number in \(0, 1\)"):
        noc.base_parameters(chain, tol=0.0)
    with pytest.raises(noc.InvalidChain):
        noc.base_parameters("chain")
    bp = noc.base_parameters(chain, samples=40)
    with pytest.raises(noc.ShapeError, match=r"theta must be of shape \(90,\)"):
        bp.base(np.zeros(96))
    with pytest.raises(noc.ShapeError, match=r"Y must be of shape \(\.\.\., 90\)"):
        bp.regressor(np.zeros((3, 96)))


def test_a_chain_that_cannot_move_is_refused():
    # a planted fault: a closed form that closes the loops only at the reference pose
    good = CASES["floating-rod"]().chain
    q_ref = good.q_reference

    def completion(qa):
        q = q_ref.copy()
        q[good.idx_qa] = qa  # the passive joints stay: the loops open elsewhere
        return q

    bad = noc.ClosedChain(good.model, good.closures, good.actuated, completion=completion,
                          q_reference=q_ref)
    with pytest.raises(noc.InvalidChain, match="could not draw random states"):
        noc.base_parameters(bad, samples=40)
