"""The compiled fast path equals the NOC layer (and so Pinocchio's constrained dynamics)."""

import tracemalloc

import numpy as np
import pytest
from common import NONSYM, rel

import noc
from psp3_pin import (
    InvalidParameter,
    Psp3,
    Psp3Params,
    ShapeError,
    SingularConfiguration,
    WorkspaceError,
)
from psp3_pin.fast import PARALLEL_MIN, FastDynamics
from psp3_pin.trajectories import aggressive, seed


@pytest.fixture(scope="module", params=["seed", "nonsym"])
def robot(request):
    return Psp3() if request.param == "seed" else Psp3(NONSYM)


@pytest.fixture(scope="module")
def fast(robot):
    return FastDynamics(robot)


@pytest.mark.parametrize("motion", [seed, aggressive])
def test_inverse_equals_the_literal_noc_form_on_every_cut(robot, fast, motion):
    traj = motion(robot.params).sample(61)
    tau = fast.inverse(traj.a, traj.da, traj.dda)
    for cut in ("spherical", "platform", "floating"):
        ref = noc.inverse_dynamics(robot.chain(cut), traj.a, traj.da, traj.dda, method="noc")
        assert rel(tau, ref) < 1e-12, cut
    single = np.array([fast.inverse(traj.a[k], traj.da[k], traj.dda[k]) for k in range(61)])
    assert np.abs(single - tau).max() == 0.0


def test_forward_equals_noc_and_inverts_inverse(robot, fast):
    traj = aggressive(robot.params).sample(41)
    tau = fast.inverse(traj.a, traj.da, traj.dda)
    dda = fast.forward(traj.a, traj.da, tau)
    assert rel(dda, traj.dda) < 1e-11
    rng = np.random.default_rng(3)
    other = tau + rng.normal(0, 2.0, tau.shape)
    ref = noc.forward_dynamics(robot.chain(), traj.a, traj.da, other)
    assert rel(fast.forward(traj.a, traj.da, other), ref) < 1e-11
    assert rel(fast.forward(traj.a[3], traj.da[3], other[3]), ref[3]) < 1e-11


def test_parallel_batches_equal_serial_ones(fast, robot):
    traj = aggressive(robot.params).sample(PARALLEL_MIN + 17)
    tau = fast.inverse(traj.a, traj.da, traj.dda)
    serial = np.concatenate([fast.inverse(traj.a[s], traj.da[s], traj.dda[s])
                             for s in np.array_split(np.arange(len(traj.t)), 3)])
    assert np.abs(tau - serial).max() == 0.0
    dda = fast.forward(traj.a, traj.da, tau)
    assert rel(dda, traj.dda) < 1e-11


def test_static_home_force():
    assert FastDynamics().inverse(np.full(3, 0.5), np.zeros(3), np.zeros(3)) \
        == pytest.approx([8.175] * 3, rel=1e-14)


def test_errors_name_the_sample():
    fast = FastDynamics()
    a = np.full((6, 3), 0.5)
    z = np.zeros((6, 3))
    a[4] = [0.5, 1.5, -0.5]  # no assembly
    with pytest.raises(WorkspaceError) as info:
        fast.inverse(a, z, z)
    assert info.value.sample == 4
    a[4] = [0.3, 0.7, 0.3]  # assembles, but beyond the tilt limit
    with pytest.raises(WorkspaceError) as info:
        fast.forward(a, z, z)
    assert info.value.sample == 4
    big = np.full((PARALLEL_MIN, 3), 0.5)
    big[PARALLEL_MIN - 2] = [0.5, 1.5, -0.5]
    with pytest.raises(WorkspaceError) as info:
        fast.inverse(big, np.zeros_like(big), np.zeros_like(big))
    assert info.value.sample == PARALLEL_MIN - 2
    with pytest.raises(ShapeError):
        fast.inverse(np.full(3, 0.5), np.array([0.0, np.nan, 0.0]), np.zeros(3))
    with pytest.raises(ShapeError) as info:
        fast.inverse(np.full((2, 3), 0.5), [[0, 0, 0], [1e200, 0, 0]], np.zeros((2, 3)))
    assert info.value.row == 1
    with pytest.raises(ShapeError):
        fast.inverse(np.full(4, 0.5), np.zeros(4), np.zeros(4))
    with pytest.raises(ShapeError):
        fast.inverse(np.full((2, 3), 0.5), np.zeros((3, 3)), np.zeros((2, 3)))
    assert issubclass(SingularConfiguration, noc.NocError)


@pytest.mark.parametrize("bad", [0, [], (), "", {}, 1.0, False, object(), Psp3Params,
                                 NONSYM.slider_mass])
def test_only_params_a_robot_or_none_are_accepted(bad):
    # 0 and [] used to fall through to the seed robot silently
    with pytest.raises(InvalidParameter) as info:
        FastDynamics(bad)
    assert type(info.value) is InvalidParameter
    assert info.value.name == "params" and info.value.value is bad
    assert "Psp3Params, a Psp3 robot, or None" in str(info.value)
    assert type(bad).__name__ in str(info.value)


def test_params_a_robot_and_none_choose_the_robot():
    assert FastDynamics(NONSYM).params is NONSYM
    nonsym = Psp3(NONSYM)
    assert FastDynamics(nonsym).params is nonsym.params
    assert FastDynamics(None).params == Psp3Params() == FastDynamics().params
    tau = FastDynamics(nonsym).inverse(np.full(3, 0.5), np.zeros(3), np.zeros(3))
    seed_tau = FastDynamics(None).inverse(np.full(3, 0.5), np.zeros(3), np.zeros(3))
    assert rel(tau, seed_tau) > 1e-3  # the robot chosen changes the numbers
    assert seed_tau == pytest.approx([8.175] * 3, rel=1e-9)


def test_memory_is_linear_in_the_batch_and_holds_no_python_objects():
    fast = FastDynamics()
    peaks = []
    for n in (20000, 80000):
        traj = aggressive().sample(n)
        a, da, dda = (np.ascontiguousarray(x) for x in (traj.a, traj.da, traj.dda))
        fast.inverse(a[:10], da[:10], dda[:10])
        tracemalloc.start()
        tau = fast.inverse(a, da, dda)
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
        del tau
    # the output (n x 3 doubles) plus a per-sample status word; nothing per sample in Python
    for n, peak in zip((20000, 80000), peaks, strict=True):
        assert peak < 40 * n + 100_000
    assert 3.0 < peaks[1] / peaks[0] < 5.0


def test_simulation_with_the_compiled_dynamics_equals_the_generic_one():
    from psp3_pin.control import ComputedTorque

    robot = Psp3()
    fast = FastDynamics(robot)
    chain = robot.chain()
    motion = aggressive()
    a0, v0, _ = motion.state(0.0)
    start = a0 + np.array([0.003, -0.002, 0.0])
    t_eval = np.linspace(0.0, 0.3, 31)
    runs = []
    for kwargs, inverse in (({}, None), ({"dynamics": fast.forward}, fast.inverse)):
        ctrl = ComputedTorque(chain, motion, 400.0, 40.0, inverse=inverse)
        runs.append(noc.simulate(chain, start, v0, (0.0, 0.3), ctrl, t_eval=t_eval, rtol=1e-11,
                                 atol=1e-13, **kwargs))
    assert np.abs(runs[0].qa - runs[1].qa).max() < 1e-10
    assert np.abs(runs[0].tau_a - runs[1].tau_a).max() < 1e-7
    assert runs[1].max_closure_residual < 1e-12
    with pytest.raises(noc.InvalidChain):
        noc.simulate(chain, start, v0, (0.0, 0.1), ctrl, dynamics=fast.forward,
                     friction=noc.Friction(viscous={"a1": 1.0}))
