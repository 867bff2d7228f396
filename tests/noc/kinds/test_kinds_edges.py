"""Edges of the closure kinds: lengths, a coupling without joint2, bad input."""

import mechanisms as mm
import numpy as np
import pinocchio as pin
import pytest
import test_coupling as tc

import noc


def _distance_model():
    a, _ = mm.built("distance")
    return a


def test_a_distance_of_zero_length_is_refused_with_the_fix():
    a = _distance_model()
    model = pin.Model(a.model)
    with pytest.raises(noc.InvalidChain, match='kind="point"') as err:
        noc.ClosedChain(model, [noc.Closure("c1", "c2", "distance", length=0.0)], mm.ACTUATED,
                        q_reference=a.q_reference)
    assert "\n" not in str(err.value)


def test_a_given_length_is_kept_and_closed():
    a = _distance_model()
    length = a._kind_rows[0].length
    longer = noc.ClosedChain(pin.Model(a.model), [noc.Closure("c1", "c2", "distance",
                                                              length=length + 0.01)],
                             mm.ACTUATED, q_reference=a.q_reference)
    assert abs(longer.residual(longer.q_reference)[0] - (length - (length + 0.01))) < 1e-12
    q = noc.assemble(longer, mm.QA_REF)
    data = longer.model.createData()
    pin.framesForwardKinematics(longer.model, data, q)
    f1, f2 = longer.closure_frames[0]
    d = np.linalg.norm(data.oMf[f1].translation - data.oMf[f2].translation)
    assert abs(d - (length + 0.01)) < 1e-12


def test_a_coupling_without_joint2_holds_joint1():
    m = tc.tree()
    ch = noc.ClosedChain(m, [noc.JointCoupling("follow", None, (0.3,), offset1=0.1)],
                         ["drive", "wrist"])
    s = noc.State.from_actuated(ch, np.array([0.2, -0.1]), np.array([0.5, 0.3]),
                                np.array([1.0, -2.0]))
    assert abs(s.q[2] - 0.4) < 1e-12 and abs(s.dq[2]) < 1e-12 and abs(s.ddq[2]) < 1e-12
    assert np.array_equal(noc.Phi(ch, s.q), [[0.0, 0.0, 1.0]])


def test_the_public_rows_of_a_kind_are_the_local_rows_negated():
    a, _ = mm.built("universal")
    q = a.q_reference + 0.01
    r_local, P_local = a._evaluate(q)
    assert np.allclose(a.residual(q), -r_local, atol=1e-15)
    assert np.allclose(noc.Phi(a, q), -P_local, atol=1e-15)
