"""Forward simulation of closed chains (noc.simulate), checked against exact solutions.

Open loop, the inverse dynamics of a motion fed back into the simulation must reproduce it; a
free fall from rest is an exact rigid translation (the rails are vertical); a gravity-
compensated chain keeps its kinetic energy (I' - 2C is skew); with any forces, the actuator work
integrated inside the ODE equals the change of total energy (plus friction losses). The four-bar
(Newton completion, no closed form) checks the continuation and the assembly modes.
"""

import dataclasses

import fourbar
import numpy as np
import pytest

import noc
from noc.simulate import SimulationError, SimulationResult, simulate
from psp3_pin import WorkspaceError
from psp3_pin.trajectories import aggressive, seed

G = 9.81
# the tolerances of the reproduction tests (the defaults of simulate)
RTOL, ATOL = 1e-10, 1e-12


@pytest.fixture(scope="module")
def chain(robot):
    return robot.chain("spherical")


@pytest.fixture(scope="module")
def fourbar_chain():
    m = fourbar.model()
    return noc.ClosedChain(m, noc.find_closures(m), ["crank"])


def feedforward(chain, motion):
    def forces(t, qa, dqa):
        a, da, dda = motion.state(t)
        return noc.inverse_dynamics(chain, a, da, dda)

    return forces


def zero(n):
    return lambda t, qa, dqa: np.zeros(n)


# ------------------------------------------------------------------ open loop reproduction


@pytest.fixture(scope="module")
def open_loop(chain, robot):
    runs = {}
    for motion in (seed(robot.params), aggressive(robot.params)):
        a0, da0, _ = motion.state(0.0)
        t = np.linspace(0.0, 2.0, 101)
        runs[motion.name] = (motion, simulate(chain, a0, da0, (0.0, 2.0),
                                              feedforward(chain, motion), t_eval=t,
                                              rtol=RTOL, atol=ATOL))
    return runs


@pytest.mark.parametrize("name", ["seed", "aggressive"])
def test_inverse_dynamics_forces_reproduce_the_motion(open_loop, name):
    motion, res = open_loop[name]
    ref = motion.evaluate(res.t)
    # 2 s, started exactly on the reference, at rtol = 1e-10, atol = 1e-12
    assert np.abs(res.qa - ref.a).max() < 1e-7  # [m]; measured ~1e-11
    assert np.abs(res.dqa - ref.da).max() < 1e-7  # [m/s]
    assert np.abs(res.ddqa - ref.dda).max() < 1e-6  # [m/s^2]
    assert np.abs(res.tau_a - noc.inverse_dynamics(res.chain, ref.a, ref.da, ref.dda)).max() \
        < 1e-12
    assert res.max_closure_residual < 1e-10
    assert res.status == 0 and res.nfev > 0


@pytest.mark.parametrize("name", ["seed", "aggressive"])
def test_open_loop_work_equals_the_change_of_energy(open_loop, name):
    _, res = open_loop[name]
    scale = np.ptp(res.total) + np.abs(res.work).max()
    assert scale > 0.1  # the motion does move energy around
    assert np.abs(res.energy_balance).max() < 10 * RTOL * scale


def test_full_state_is_the_completed_and_the_complement_velocity(open_loop, robot):
    motion, res = open_loop["aggressive"]
    q, dq, _ = robot.state(res.qa, res.dqa)
    assert np.abs(res.q - q).max() < 1e-12
    assert np.abs(res.dq - dq).max() < 1e-10
    assert res.q.shape == (101, res.chain.nq) and res.dq.shape == (101, res.chain.nv)
    kin, pot = zip(*(noc.energy(res.chain, qk, vk) for qk, vk in zip(q, dq, strict=True)),
                   strict=True)
    assert res.kinetic == pytest.approx(np.array(kin), rel=1e-9, abs=1e-12)
    assert res.potential == pytest.approx(np.array(pot), rel=1e-12)
    assert res.total == pytest.approx(res.kinetic + res.potential, rel=1e-15)
    assert res.work[0] == 0.0 and np.all(res.dissipated == 0.0)


def test_result_is_frozen(open_loop):
    _, res = open_loop["seed"]
    assert isinstance(res, SimulationResult)
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.nfev = 0


# ------------------------------------------------------------------ energy


def test_free_fall_is_a_rigid_translation_and_conserves_energy(chain):
    # no forces: every body falls with g, the tilted pose translates down unchanged (the rails
    # are vertical, so this motion closes the loops and needs no constraint force)
    a0 = np.array([0.52, 0.47, 0.50])
    t = np.linspace(0.0, 0.1, 11)
    res = simulate(chain, a0, np.zeros(3), (0.0, 0.1), zero(3), t_eval=t)
    fall = 0.5 * G * t**2
    assert fall[-1] == pytest.approx(0.04905)  # ~5 cm in 0.1 s
    assert np.abs(res.qa - (a0 - fall[:, None])).max() < 1e-12
    assert np.abs(res.ddqa + G).max() < 1e-10
    assert np.ptp(res.total) < 1e-12 * abs(res.total[0])
    total_mass = 3 * 0.5 + 1.0
    assert res.kinetic == pytest.approx(0.5 * total_mass * (G * t) ** 2, abs=1e-12)
    assert np.all(res.work == 0.0)


def holding(chain):
    def hold(t, qa, dqa):
        return -noc.joint_space_model(chain, qa, dqa).tau_g

    return hold


def test_gravity_compensation_keeps_the_kinetic_energy(chain):
    # tau_a = -tau_g: I ddqa + C dqa = 0, so d/dt (dqa^T I dqa / 2) = dqa^T (I' - 2C) dqa / 2 = 0
    hold = holding(chain)
    rtol = 1e-10
    res = simulate(chain, np.array([0.5, 0.5, 0.5]), np.array([0.3, -0.2, 0.1]), (0.0, 0.2),
                   hold, rtol=rtol, atol=1e-12)
    assert np.ptp(res.potential) > 0.1  # it moves a lot: the potential changes
    assert np.ptp(res.kinetic) < 10 * rtol * res.kinetic[0]
    # all the work goes into potential energy
    assert np.abs(res.work - (res.potential - res.potential[0])).max() \
        < 10 * rtol * np.ptp(res.potential)


@pytest.mark.parametrize("rtol", [1e-7, 1e-10])
def test_work_of_arbitrary_forces_equals_the_change_of_energy(chain, rtol):
    hold = holding(chain)

    def forces(t, qa, dqa):  # smooth, state dependent, not conservative
        return hold(t, qa, dqa) + np.array([np.sin(7 * t), -0.5 * np.cos(5 * t) + 0.3,
                                            0.5 * np.sin(11 * t)]) - 2.0 * dqa

    res = simulate(chain, np.array([0.5, 0.51, 0.49]), np.zeros(3), (0.0, 0.5), forces,
                   rtol=rtol, atol=rtol * 1e-2)
    scale = np.abs(res.work).max() + np.ptp(res.total)
    assert scale > 0.05
    assert np.abs(res.energy_balance).max() < 10 * rtol * scale


def test_friction_dissipates_and_the_balance_holds(chain):
    friction = noc.Friction(viscous={"a1": 3.0, "a2": 3.0, "a3": 3.0, "b1": 1.0})
    rtol = 1e-10
    res = simulate(chain, np.array([0.5, 0.5, 0.5]), np.array([0.2, -0.1, 0.0]), (0.0, 0.3),
                   holding(chain), friction=friction, rtol=rtol, atol=1e-12)
    assert np.all(np.diff(res.dissipated) >= 0.0) and res.dissipated[-1] > 1e-3
    assert np.abs(res.energy_balance).max() < 10 * rtol * np.ptp(res.total)
    # the balance fails without the dissipation: friction does take energy
    assert np.abs(res.energy_balance + res.dissipated).max() > 1e-3


def test_coulomb_friction_needs_a_coulomb_velocity_and_then_balances(chain, robot):
    """Exact sign(dq) is refused (the integrator stalls at reversals: a planted 1 s of
    computed-torque control did not end in 5 min); with tanh(dq / v_c) the rails reverse
    many times and the work equals the change of energy plus the dissipation."""
    rails = {"a1": 0.8, "a2": 0.8, "a3": 0.8}
    motion = aggressive(robot.params)
    a0, da0, _ = motion.state(0.0)
    with pytest.raises(noc.ShapeError, match="coulomb_velocity > 0"):
        simulate(chain, a0, da0, (0.0, 0.1), feedforward(chain, motion),
                 friction=noc.Friction(coulomb=rails))
    friction = noc.Friction(viscous=dict.fromkeys(rails, 3.0), coulomb=rails,
                            coulomb_velocity=1e-4)
    rtol = 1e-9
    res = simulate(chain, a0, da0, (0.0, 0.6), feedforward(chain, motion), friction=friction,
                   t_eval=np.linspace(0.0, 0.6, 121), rtol=rtol, atol=1e-11)
    assert np.count_nonzero(np.diff(np.sign(res.dqa), axis=0)) >= 3  # reversals crossed
    assert np.all(np.diff(res.dissipated) >= -1e-12) and res.dissipated[-1] > 1e-2
    assert np.abs(res.energy_balance).max() < 100 * rtol * np.ptp(res.total)
    # the dissipation is that of the tanh law: c_v v^2 + c_c v tanh(v / v_c) on each rail,
    # integrated independently (Simpson on the outputs, dense enough to agree to 1e-4)
    from scipy.integrate import simpson

    v = res.dqa
    power = (3.0 * v**2 + 0.8 * v * np.tanh(v / 1e-4)).sum(axis=1)
    assert abs(simpson(power, x=res.t) - res.dissipated[-1]) < 1e-3 * res.dissipated[-1]


def test_the_coulomb_velocity_law_and_its_validation(chain):
    rails = {"a1": 0.8, "a2": 0.5}
    smooth = noc.Friction(viscous={"a1": 2.0}, coulomb=rails, coulomb_velocity=1e-3)
    exact = noc.Friction(viscous={"a1": 2.0}, coulomb=rails)
    dq = np.zeros(chain.nv)
    i1, i2 = (chain.model.joints[chain.model.getJointId(n)].idx_v for n in ("a1", "a2"))
    dq[i1], dq[i2] = 2e-4, -0.05
    tau = smooth.torques(chain, dq)
    assert tau[i1] == pytest.approx(2.0 * 2e-4 + 0.8 * np.tanh(0.2), rel=1e-15)
    assert tau[i2] == pytest.approx(0.5 * np.tanh(-50.0), rel=1e-15)
    assert exact.torques(chain, dq)[i1] == pytest.approx(2.0 * 2e-4 + 0.8, rel=1e-15)
    # forward dynamics applies the law given: the difference is L^T of the difference
    qa, dqa = np.array([0.5, 0.5, 0.5]), np.array([2e-4, -0.05, 0.0])
    tau_a = np.array([8.0, 8.0, 8.0])
    jsm = noc.joint_space_model(chain, qa, dqa)
    d_smooth = noc.forward_dynamics(chain, qa, dqa, tau_a, friction=smooth)
    d_exact = noc.forward_dynamics(chain, qa, dqa, tau_a, friction=exact)
    res = noc.inverse_dynamics_result(chain, qa, dqa, np.zeros(3))
    Lm = noc.L(chain, res.q)
    diff = Lm.T @ (exact.torques(chain, res.dq) - smooth.torques(chain, res.dq))
    assert np.allclose(jsm.I @ (d_smooth - d_exact), diff, rtol=1e-9, atol=1e-12)
    for bad in (-1e-3, np.nan, np.inf, True, "1e-3"):
        with pytest.raises(noc.ShapeError, match="coulomb_velocity"):
            noc.Friction(coulomb=rails, coulomb_velocity=bad)


# ------------------------------------------------------------------ Newton completion


@pytest.mark.parametrize("elbow_up", [True, False])
def test_fourbar_swings_in_its_assembly_mode_and_conserves_energy(fourbar_chain, elbow_up):
    rtol = 1e-10
    res = simulate(fourbar_chain, [0.3], [0.0], (0.0, 2.0), zero(1), rtol=rtol, atol=1e-12,
                   q_guess=fourbar.guess(0.3, elbow_up), t_eval=np.linspace(0, 2, 201))
    assert np.ptp(res.qa) > 2.5  # the crank swings through most of a turn
    assert res.max_closure_residual < 1e-10
    assert np.ptp(res.total) < 10 * rtol * np.ptp(res.kinetic)
    assert np.abs(np.diff(res.q, axis=0)).max() < 0.3  # continuous: no jump between modes
    # every output is in the mode of the guess: Newton from it gives back the same q
    other = fourbar.guess(0.3, not elbow_up)
    q_same = [fourbar_chain.complete(res.qa[k], res.q[k] + 0.01) for k in (0, 100, 200)]
    assert np.abs(np.array(q_same) - res.q[[0, 100, 200]]).max() < 1e-9
    assert abs(res.q[0, 1] - fourbar_chain.complete([0.3], other)[1]) > 0.3


# ------------------------------------------------------------------ errors


def test_bad_states_raise_shape_errors(chain):
    f = zero(3)
    with pytest.raises(noc.ShapeError, match="qa0"):
        simulate(chain, [0.5, np.nan, 0.5], np.zeros(3), (0, 1), f)
    with pytest.raises(noc.ShapeError, match="dqa0"):
        simulate(chain, np.full(3, 0.5), np.zeros(2), (0, 1), f)
    with pytest.raises(noc.ShapeError, match="dqa0"):
        simulate(chain, np.full(3, 0.5), [0.0, np.inf, 0.0], (0, 1), f)
    with pytest.raises(noc.ShapeError, match="q_guess"):
        simulate(chain, np.full(3, 0.5), np.zeros(3), (0, 1), f, q_guess=np.zeros(2))


@pytest.mark.parametrize("span", [(1.0, 0.0), (0.0, 0.0), (0.0, np.nan), (0.0, 1.0, 2.0), 1.0])
def test_bad_t_span_raises(chain, span):
    with pytest.raises(noc.ShapeError, match="t_span"):
        simulate(chain, np.full(3, 0.5), np.zeros(3), span, zero(3))


def test_bad_options_raise(chain):
    a, v = np.full(3, 0.5), np.zeros(3)
    with pytest.raises(noc.ShapeError, match="t_eval"):
        simulate(chain, a, v, (0, 1), zero(3), t_eval=[0.0, 2.0])
    with pytest.raises(noc.ShapeError, match="t_eval"):
        simulate(chain, a, v, (0, 1), zero(3), t_eval=[0.5, 0.2])
    with pytest.raises(noc.ShapeError, match="rtol"):
        simulate(chain, a, v, (0, 1), zero(3), rtol=0.0)
    with pytest.raises(noc.ShapeError, match="forces"):
        simulate(chain, a, v, (0, 1), np.zeros(3))
    with pytest.raises(noc.InvalidChain, match="DOP853"):
        simulate(chain, a, v, (0, 1), zero(3), method="Euler")


@pytest.mark.parametrize("bad", [np.zeros(2), np.zeros((3, 1)), [0.0, np.nan, 0.0], "abc"])
def test_forces_of_the_wrong_shape_or_nan_raise_naming_the_time(chain, bad):
    def forces(t, qa, dqa):
        return np.full(3, 8.175) if t < 0.05 else bad

    with pytest.raises(noc.ShapeError, match=r"forces\(t = 0\.\d+ s\)") as info:
        simulate(chain, np.full(3, 0.5), np.zeros(3), (0.0, 0.2), forces)
    t = float(str(info.value).split("t = ")[1].split(" s")[0])
    assert 0.05 <= t <= 0.2


def test_a_start_outside_the_workspace_is_reported_at_t0(chain):
    with pytest.raises(SimulationError, match="t = 0.5 s") as info:
        simulate(chain, np.array([0.5, 0.5, 0.95]), np.zeros(3), (0.5, 1.0), zero(3))
    assert info.value.t == 0.5
    assert isinstance(info.value.cause, WorkspaceError)
    assert isinstance(info.value, noc.NocError)


def test_leaving_the_workspace_is_reported_at_the_time_it_happens(chain):
    # a free fall from the home height 0.5 m reaches the lower limit a = 0.2 m at
    # t = sqrt(2 * 0.3 / g); the failing stage is located by the shrinking steps
    with pytest.raises(SimulationError, match="left the workspace") as info:
        simulate(chain, np.full(3, 0.5), np.zeros(3), (0.0, 0.4), zero(3))
    err = info.value
    assert err.t == pytest.approx(np.sqrt(0.6 / G), abs=1e-9)
    assert err.t_reached <= err.t
    assert isinstance(err.cause, WorkspaceError)
    assert f"{err.t:.9g}" in str(err)


def test_noc_errors_of_the_forces_callable_carry_the_time(chain, robot):
    # a reference that leaves the workspace: the callable raises, the simulation names t
    motion = seed(robot.params)

    def forces(t, qa, dqa):
        a, da, dda = motion.state(t)
        return noc.inverse_dynamics(chain, a + (0.0 if t < 0.1 else 1.0), da, dda)

    with pytest.raises(SimulationError, match="forces callable failed at t = 0.1") as info:
        simulate(chain, *motion.state(0.0)[:2], (0.0, 0.3), forces)
    assert isinstance(info.value.cause, WorkspaceError)


def test_progress_is_reported_up_to_the_end(chain):
    seen = []
    simulate(chain, np.full(3, 0.5), np.zeros(3), (0.0, 0.05), zero(3), progress=seen.append)
    assert seen[-1] == 0.05
    assert np.all(np.diff(seen) >= 0.0) and 1 <= len(seen) <= 1002


def test_forces_receive_copies(chain):
    def forces(t, qa, dqa):
        qa[:] = 0.0  # must not change the integrator's state
        dqa[:] = 0.0
        return np.zeros(3)

    res = simulate(chain, np.full(3, 0.5), np.zeros(3), (0.0, 0.05), forces)
    assert res.qa[-1] == pytest.approx(0.5 - 0.5 * G * 0.05**2, abs=1e-12)


def test_both_cuts_give_the_same_motion(robot):
    # 9 coordinates with point closures against 15 with welds: the same mechanism
    motion = aggressive(robot.params)
    a0, da0, _ = motion.state(0.0)
    t = np.linspace(0.0, 0.2, 5)
    runs = []
    for cut in ("spherical", "platform"):
        chain = robot.chain(cut)
        runs.append(simulate(chain, a0 + [2e-3, 0.0, -1e-3], da0, (0.0, 0.2),
                             feedforward(chain, motion), t_eval=t, rtol=1e-10, atol=1e-12))
    assert np.abs(runs[0].qa - runs[1].qa).max() < 1e-10
    assert runs[0].total == pytest.approx(runs[1].total, rel=1e-10)
    assert runs[1].max_closure_residual < 1e-10
