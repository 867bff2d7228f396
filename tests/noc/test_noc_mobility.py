"""The degrees of freedom: underactuated and redundantly actuated chains are refused clearly.

The count is dof = nv - rank(Phi), made at construction when q_reference closes the loops,
otherwise at the first state that closes them (noc.chain's module notes). A chain whose count
differs from its actuated joints raises noc.MobilityError with the count, the joints and what
to do; a correctly actuated chain at a singular pose still gets SingularConfiguration.
"""

import fivebar
import fourbar
import numpy as np
import parallelogram as pg
import pytest

import noc

QA5 = np.array([-1.2, -2.0])


def weld_model():
    return fivebar.model("weld")


def closed_fourbar() -> np.ndarray:
    m = fourbar.model()
    c = noc.ClosedChain(m, noc.find_closures(m), ["crank"])
    return c.complete([0.3], fourbar.guess(0.3))


# ------------------------------------------------------------------ at construction


def test_underactuated_at_construction():
    m = weld_model()
    with pytest.raises(noc.MobilityError) as info:
        noc.ClosedChain(m, noc.find_closures(m), ["crank1"],
                        q_reference=fivebar.configuration(m, QA5))
    err = info.value
    assert type(err) is noc.MobilityError and isinstance(err, noc.InvalidChain)
    assert (err.dof, err.rank, err.nv, err.actuated, err.exact) == (2, 3, 5, ["crank1"], True)
    message = str(err)
    assert message.startswith("underactuated: the chain has 2 degrees of freedom "
                              "(nv 5 - rank 3 of Phi at q_reference) but 1 actuated joints "
                              "(crank1)")
    assert "actuate 1 more joint(s) or add closures" in message


def test_redundantly_actuated_at_construction_is_accepted():
    # issue 24: more actuated joints than degrees of freedom is redundant actuation
    m = weld_model()
    chain = noc.ClosedChain(m, noc.find_closures(m), ["crank1", "crank2", "elbow1"],
                            q_reference=fivebar.configuration(m, QA5))
    assert (chain.dof, chain.idle, chain.internal_forces) == (2, (), 1)
    assert (chain.mobility.dof, chain.mobility.internal) == (2, 1)


def test_an_open_chain_counts_every_joint():
    with pytest.raises(noc.MobilityError) as info:
        noc.ClosedChain(fourbar.model(), [], ["crank"])
    assert (info.value.dof, info.value.rank) == (3, 0)
    assert "singularity" not in str(info.value)  # no closure: no pose to blame


def test_too_few_closure_rows_are_counted_at_the_closed_reference():
    # issue 24: fewer closure rows than passive velocities may be idle spins, so the count is
    # made at the reference closed by least squares (here a real passive freedom: refused)
    m = weld_model()
    point = noc.Closure("loop_1_frame_1", "loop_1_frame_2", "point")  # 3 rows, 4 passive
    with pytest.raises(noc.MobilityError) as info:
        noc.ClosedChain(m, [point], ["crank1"])  # neutral pose: the loop is open
    err = info.value
    assert (err.dof, err.rank, err.exact) == (3, 2, True)
    assert str(err).startswith("underactuated: the chain has 3 degrees of freedom "
                               "(nv 5 - rank 2 of Phi at the first state that closes the loops)")
    assert "not an idle spin" in str(err)


def test_too_few_closure_rows_and_no_closed_pose_give_a_bound(monkeypatch):
    from noc.model import chain as chain_module

    def never(chain, q):
        raise noc.NotConverged(0.5, 10, q, chain.tol)

    monkeypatch.setattr(chain_module, "start_of", never)
    m = weld_model()
    point = noc.Closure("loop_1_frame_1", "loop_1_frame_2", "point")
    with pytest.raises(noc.MobilityError) as info:
        noc.ClosedChain(m, [point], ["crank1"])
    err = info.value
    assert (err.dof, err.rank, err.exact) == (2, 3, False)
    assert str(err).startswith("underactuated: the chain has at least 2 degrees of freedom "
                               "(nv 5 - 3 closure rows)")


def test_a_singular_reference_is_blamed_in_the_message():
    # the parallelogram's neutral pose closes the loops with every link collinear: a
    # singularity (rank 2), counted as 2 degrees of freedom
    m = pg.model()
    with pytest.raises(noc.MobilityError) as info:
        noc.ClosedChain(m, noc.find_closures(m), ["crank"])
    assert info.value.dof == 2
    assert "give the chain a q_reference that closes the loops at a regular pose" in str(
        info.value)
    chain = noc.ClosedChain(m, noc.find_closures(m), ["crank"],
                            q_reference=pg.configuration(m, -1.0))
    assert chain.mobility.dof == 1


def test_correct_chains_keep_their_count(robot):
    for cut in ("spherical", "platform", "floating"):
        mob = robot.chain(cut).mobility
        assert (mob.dof, mob.where, mob.redundant) == (3, "reference", 0)


# ------------------------------------------------------------------ at the first state


def test_underactuated_at_the_first_state():
    m = weld_model()
    chain = noc.ClosedChain(m, noc.find_closures(m), ["crank1"])  # neutral: open loop
    assert chain.mobility is None
    with pytest.raises(noc.MobilityError) as info:
        noc.inverse_dynamics(chain, [-1.2], [1.0], [0.0],
                             q_guess=fivebar.configuration(m, QA5))
    err = info.value
    assert type(err) is noc.MobilityError
    assert (err.dof, err.rank) == (2, 3)
    assert "at the first state that closes the loops" in str(err)
    # by the state itself: the singular Phi_u is the cause
    fresh = noc.ClosedChain(m, noc.find_closures(m), ["crank1"])
    with pytest.raises(noc.MobilityError) as direct:
        noc.L(fresh, fivebar.configuration(m, QA5))
    assert isinstance(direct.value.__cause__, noc.SingularConfiguration)


def test_redundantly_actuated_at_the_first_state():
    # counted at the first closed state: accepted, and rates that do not keep the closures
    # are refused by how much (the rocker cannot stand still while the crank turns)
    m = fourbar.model()
    chain = noc.ClosedChain(m, noc.find_closures(m), ["crank", "rocker"])
    q = closed_fourbar()
    with pytest.raises(noc.InconsistentActuation) as info:
        noc.inverse_dynamics(chain, [0.3, q[2]], [1.0, 0.0], [0.0, 0.0], q_guess=q)
    err = info.value
    assert err.what == "dqa" and err.gap > 0.1
    assert str(err).startswith("the redundantly actuated dqa do not keep the closures")
    assert (chain.mobility.dof, chain.mobility.internal) == (1, 1)
    assert chain.mobility.where == "first state"


def test_a_correct_first_state_is_counted_without_an_svd(monkeypatch):
    m = fourbar.model()
    chain = noc.ClosedChain(m, noc.find_closures(m), ["crank"])
    calls = []
    monkeypatch.setattr(chain, "count_mobility", lambda *a: calls.append(a))
    noc.inverse_dynamics(chain, [0.3], [2.0], [-3.0], q_guess=fourbar.guess(0.3))
    assert calls == [] and chain.mobility.dof == 1 and chain.mobility.where == "first state"


def test_a_singular_state_of_a_correct_chain_is_still_singular():
    # the existing example: not a closed pose, so it is never taken for a count
    m = fourbar.model()
    chain = noc.ClosedChain(m, noc.find_closures(m), ["rocker"])
    with pytest.raises(noc.SingularConfiguration) as info:
        noc.L(chain, np.array([0.0, 0.0, np.pi]))
    assert type(info.value) is noc.SingularConfiguration
    assert chain.mobility is None


def test_the_count_itself():
    m = weld_model()
    chain = noc.ClosedChain(m, noc.find_closures(m), fivebar.ACTUATED,
                            q_reference=fivebar.configuration(m, QA5))
    mob = chain.count_mobility(fivebar.configuration(m, np.array([-1.0, -2.2])), "first state")
    assert (mob.rank, mob.dof, mob.redundant, mob.where) == (3, 2, 3, "first state")
    with pytest.raises(noc.ShapeError):
        chain.count_mobility(np.zeros(2))


def test_assemble_delegates_to_noc_assembly():
    assembly = pytest.importorskip("noc.assembly")
    m = fourbar.model()
    chain = noc.ClosedChain(m, noc.find_closures(m), ["crank"])
    q = chain.assemble(np.array([0.3]), fourbar.guess(0.3))
    assert np.abs(q - assembly.assemble(chain, np.array([0.3]), fourbar.guess(0.3))).max() == 0
    assert np.linalg.norm(chain.residual(q)) < 1e-10
