"""Every closure kind and joint coupling on the compiled kernel (issue 26, part kinds).

The mechanisms of ``tests/noc/kinds/mechanisms.py`` (a spatial arm closed by each kind), a
kind and a coupling together, and the couplings of ``test_coupling.py`` (linear, polynomial,
without joint2): the compiled inverse dynamics equals the Python path to 1e-10 (a spy
asserts that the kernel did not hand the call back), and independently drives Pinocchio's
constraintDynamics on the in-tree twin (``noc.check_constraint_dynamics``) or, for a linear
coupling, equals Pinocchio's rnea of the mimic joint. Planted faults in the kernel's spec
(a tilted axis, a wrong derivative of a coupling) and in the Python rows are caught by the
compare mode; a bad spec is refused at the boundary (never a crash).
"""

import sys
from pathlib import Path

import fourbar  # tests/ is on the path (tests/conftest.py)
import numpy as np
import pinocchio as pin
import pytest

import noc
from noc.compiled import chains, loader
from noc.compiled import inverse as compiled_inverse
from noc.compiled import rows as compiled_rows
from noc.model import kinds

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "kinds"))
import mechanisms as mm  # noqa: E402
import test_coupling as tc  # noqa: E402

needs_kernel = pytest.mark.skipif(loader._load()[0] is None,
                                  reason="noc._kernel is not built here (pip install .)")
pytestmark = needs_kernel

NEW = ["revolute", "distance", "universal", "prismatic", "cylindrical", "planar"]
TIMES = np.linspace(0.0, 5.0, 6)


def kind_chain(name):
    """A chain of one new kind, a kind with a coupling, or a coupling alone, its mobility
    counted (as the first call of any function does: the kernel runs from the second)."""
    chain = _kind_chain(name)
    chain.dof  # noqa: B018
    return chain


def _kind_chain(name):
    if name == "revolute+coupling":
        return mm.coupled("revolute")
    if name == "linear coupling":
        return tc.chain((0.2, 0.7))
    if name == "polynomial coupling":
        return tc.chain((0.1, 0.8, -0.5, 0.3), 0.05, 0.2)
    if name == "coupling without joint2":
        return noc.ClosedChain(tc.tree(), [noc.JointCoupling("follow", None, (0.3,),
                                                             offset1=0.1)], tc.ACTUATED)
    return mm.built(name)[0]


COUPLED = ["revolute+coupling", "linear coupling", "polynomial coupling",
           "coupling without joint2"]
NAMES = NEW + COUPLED


def samples(name, times=TIMES):
    """qa, dqa, ddqa (N, 2) of a smooth motion of the chain's two actuated joints."""
    fn = tc.motion if "coupling" in name and "+" not in name else mm.motion
    if name == "revolute+coupling":
        times = np.linspace(0.0, 2.0, max(3, len(times)))  # its workspace ends before t = 2.5
    rows = [fn(t) for t in times]
    return tuple(np.array([r[k] for r in rows]) for k in range(3))


@pytest.fixture(scope="module", params=NAMES)
def named(request):
    return request.param, kind_chain(request.param)


def both(monkeypatch, chain, *args, **kw):
    """tau by the Python path and by the compiled path (which must not hand back)."""
    monkeypatch.setenv("NOC_KERNEL", "python")
    py = noc.inverse_dynamics(chain, *args, **kw)
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    calls = []
    real = compiled_inverse.inverse_fast

    def spy(*a):
        out = real(*a)
        calls.append(out is not None)
        return out

    monkeypatch.setattr("noc.dynamics.inverse.inverse_fast", spy)
    cc = noc.inverse_dynamics(chain, *args, **kw)
    monkeypatch.setattr("noc.dynamics.inverse.inverse_fast", real)
    assert calls == [True], "the compiled path handed the call back"
    return py, cc


def close(a, b, rtol=1e-10):
    scale = max(float(np.abs(a).max()), 1e-300)
    return float(np.abs(a - b).max()) <= rtol * scale


def test_every_kind_and_coupling_is_eligible(named):
    name, chain = named
    assert chain._general and chains.eligible(chain), name


@pytest.mark.parametrize("guessed", [False, True])
def test_one_sample_is_the_python_result(monkeypatch, named, guessed):
    name, chain = named
    qa, dqa, ddqa = (x[-1] for x in samples(name))
    kw = {"q_guess": chain.q_reference} if guessed else {}
    py, cc = both(monkeypatch, chain, qa, dqa, ddqa, **kw)
    assert py.shape == cc.shape == (chain.na,)
    assert close(py, cc), (name, py, cc)


def test_a_motion_is_the_python_result(monkeypatch, named):
    name, chain = named
    qa, dqa, ddqa = samples(name, np.linspace(0.0, 5.0, 60))
    py, cc = both(monkeypatch, chain, qa, dqa, ddqa)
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
    py, cc = both(monkeypatch, chain, qa[7], dqa[7], ddqa[7], q_guess=guess)
    assert close(py, cc), (py, cc)
    py, cc = both(monkeypatch, chain, qa, dqa, ddqa, q_guess=guess)
    assert close(py, cc), np.abs(py - cc).max()
    monkeypatch.setenv("NOC_KERNEL", "python")
    assert noc.check_constraint_dynamics(chain, qa, dqa, ddqa, q_guess=guess, tau_a=cc).ok(1e-9)


# ------------------------------------------------------------------ planted faults


def _planted_spec(monkeypatch, change):
    """rows_spec as the kernel reads it, with ``change(extras)`` applied to its extras."""
    real = compiled_rows.rows_spec

    def wrong(chain):
        closures, placements, extras = real(chain)
        return closures, placements, change(list(extras))

    monkeypatch.setattr(chains, "rows_spec", wrong)


def _compare_raises(monkeypatch, chain, qa, dqa, ddqa):
    """Compare mode on ``chain``: the kernel ran (no hand back) and KernelMismatch is raised."""
    monkeypatch.setenv("NOC_KERNEL", "compare")
    calls = []
    real = compiled_inverse.inverse_fast

    def spy(*a):
        out = real(*a)
        calls.append(out is not None)
        return out

    monkeypatch.setattr("noc.dynamics.inverse.inverse_fast", spy)
    with pytest.raises(noc.KernelMismatch, match="noc.inverse_dynamics"):
        noc.inverse_dynamics(chain, qa, dqa, ddqa)
    assert calls == [True]


def test_compare_passes_the_true_spec(monkeypatch):
    monkeypatch.setenv("NOC_KERNEL", "compare")
    for name in ("revolute", "polynomial coupling"):
        noc.inverse_dynamics(kind_chain(name), *samples(name))


def test_a_tilted_axis_in_the_spec_is_caught(monkeypatch):
    """A revolute's axis in c2 (B) tilted by 1e-4 rad: another mechanism, caught."""
    tilt = pin.exp3(np.array([1e-4, 0.0, 0.0]))

    def change(extras):
        T, N, B = extras[0]
        extras[0] = (T, N, np.ascontiguousarray(B @ tilt.T))
        return tuple(extras)

    _planted_spec(monkeypatch, change)
    _compare_raises(monkeypatch, kind_chain("revolute"), *samples("revolute"))


def test_a_wrong_sign_of_a_translation_row_is_not_a_fault_but_a_wrong_mix_is(monkeypatch):
    """A row's sign does not change L (nor the forces); a translation row mixed with another
    direction (here a prismatic's n1 row turned towards its axis a) is a wrong joint."""
    chain = kind_chain("prismatic")
    qa, dqa, ddqa = samples("prismatic")
    monkeypatch.setenv("NOC_KERNEL", "python")
    good = noc.inverse_dynamics(chain, qa, dqa, ddqa)

    def flip(extras):
        T, N, B = extras[0]
        extras[0] = (-T, N, B)
        return tuple(extras)

    _planted_spec(monkeypatch, flip)
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    flipped = compiled_inverse.inverse_fast(kind_chain("prismatic"), qa, dqa, ddqa, None,
                                            False)
    assert flipped is not None and close(good, flipped)

    ev = chain._kind_rows[0]
    a = ev.N[0]  # a prismatic's rotation rows are (a, n1, n2): its axis first

    def mix(extras):
        T, N, B = extras[0]
        T = T.copy()
        T[0] = T[0] + 1e-3 * a
        extras[0] = (T, N, B)
        return tuple(extras)

    _planted_spec(monkeypatch, mix)
    _compare_raises(monkeypatch, kind_chain("prismatic"), qa, dqa, ddqa)


def test_a_wrong_coupling_derivative_in_the_spec_is_caught(monkeypatch):
    """The polynomial's derivative 0.1 % off: the residual (and q) stays right, L is wrong."""

    def change(extras):
        idx, off, c, dc, ddc = extras[0]
        extras[0] = (idx, off, c, dc * 1.001, ddc)
        return tuple(extras)

    _planted_spec(monkeypatch, change)
    name = "polynomial coupling"
    _compare_raises(monkeypatch, kind_chain(name), *samples(name))


def test_a_wrong_second_derivative_of_a_coupling_is_caught(monkeypatch):
    """The drift of the coupling (poly'') 0.1 % off: only the accelerations are wrong."""

    def change(extras):
        idx, off, c, dc, ddc = extras[0]
        extras[0] = (idx, off, c, dc, ddc * 1.001)
        return tuple(extras)

    _planted_spec(monkeypatch, change)
    name = "polynomial coupling"
    _compare_raises(monkeypatch, kind_chain(name), *samples(name))


def test_compare_catches_a_planted_wrong_python_row(monkeypatch):
    """The other way round: the Python rows' drift 0.1 % off, the kernel's right."""
    acceleration = kinds.KindRows.acceleration
    monkeypatch.setattr(kinds.KindRows, "acceleration",
                        lambda self, *args: acceleration(self, *args) * 1.001)
    _compare_raises(monkeypatch, kind_chain("universal"), *samples("universal"))


def test_compare_catches_a_kernel_1e9_off(monkeypatch):
    """NOC_KERNEL=compare raises on a kernel whose forces are 1e-9 relative off."""
    module = loader._load()[0]

    class Off:  # the real kernel, with every force moved by 1e-9 relative
        def __init__(self, kernel):
            self.kernel = kernel

        def __getattr__(self, name):
            attr = getattr(self.kernel, name)
            if name.startswith("inverse"):
                return lambda *a: np.asarray(attr(*a)) * (1.0 + 1e-9)
            return attr

    real = chains.kernel_of
    monkeypatch.setattr(compiled_inverse, "kernel_of", lambda m, c: Off(real(module, c)))
    _compare_raises(monkeypatch, kind_chain("cylindrical"), *samples("cylindrical"))


@pytest.mark.parametrize("change, what", [
    (lambda x: (x[0][:2],), "extras"),
    (lambda x: ((x[0][0], x[0][1], x[0][2][:1]),), "N and B"),
    (lambda x: ((x[0][0][:, :2], x[0][1], x[0][2]),), "3 columns"),
])
def test_a_bad_kind_spec_is_refused_not_a_crash(change, what):
    module = loader._load()[0]
    chain = kind_chain("prismatic")
    closures, placements, extras = compiled_rows.rows_spec(chain)
    with pytest.raises(ValueError, match=what):
        module.ChainKernel(chain.model, (closures, placements, change(list(extras))),
                           *_kernel_args(chain))


@pytest.mark.parametrize("index, value", [(0, 99.0), (1, -2.0), (3, 1e6)])
def test_a_coupling_index_outside_q_is_refused_not_a_crash(index, value):
    module = loader._load()[0]
    chain = kind_chain("polynomial coupling")
    closures, placements, extras = compiled_rows.rows_spec(chain)
    idx = extras[0][0].copy()
    idx[index] = value
    bad = ((idx, *extras[0][1:]),)
    with pytest.raises(ValueError, match="outside q or dq"):
        module.ChainKernel(chain.model, (closures, placements, bad), *_kernel_args(chain))


def test_a_joint_outside_the_model_is_refused_not_a_crash():
    module = loader._load()[0]
    chain = kind_chain("planar")
    closures, placements, extras = compiled_rows.rows_spec(chain)
    closures = closures.copy()
    closures[0, 2] = chain.model.njoints
    with pytest.raises(ValueError, match="not in the model"):
        module.ChainKernel(chain.model, (closures, placements, extras), *_kernel_args(chain))


def _kernel_args(chain):
    from noc.model.tracking import NEAR_SINGULAR

    return (np.asarray(chain.idx_a, dtype=float), np.asarray(chain.idx_u, dtype=float),
            np.asarray(chain.idx_qa, dtype=float), chains.mode_rows(chain), chain.tol,
            chain.max_iter, 0.9 * NEAR_SINGULAR)


# ------------------------------------------------------------------ errors on both paths


@pytest.mark.parametrize("path", ["compiled", "python", "compare"])
def test_a_distance_of_zero_length_is_still_refused(monkeypatch, path):
    monkeypatch.setenv("NOC_KERNEL", path)
    a = kind_chain("distance")
    with pytest.raises(noc.InvalidChain, match='kind="point"') as err:
        noc.ClosedChain(pin.Model(a.model), [noc.Closure("c1", "c2", "distance", length=0.0)],
                        mm.ACTUATED, q_reference=a.q_reference)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("path", ["compiled", "python", "compare"])
def test_a_coupling_on_a_multi_dof_joint_is_still_refused(monkeypatch, path):
    monkeypatch.setenv("NOC_KERNEL", path)
    free = tc.tree()
    j = free.addJoint(3, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    free.appendBodyToJoint(j, pin.Inertia.Random(), pin.SE3.Identity())
    with pytest.raises(noc.InvalidChain, match="one-dof") as err:
        noc.ClosedChain(free, [noc.JointCoupling("ball", "drive")], tc.ACTUATED)
    assert "\n" not in str(err.value)


def test_leaving_the_workspace_is_the_same_error_on_both_paths(monkeypatch):
    """The kernel hands the motion back where it cannot follow; Python reports it."""
    chain = kind_chain("revolute+coupling")
    qa, dqa, ddqa = samples("revolute", TIMES)  # reaches t = 5, beyond the workspace
    errors = {}
    for path in ("python", "compiled"):
        monkeypatch.setenv("NOC_KERNEL", path)
        with pytest.raises(noc.NocError) as err:
            noc.inverse_dynamics(chain, qa, dqa, ddqa)
        errors[path] = (type(err.value), str(err.value), getattr(err.value, "sample", None))
    assert errors["python"] == errors["compiled"]
    assert "\n" not in errors["python"][1]
