"""Every closure kind and joint coupling on the compiled kernel (issue 26, part kinds).

On the chains of :mod:`kind_chains`: the compiled inverse dynamics equals the Python path to
1e-10 (a spy asserts that the kernel did not hand the call back), and independently drives
Pinocchio's constraintDynamics on the in-tree twin (``noc.check_constraint_dynamics``) or,
for a linear coupling, equals Pinocchio's rnea of the mimic joint. The kernel's closure rows
themselves equal the Python rows and the derivatives of its own residual. Planted faults:
``test_kinds_compiled_faults.py``.
"""

import fourbar  # tests/ is on the path (tests/conftest.py)
import numpy as np
import pinocchio as pin
import pytest
from both_paths import both, close, inverse_both, needs_kernel, spied_forward, spied_joint_space
from kind_chains import NAMES, NEW, kind_chain, samples, tc

import noc
from noc.compiled import chains, loader
from noc.compiled import inverse as compiled_inverse

pytestmark = needs_kernel


@pytest.fixture(scope="module", params=NAMES)
def named(request):
    return request.param, kind_chain(request.param)


def test_every_kind_and_coupling_is_eligible(named):
    name, chain = named
    assert chain._general and chains.eligible(chain), name


@pytest.mark.parametrize("guessed", [False, True])
def test_one_sample_is_the_python_result(monkeypatch, named, guessed):
    name, chain = named
    qa, dqa, ddqa = (x[-1] for x in samples(name))
    kw = {"q_guess": chain.q_reference} if guessed else {}
    py, cc = inverse_both(monkeypatch, chain, qa, dqa, ddqa, **kw)
    assert py.shape == cc.shape == (chain.na,)
    assert close(py, cc), (name, py, cc)


@pytest.mark.parametrize("method", ["fast", "noc"])
@pytest.mark.parametrize("guessed", [False, True])
def test_forward_dynamics_is_the_python_result(monkeypatch, named, guessed, method):
    """Both methods on every kind: "fast" by the rnea bias, "noc" by the joint-space model,
    which needs the rates of the rows (L_dot: cpp/rows_kinds.cpp's rates_kinds)."""
    name, chain = named
    qa, dqa, ddqa = samples(name)
    kw = {"q_guess": chain.q_reference} if guessed else {}
    monkeypatch.setenv("NOC_KERNEL", "python")
    tau = noc.inverse_dynamics(chain, qa, dqa, ddqa, **kw)
    for sample in ((qa[-1], dqa[-1], tau[-1]), (qa, dqa, tau)):
        py, cc = both(monkeypatch, noc.forward_dynamics, spied_forward, chain, *sample,
                      method=method, **kw)
        assert close(py, cc), (name, np.abs(py - cc).max())
        assert close(np.reshape(ddqa, (-1, chain.na))[-len(np.atleast_2d(py)):],
                     np.atleast_2d(py), 1e-9)  # the independent route: it inverts tau_a


@pytest.mark.parametrize("guessed", [False, True])
def test_the_joint_space_model_is_the_python_result(monkeypatch, named, guessed):
    """I, C, tau_g on every kind, both paths to 1e-10; independently, I ddqa + C dqa - tau_g
    is the inverse dynamics' tau_a (which the rnea gives, with no L_dot) to 1e-9."""
    name, chain = named
    qa, dqa, ddqa = samples(name)
    kw = {"q_guess": chain.q_reference} if guessed else {}
    monkeypatch.setenv("NOC_KERNEL", "python")
    tau = noc.inverse_dynamics(chain, qa, dqa, ddqa, **kw)
    for k in (slice(-1, None), slice(None)):
        single = k.start == -1
        args = (qa[-1], dqa[-1]) if single else (qa, dqa)
        py, cc = both(monkeypatch, noc.joint_space_model, spied_joint_space, chain, *args,
                      **kw)
        for field in ("I", "C", "tau_g"):
            a, b = np.asarray(getattr(py, field)), np.asarray(getattr(cc, field))
            assert close(a, b), (name, field, np.abs(a - b).max())
        I, C, g = (np.reshape(getattr(cc, f), s) for f, s in  # noqa: E741 (eq. 33)
                   (("I", (-1, chain.na, chain.na)), ("C", (-1, chain.na, chain.na)),
                    ("tau_g", (-1, chain.na))))
        v, a = np.reshape(dqa[k], (-1, chain.na)), np.reshape(ddqa[k], (-1, chain.na))
        rebuilt = np.einsum("nij,nj->ni", I, a) + np.einsum("nij,nj->ni", C, v) - g
        assert close(np.reshape(tau[k], (-1, chain.na)), rebuilt, 1e-9), name


def test_a_motion_is_the_python_result(monkeypatch, named):
    name, chain = named
    qa, dqa, ddqa = samples(name, np.linspace(0.0, 5.0, 60))
    py, cc = inverse_both(monkeypatch, chain, qa, dqa, ddqa)
    assert py.shape == cc.shape == (len(qa), chain.na)
    assert close(py, cc), (name, np.abs(py - cc).max())


@pytest.mark.parametrize("kind", NEW)
def test_compiled_forces_drive_the_in_tree_twin(monkeypatch, kind):
    """The independent route: constraintDynamics on the cut joint put in the tree."""
    a = kind_chain(kind)
    qa, dqa, ddqa = samples(kind)
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    tau = compiled_inverse.inverse_fast(a, qa, dqa, ddqa, None, False)
    assert tau is not None
    monkeypatch.setenv("NOC_KERNEL", "python")  # the check's own state by the other path
    check = noc.check_constraint_dynamics(a, qa, dqa, ddqa, tau_a=tau)
    assert check.ok(1e-9), check
    wrong = noc.check_constraint_dynamics(a, qa, dqa, ddqa, tau_a=tau * (1 + 1e-7))
    assert not wrong.ok(1e-9)


def test_compiled_linear_coupling_is_pinocchios_mimic_joint(monkeypatch):
    scaling, offset = 0.7, 0.2
    ch = tc.chain((offset, scaling))
    ch.dof  # noqa: B018 (the mobility counted: the kernel runs from the second call)
    m = tc.tree()
    mimic = pin.transformJointIntoMimic(m, m.getJointId("drive"), m.getJointId("follow"),
                                        scaling, offset)
    qa, dqa, ddqa = samples("linear coupling")
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    tau = compiled_inverse.inverse_fast(ch, qa, dqa, ddqa, None, False)
    assert tau is not None
    data = mimic.createData()
    for k in range(len(qa)):
        ref = pin.rnea(mimic, data, qa[k], dqa[k], ddqa[k])
        assert tc.rel(tau[k], ref) < 1e-9


@pytest.mark.parametrize("name", ["polynomial coupling", "revolute+coupling"])
def test_compiled_couplings_pass_the_kkt_check(monkeypatch, name):
    chain = kind_chain(name)
    qa, dqa, ddqa = samples(name)
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    tau = compiled_inverse.inverse_fast(chain, qa, dqa, ddqa, None, False)
    assert tau is not None
    monkeypatch.setenv("NOC_KERNEL", "python")
    assert noc.check_constraint_dynamics(chain, qa, dqa, ddqa, tau_a=tau).ok(1e-9)
    assert not noc.check_constraint_dynamics(chain, qa, dqa, ddqa,
                                             tau_a=tau * (1 + 1e-7)).ok(1e-9)


def _state(name, chain):
    """A closed state (q, dq, ddq) of the chain's motion, and an open q near it."""
    s = noc.State.from_actuated(chain, *(x[-2] for x in samples(name)))
    q_open = pin.integrate(chain.model, s.q, 1e-3 * np.linspace(1.0, -1.0, chain.nv))
    return s, q_open


def _python_accelerations(chain, q, dq, ddq):
    """Phi ddq + gamma in the local rows of ClosedChain._evaluate, by the Python path."""
    model = chain.model
    data = model.createData()
    pin.forwardKinematics(model, data, q, dq, ddq)
    e = np.empty(chain.nc)
    for cm, cd, rows, _ in chain._anchors:
        cm.calc(model, data, cd)
        e[rows] = cd.constraint_acceleration_error
    chain._accelerations(data, q, dq, ddq, e)
    return e


def test_the_kernels_rows_are_the_python_rows(named):
    """The kernel's residual, Phi and Phi ddq + gamma equal ClosedChain._evaluate's and the
    Python accelerations (closed and open configurations), to rounding."""
    name, chain = named
    kernel = chains.kernel_of(loader._load()[0], chain)
    s, q_open = _state(name, chain)
    for q in (s.q, q_open):
        r, P = kernel.closure_rows(q)
        r_py, P_py = chain._evaluate(q, chain.model.createData())
        assert np.abs(r - r_py).max() <= 1e-13 * max(1.0, np.abs(r_py).max()), name
        assert np.abs(P - P_py).max() <= 1e-13 * np.abs(P_py).max(), name
        e = kernel.closure_accelerations(q, s.dq, s.ddq)
        e_py = _python_accelerations(chain, q, s.dq, s.ddq)
        assert np.abs(e - e_py).max() <= 1e-12 * max(1.0, np.abs(e_py).max()), name
    assert np.linalg.norm(kernel.closure_rows(s.q)[0]) <= chain.tol
    assert np.linalg.norm(kernel.closure_rows(q_open)[0]) > 1e-6


def test_the_kernels_phi_and_acceleration_are_the_derivatives_of_its_residual(named):
    """Independently of the Python rows: central differences of the kernel's own residual,
    along each velocity direction (Phi) and along the curve q(t) = q + dq t + ddq t^2 / 2
    (Phi ddq + gamma; these chains are revolutes only, so the curve is exact)."""
    name, chain = named
    kernel = chains.kernel_of(loader._load()[0], chain)
    s, q_open = _state(name, chain)
    model = chain.model
    assert model.nq == model.nv  # revolutes only: q(t) below is the curve itself
    for q in (s.q, q_open):
        P = kernel.closure_rows(q)[1]
        h = 1e-6
        fd = np.column_stack([
            (kernel.closure_rows(q + h * e)[0] - kernel.closure_rows(q - h * e)[0]) / (2 * h)
            for e in np.eye(model.nv)])
        assert np.abs(fd - P).max() <= 1e-7 * max(1.0, np.abs(P).max()), name
        h = 1e-4

        def r(t, q=q):
            return kernel.closure_rows(q + s.dq * t + s.ddq * t * t / 2)[0]

        fd2 = (r(h) - 2 * r(0.0) + r(-h)) / (h * h)
        e = kernel.closure_accelerations(q, s.dq, s.ddq)
        assert np.abs(fd2 - e).max() <= 1e-5 * max(1.0, np.abs(e).max()), name


def test_the_rows_refuse_vectors_of_another_size():
    chain = kind_chain("universal")
    kernel = chains.kernel_of(loader._load()[0], chain)
    q, v = chain.q_reference, np.zeros(chain.nv)
    with pytest.raises(ValueError, match="shape"):
        kernel.closure_rows(q[:-1])
    with pytest.raises(ValueError, match="shape"):
        kernel.closure_accelerations(q, v[:-1], v)
    with pytest.raises(ValueError, match="shape"):
        kernel.closure_accelerations(q, v, np.zeros(chain.nv + 1))


@pytest.mark.parametrize("kind", ["revolute", "cylindrical"])
def test_redundant_rows_of_a_kind_run_compiled(monkeypatch, kind):
    """The planar four-bar closed by a revolute (5 rows) or a cylindrical (4 rows) closure
    about its joints' axis: rows that vanish identically, 2 passive velocities (the kernel's
    normal equations), from a guess; both paths, and the twin's constraintDynamics."""
    chain = noc.ClosedChain(fourbar.model(), [noc.Closure("loop_1_point_1", "loop_1_point_2",
                                                          kind, axis=(0.0, 1.0, 0.0))],
                            ["crank"])
    guess = fourbar.guess(0.3)
    t = np.linspace(0.0, 1.0, 30)[:, None]
    qa, dqa, ddqa = 0.3 + 0.2 * np.sin(2 * t), 0.4 * np.cos(2 * t), -0.8 * np.sin(2 * t)
    noc.inverse_dynamics(chain, qa[0], dqa[0], ddqa[0], q_guess=guess)  # mobility counted
    assert chain.nc > len(chain.idx_u) == 2
    py, cc = inverse_both(monkeypatch, chain, qa[7], dqa[7], ddqa[7], q_guess=guess)
    assert close(py, cc), (py, cc)
    py, cc = inverse_both(monkeypatch, chain, qa, dqa, ddqa, q_guess=guess)
    assert close(py, cc), np.abs(py - cc).max()
    monkeypatch.setenv("NOC_KERNEL", "python")
    assert noc.check_constraint_dynamics(chain, qa, dqa, ddqa, q_guess=guess, tau_a=cc).ok(1e-9)
