"""One kinematic pass for the inverse dynamics and the joint-space model (``cpp/passes.cpp``).

Where every joint's motion subspace is constant in its own frame, the kernel takes the
twists, accelerations and joint forces from the closure pass's world Jacobian instead of
forwardKinematics and rnea, and the joint-space model by eq. 32 body by body instead of
crba and computeCoriolisMatrix (``ChainKernel.world``). The independent route is Pinocchio's
own passes, on the same kernel with ``world = False``: the forces, the regressor and the
joint-space model agree to 1e-12 (forward dynamics to 1e-10), at fast motions whose velocity
terms dominate. A chain with another joint (the 3-PSP's MJCF has a composite one) keeps
Pinocchio's passes. The compare mode of the whole suite checks both against the Python path.
"""

import numpy as np
import pinocchio as pin
import pytest
from both_paths import CHAINS, built, close, motion, needs_kernel, with_and_without

import noc
from noc.compiled import chains, loader

pytestmark = needs_kernel

#: the joints whose motion subspace is constant in their own frame, with no bias term
CONSTANT_SUBSPACE = {
    "JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned",
    "JointModelRUBX", "JointModelRUBY", "JointModelRUBZ",
    "JointModelRevoluteUnboundedUnaligned", "JointModelPX", "JointModelPY", "JointModelPZ",
    "JointModelPrismaticUnaligned", "JointModelSpherical", "JointModelFreeFlyer",
    "JointModelTranslation"}


@pytest.fixture(scope="module", params=sorted(CHAINS))
def named(request):
    chain = built(request.param)
    return request.param, chain, chains.kernel_of(loader._load()[0], chain)


def _fast(chain, n=12):
    """A motion of n samples whose velocities are 50 times the default's, plus 0.3."""
    qa, dqa, ddqa = motion(chain, n)
    return qa, 50.0 * dqa + 0.3, ddqa


def _both_passes(kernel, call):
    """call() with the world pass and with Pinocchio's passes."""
    return with_and_without(kernel, "world", call)


def test_the_world_pass_runs_where_every_joint_allows_it(named):
    name, chain, kernel = named
    allowed = all(j.shortname() in CONSTANT_SUBSPACE for j in list(chain.model.joints)[1:])
    assert kernel.world == allowed, name
    if name == "psp3-mjcf":  # a composite joint: Pinocchio's passes
        assert not allowed
    if name.startswith("psp3-") and name != "psp3-mjcf":
        assert allowed  # revolute, prismatic, spherical and free-flyer joints


def test_the_world_pass_cannot_be_forced_on_another_joint():
    kernel = chains.kernel_of(loader._load()[0], built("psp3-mjcf"))
    kernel.world = True
    assert not kernel.world


def test_inverse_dynamics_equals_pinocchios_passes(monkeypatch, named):
    """One sample, a batch and a motion from a guess: the forces to 1e-12 of Pinocchio's
    forwardKinematics + rnea on the same kernel."""
    name, chain, kernel = named
    if not kernel.world:
        pytest.skip("Pinocchio's passes on this chain")
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    qa, dqa, ddqa = _fast(chain)
    calls = [lambda: noc.inverse_dynamics(chain, qa[3], dqa[3], ddqa[3]),
             lambda: noc.inverse_dynamics(chain, qa, dqa, ddqa),
             lambda: noc.inverse_dynamics(chain, qa, dqa, ddqa, q_guess=chain.q_reference)]
    for call in calls:
        world, passes = _both_passes(kernel, call)
        assert close(passes, world, 1e-12), (name, np.abs(world - passes).max())


def test_forward_dynamics_and_the_regressor_equal_pinocchios_passes(monkeypatch, named):
    """The rnea bias of forward dynamics and the rates of the regressor use the pass too
    (ddqa to 1e-10: I ddqa = tau_a - b carries the bias's rounding times cond(I))."""
    name, chain, kernel = named
    if not kernel.world:
        pytest.skip("Pinocchio's passes on this chain")
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    qa, dqa, ddqa = _fast(chain)
    monkeypatch.setenv("NOC_KERNEL", "python")
    tau = noc.inverse_dynamics(chain, qa, dqa, ddqa, q_guess=chain.q_reference)
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    world, passes = _both_passes(kernel, lambda: noc.forward_dynamics(
        chain, qa, dqa, tau, q_guess=chain.q_reference))
    # ddqa solves I ddqa = tau_a - b: the bias's rounding times cond(I) (3e-12 on the Delta)
    assert close(passes, world, 1e-10), name
    assert close(ddqa, world, 1e-9), name  # and it inverts the Python path's forces
    world, passes = _both_passes(kernel, lambda: noc.regressor(
        chain, qa, dqa, ddqa, q_guess=chain.q_reference))
    assert close(passes, world, 1e-12), name


def test_the_joint_space_model_equals_pinocchios_passes(monkeypatch, named):
    """I, C, tau_g by eq. 32 body by body from the closure pass, against crba,
    computeCoriolisMatrix, computeGeneralizedGravity and computeJointJacobiansTimeVariation
    on the same kernel: to 1e-12 of each matrix's largest entry; one sample and a batch."""
    name, chain, kernel = named
    if not kernel.world:
        pytest.skip("Pinocchio's passes on this chain")
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    qa, dqa, _ = _fast(chain)
    for args in ((qa[5], dqa[5]), (qa, dqa)):
        world, passes = _both_passes(kernel, lambda args=args: noc.joint_space_model(
            chain, *args))
        for field in ("I", "C", "tau_g"):
            a, b = getattr(passes, field), getattr(world, field)
            assert close(a, b, 1e-12), (name, field, np.abs(a - b).max())


def test_a_tenth_of_a_nanonewton_is_seen(monkeypatch):
    """The comparison above is tight: Pinocchio's passes on an armature 1e-9 off (which
    both routes read from the model) differ from the world pass beyond 1e-12."""
    chain = built("psp3-spherical")
    kernel = chains.kernel_of(loader._load()[0], chain)
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    qa, dqa, ddqa = _fast(chain)
    world = noc.inverse_dynamics(chain, qa, dqa, 1e3 * ddqa)
    armature = chain.model.armature.copy()
    try:
        kernel.world = False
        chain.model.armature = armature + 1e-9
        passes = noc.inverse_dynamics(chain, qa, dqa, 1e3 * ddqa)
    finally:
        chain.model.armature = armature
        kernel.world = True
    assert not close(passes, world, 1e-12)
    assert close(passes, world, 1e-6)


def test_the_pass_after_the_kernels_data_moved(monkeypatch):
    """The kernel's rows at another q move its data off the closure pass: the next inverse
    dynamics evaluates it again (the q of the pass is kept), the same forces."""
    chain = built("psp3-spherical")
    kernel = chains.kernel_of(loader._load()[0], chain)
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    qa, dqa, ddqa = _fast(chain)
    first = noc.inverse_dynamics(chain, qa[2], dqa[2], ddqa[2])
    q_other = pin.integrate(chain.model, chain.q_reference, np.full(chain.nv, 0.05))
    kernel.closure_rows(q_other)
    kernel.closure_accelerations(q_other, np.ones(chain.nv), np.ones(chain.nv))
    assert np.array_equal(noc.inverse_dynamics(chain, qa[2], dqa[2], ddqa[2]), first)
