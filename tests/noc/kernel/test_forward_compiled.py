"""Forward dynamics and the joint-space model on the compiled kernel (issue 26, forward).

Both paths on the chains of ``both_paths.CHAINS`` (the 3-PSP cuts with their closed form,
the five-bar, the 3-RPS and the Delta by URDF + YAML and MJCF, the 3-PSP's MJCF), one sample
and a motion, with and without ``q_guess``: equal to 1e-10 relative, with a spy that the
compiled path did not hand the call back. The independent routes: the compiled ddqa under
tau_a drives ``pin.constraintDynamics`` (S^T tau_a) to the same accelerations; the compiled I
is symmetric positive definite, and I ddqa + C dqa - tau_g is the compiled inverse dynamics;
I_dot - 2 C is skew-symmetric (I_dot by central differences along a motion). Planted faults:
a kernel 1e-9 off is caught by NOC_KERNEL=compare; a singular inertia is handed back and
refused as on the Python path.
"""

import numpy as np
import pytest
from both_paths import (
    CHAINS,
    both,
    built,
    chain_fixture,
    close,
    motion,
    needs_kernel,
    planted_off_is_caught,
    spied_forward,
    spied_joint_space,
)

import noc
from noc.compiled import chains, loader

pytestmark = needs_kernel

#: the 3-PSP's MJCF has a JointModelComposite, for which pin.computeJointJacobiansTimeVariation
#: gives a dJ off its central differences by O(1) (checked by hand): Phi_dot, L_dot and the
#: joint-space model's C read it on both paths, so there I ddqa + C dqa - tau_g is off the
#: inverse dynamics (which needs no dJ) by about 3e-7 relative at these slow motions, while
#: the two paths agree with each other. The tests below say so, and fail once that is mended.
COMPOSITE = "psp3-mjcf"


def name_of(request):
    return request.node.callspec.params["chain"]


chain = chain_fixture(sorted(CHAINS))


def forces(chain, n):
    """A motion of n samples and its actuator forces (Python path), (n, na) each."""
    qa, dqa, ddqa = motion(chain, n)
    return qa, dqa, ddqa, noc.inverse_dynamics(chain, qa, dqa, ddqa)


@pytest.mark.parametrize("method", ["fast", "noc"])
@pytest.mark.parametrize("guessed", [False, True])
@pytest.mark.parametrize("n", [1, 30])
def test_forward_dynamics_is_the_python_result(request, monkeypatch, chain, method, guessed,
                                               n):
    monkeypatch.setenv("NOC_KERNEL", "python")
    qa, dqa, ddqa, tau = forces(chain, 30)
    args = (qa[7], dqa[7], tau[7]) if n == 1 else (qa, dqa, tau)
    kw = {"method": method, **({"q_guess": chain.q_reference} if guessed else {})}
    py, cc = both(monkeypatch, noc.forward_dynamics, spied_forward, chain, *args, **kw)
    assert py.shape == cc.shape == args[0].shape
    assert close(py, cc), np.abs(py - cc).max()
    # the accelerations of the motion's forces: the inverse dynamics' input
    expected = ddqa[7] if n == 1 else ddqa
    if method == "noc" and name_of(request) == COMPOSITE:
        assert not close(cc, expected, 1e-9) and close(cc, expected, 1e-4)
    else:
        assert close(cc, expected, 1e-9), np.abs(cc - expected).max()


@pytest.mark.parametrize("guessed", [False, True])
@pytest.mark.parametrize("n", [1, 30])
def test_joint_space_model_is_the_python_result(monkeypatch, chain, guessed, n):
    qa, dqa, _ = motion(chain, 30)
    args = (qa[4], dqa[4]) if n == 1 else (qa, dqa)
    kw = {"q_guess": chain.q_reference} if guessed else {}
    py, cc = both(monkeypatch, noc.joint_space_model, spied_joint_space, chain, *args, **kw)
    for name in ("I", "C", "tau_g", "q", "dq"):
        a, b = getattr(py, name), getattr(cc, name)
        assert a.shape == b.shape, name
        scale = max(float(np.abs(a).max()), float(np.abs(b).max()))
        assert np.abs(a - b).max() <= 1e-10 * scale + 1e-13, (name, np.abs(a - b).max())


def test_compiled_accelerations_drive_constraint_dynamics(monkeypatch, chain):
    """The independent route: pin.constraintDynamics under S^T tau_a gives the compiled ddqa."""
    qa, dqa, _, _ = forces(chain, 6)
    tau = np.cos(np.arange(6 * chain.na)).reshape(6, chain.na)  # not the motion's forces
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    calls = spied_forward(monkeypatch)
    ddqa = noc.forward_dynamics(chain, qa, dqa, tau)
    assert calls == [True]
    monkeypatch.setenv("NOC_KERNEL", "python")  # the check's own state by the other path
    check = noc.check_constraint_dynamics(chain, qa, dqa, ddqa, tau_a=tau)
    assert check.ok(1e-9), check


def test_compiled_joint_space_model_is_the_inverse_dynamics(request, monkeypatch, chain):
    """I symmetric positive definite; I ddqa + C dqa - tau_g is the compiled inverse dynamics."""
    qa, dqa, ddqa = motion(chain, 8)
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    calls = spied_joint_space(monkeypatch)
    model = noc.joint_space_model(chain, qa, dqa)
    tau = noc.inverse_dynamics(chain, qa, dqa, ddqa)
    assert calls == [True]
    assert np.array_equal(model.I, np.swapaxes(model.I, 1, 2))
    assert np.all(np.linalg.eigvalsh(model.I) > 0.0)
    if name_of(request) == COMPOSITE:
        assert not close(model.tau_a(dqa, ddqa), tau, 1e-9)
        assert close(model.tau_a(dqa, ddqa), tau, 1e-5)
    else:
        assert close(model.tau_a(dqa, ddqa), tau, 1e-9), np.abs(model.tau_a(dqa, ddqa) - tau).max()


def test_compiled_coriolis_matrix_makes_i_dot_minus_2c_skew(request, monkeypatch, chain):
    """C is the factorisation of eq. 32 (not only C dqa): I_dot - 2 C is skew-symmetric."""
    qa0, dqa0, _ = (x[10] for x in motion(chain, 20))
    h = 1e-4  # truncation about h^2, the completion's noise about 1e-13 / h
    qa = qa0 + h * np.array([-1.0, 0.0, 1.0])[:, None] * dqa0
    dqa = np.broadcast_to(dqa0, qa.shape)
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    model = noc.joint_space_model(chain, qa, dqa, q_guess=chain.q_reference)
    I_dot = (model.I[2] - model.I[0]) / (2 * h)
    S = I_dot - 2 * model.C[1]
    # I_dot's noise: the completion's (about 1e-13 / h) times dI/dq
    allowed = 1e-5 * float(np.abs(model.C[1]).max()) + 1e-6 * float(
        np.abs(model.I[1]).max() * np.abs(dqa0).max())
    gap = float(np.abs(S + S.T).max())
    if name_of(request) == COMPOSITE:
        assert gap > 0.1 * float(np.abs(model.C[1]).max())
    else:
        assert gap <= allowed, (gap, allowed)


@pytest.mark.parametrize("function", ["forward", "joint_space"])
def test_compare_mode_catches_a_planted_wrong_kernel(monkeypatch, chain, function):
    """NOC_KERNEL=compare raises on a kernel 1e-9 off, and the real one passes."""
    qa, dqa, _, tau = forces(chain, 3)

    def call():
        if function == "forward":
            return noc.forward_dynamics(chain, qa, dqa, tau)
        return noc.joint_space_model(chain, qa, dqa).I

    planted_off_is_caught(monkeypatch, chain, chains.kernel_of, "dynamics_", call,
                          match="differs between the compiled")


def test_a_singular_inertia_is_handed_back_and_refused_alike(monkeypatch):
    """A massless chain: I = 0 is not positive definite; both paths raise the same error."""
    c = built("fivebar-urdf")
    for i in range(1, c.model.njoints):
        inertia = c.model.inertias[i]
        inertia.mass = 0.0
        inertia.inertia = np.zeros((3, 3))
        c.model.inertias[i] = inertia
    qa, dqa, _ = (x[2] for x in motion(c, 4))
    errors = {}
    for path in ("python", "compiled"):
        monkeypatch.setenv("NOC_KERNEL", path)
        calls = spied_forward(monkeypatch)
        with pytest.raises(noc.SingularConfiguration) as info:
            noc.forward_dynamics(c, qa, dqa, np.ones(c.na))
        errors[path] = (type(info.value), str(info.value))
        assert calls == [False]  # the Python path, or the kernel handing back
    assert errors["python"] == errors["compiled"]


def test_friction_stays_on_the_python_path(monkeypatch):
    c = built("psp3-spherical")
    qa, dqa, _, tau = forces(c, 3)
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    calls = spied_forward(monkeypatch)
    friction = noc.Friction(viscous={name: 0.1 for name in c.model.names[1:]})
    with_friction = noc.forward_dynamics(c, qa, dqa, tau, friction=friction)
    assert calls == []
    assert not close(with_friction, noc.forward_dynamics(c, qa, dqa, tau), 1e-6)


@pytest.mark.parametrize("name", ["psp3-spherical", "fivebar-urdf"])
def test_simulate_runs_on_the_compiled_forward_dynamics(monkeypatch, name):
    """noc.simulate's every evaluation by the kernel: the Python path's motion, energy kept.

    The accelerations differ by rounding, so the adaptive steps differ a little: the motions
    agree to the integration's tolerance at the output times.
    """
    c = built(name)
    qa0 = c.qa_of(c.q_reference)
    dqa0 = 0.05 * np.linspace(1.0, 2.0, c.na)

    def forces(t, qa, dqa):
        return 0.1 * np.sin(3.0 * t + np.arange(c.na))

    runs = {}
    for path in ("python", "compiled"):
        monkeypatch.setenv("NOC_KERNEL", path)
        calls = spied_forward(monkeypatch)
        runs[path] = noc.simulate(c, qa0, dqa0, (0.0, 0.2), forces=forces,
                                  t_eval=np.linspace(0.0, 0.2, 11), rtol=1e-10, atol=1e-12)
        assert calls and all(calls) == (path == "compiled"), calls[:3]
    py, cc = runs["python"], runs["compiled"]
    assert np.array_equal(py.t, cc.t)
    for x, y in ((py.qa, cc.qa), (py.dqa, cc.dqa)):
        assert np.abs(x - y).max() <= 1e-8 * max(np.abs(x).max(), 1.0), np.abs(x - y).max()
    assert np.abs(cc.energy_balance).max() <= 1e-8 * max(np.abs(cc.total).max(), 1.0)


def test_the_kernel_refuses_wrong_sizes_at_its_boundary():
    """Sizes the Python layer would never pass raise ValueError in the kernel, not a crash."""
    c = built("fivebar-urdf")
    kernel = chains.kernel_of(loader._load()[0], c)
    q, na = c.reference_start.q, c.na
    good = np.zeros(na)
    for call in (lambda: kernel.dynamics_closed(0, q[:-1], good, good, 1.0),
                 lambda: kernel.dynamics_closed(0, q, np.zeros(na + 1), good, 1.0),
                 lambda: kernel.dynamics_closed(1, q, good, np.zeros(na - 1), 1.0),
                 lambda: kernel.dynamics_closed(7, q, good, good, 1.0),
                 lambda: kernel.dynamics_from(2, q, np.zeros(na + 2), good, good, True),
                 lambda: kernel.dynamics_closed_batch(0, q[None], np.zeros((2, na)),
                                                      np.zeros((2, na)), 1.0),
                 lambda: kernel.dynamics_motion(0, q, np.zeros((3, na)), np.zeros((3, na)),
                                                np.zeros((2, na)), True)):
        with pytest.raises(ValueError):
            call()
    row = kernel.dynamics_closed(2, q, good, good, 1.0)  # the right sizes run
    assert row.shape == (kernel.dynamics_width(2),) == (2 * na * na + na + c.nq + c.nv,)


@pytest.mark.parametrize("function", ["forward", "joint_space"])
def test_a_mode_change_is_reported_alike(monkeypatch, function):
    """What the kernel hands back runs on the Python path: the same error, the same row."""
    c = built("fivebar-urdf")
    qa = c.qa_of(c.q_reference) + np.linspace(0.0, 3.0, 40)[:, None] * np.array([1.0, -1.0])
    z = np.zeros_like(qa)
    errors = {}
    for path in ("python", "compiled"):
        monkeypatch.setenv("NOC_KERNEL", path)
        calls = (spied_forward if function == "forward" else spied_joint_space)(monkeypatch)
        with pytest.raises(noc.NocError) as info:
            if function == "forward":
                noc.forward_dynamics(c, qa, z, z)
            else:
                noc.joint_space_model(c, qa, z)
        assert calls == [False]  # the Python path, or the kernel handing back
        errors[path] = (type(info.value), info.value.sample, str(info.value))
    assert errors["python"] == errors["compiled"]
