"""Computed-torque control of the 3-PSP (psp3_pin.control) and the ``psp3 simulate`` command.

With a perfect model the closed loop is exactly e'' + kd e' + kp e = 0, so a perturbed start
decays as the critically damped e0 (1 + w t) exp(-w t), w = sqrt(kp), and the simulation must
follow that formula. With an unmodelled payload the error stays bounded near the static sag
dm g / (3 kp m_leg) of a PD loop.
"""

import numpy as np
import pytest

import noc
from noc.simulate import simulate
from psp3_pin import InvalidParameter
from psp3_pin._io import write_csv
from psp3_pin.cli import main
from psp3_pin.control import ComputedTorque, Feedforward, InterpolatedMotion, with_payload
from psp3_pin.trajectories import aggressive, seed

G = 9.81
KP, KD = 400.0, 40.0  # critically damped: kd = 2 sqrt(kp), w = 20 rad/s


@pytest.fixture(scope="module")
def chain(robot):
    return robot.chain("spherical")


# ------------------------------------------------------------------ the control law


def test_control_law_is_the_inverse_dynamics_of_the_commanded_acceleration(chain, robot):
    motion = aggressive(robot.params)
    ct = ComputedTorque(chain, motion, KP, KD)
    qa, dqa = np.array([0.49, 0.52, 0.5]), np.array([0.1, -0.2, 0.05])
    t = 0.37
    a, da, dda = motion.state(t)
    v = dda + KD * (da - dqa) + KP * (a - qa)
    assert ct.command(t, qa, dqa) == pytest.approx(v, rel=1e-15)
    assert ct(t, qa, dqa) == pytest.approx(noc.inverse_dynamics(chain, qa, dqa, v), rel=1e-11)
    # on the reference, the PD part vanishes: the pure feedforward
    assert ct(t, a, da) == pytest.approx(Feedforward(chain, motion)(t, qa, dqa), rel=1e-11)


def test_gains_may_be_per_joint_and_are_validated(chain, robot):
    motion = seed(robot.params)
    ct = ComputedTorque(chain, motion, [100.0, 200.0, 300.0], 20.0)
    assert ct.kp.tolist() == [100.0, 200.0, 300.0] and ct.kd.tolist() == [20.0] * 3
    for bad in (-1.0, np.nan, [1.0, 2.0], "fast"):
        with pytest.raises(InvalidParameter):
            ComputedTorque(chain, motion, bad, 1.0)
    with pytest.raises(InvalidParameter, match="Motion"):
        ComputedTorque(chain, motion.sample(11), KP, KD)
    with pytest.raises(InvalidParameter, match="model_chain"):
        ComputedTorque(chain, motion, KP, KD, model_chain="robot")


def test_with_payload_adds_a_point_mass_at_the_platform_centre(robot):
    heavy = with_payload(robot, 0.2)
    assert heavy.params.platform_mass == pytest.approx(1.2)
    assert heavy.params.platform_inertia == robot.params.platform_inertia
    assert with_payload(robot, 0.0) is robot
    # static force at home: (m_s + m_p / 3) g per leg
    tau = noc.inverse_dynamics(heavy.chain(), np.full(3, 0.5), np.zeros(3), np.zeros(3))
    assert tau == pytest.approx(np.full(3, (0.5 + 1.2 / 3) * G), rel=1e-12)
    with pytest.raises(InvalidParameter, match="payload"):
        with_payload(robot, -1.0)
    with pytest.raises(InvalidParameter, match="payload"):
        with_payload(robot, float("nan"))


# ------------------------------------------------------------------ closed loop


def test_perturbed_start_converges_as_the_critically_damped_error(chain, robot):
    motion = aggressive(robot.params)
    a0, da0, _ = motion.state(0.0)
    e0 = 5e-3  # [m] on a1
    t = np.linspace(0.0, 2.0, 101)
    res = simulate(chain, a0 + [e0, 0.0, 0.0], da0, (0.0, 2.0),
                   ComputedTorque(chain, motion, KP, KD), t_eval=t, rtol=1e-9, atol=1e-11)
    error = res.qa - motion.evaluate(t).a
    w = np.sqrt(KP)
    exact = e0 * (1.0 + w * t) * np.exp(-w * t)
    assert np.abs(error[:, 0] - exact).max() < 1e-9  # measured 3e-11 at rtol 1e-9
    assert np.abs(error[:, 1:]).max() < 1e-9  # the loops are decoupled by the model
    late = t >= 1.0
    assert np.abs(error[late]).max() < 1e-6  # below a micrometre within 1 s (2.2e-10 m)
    assert np.abs(error[-1]).max() < 1e-9
    assert res.max_closure_residual < 1e-10
    assert np.abs(res.energy_balance).max() < 1e-8 * (np.abs(res.work).max() + 1.0)


@pytest.mark.parametrize("name", ["seed", "aggressive"])
def test_unmodelled_payload_keeps_the_error_bounded(chain, robot, name):
    # the plant carries 0.2 kg (20 % of the platform) that the controller does not know of
    motion = seed(robot.params) if name == "seed" else aggressive(robot.params)
    plant = with_payload(robot, 0.2).chain()
    a0, da0, _ = motion.state(0.0)
    t = np.linspace(0.0, 2.0, 201)
    res = simulate(plant, a0, da0, (0.0, 2.0), ComputedTorque(plant, motion, KP, KD,
                                                              model_chain=chain),
                   t_eval=t, rtol=1e-7, atol=1e-9)
    error = np.abs(res.qa - motion.evaluate(t).a)
    # a PD loop sags by the missing weight over the stiffness: dm g / (3 kp m_leg) per leg
    sag = 0.2 * G / 3 / (KP * (0.5 + 1.0 / 3.0))  # 1.96 mm
    assert error.max() < 4e-3  # measured: 2.0 mm (seed), 3.6 mm (aggressive)
    assert error.max() > 0.5 * sag  # the model error is visible: the test bites
    first, second = error[t < 1.0].max(), error[t >= 1.0].max()
    assert second < 1.2 * first + 1e-4  # bounded: it does not grow
    if name == "seed":  # nearly static: the steady sag
        assert error[t >= 0.5].mean() == pytest.approx(sag, rel=0.05)


def test_open_loop_with_a_wrong_model_drifts(chain, robot):
    motion = seed(robot.params)
    plant = with_payload(robot, 0.2).chain()
    a0, da0, _ = motion.state(0.0)
    res = simulate(plant, a0, da0, (0.0, 0.3), Feedforward(chain, motion), rtol=1e-8,
                   atol=1e-10)
    drop = motion.state(0.3)[0] - res.qa[-1]
    # nothing holds the missing weight: the plant sinks with about dm g / m_total
    assert np.all(drop > 0.5 * 0.5 * (0.2 * G / 2.7) * 0.3**2)


# ------------------------------------------------------------------ interpolated motion


def test_interpolated_motion_passes_through_the_samples(robot):
    law = aggressive(robot.params)
    samples = law.sample(201)
    motion = InterpolatedMotion(samples)
    back = motion.evaluate(samples.t)
    assert np.abs(back.a - samples.a).max() < 1e-14
    assert np.abs(back.da - samples.da).max() < 1e-12
    assert np.abs(back.dda - samples.dda).max() < 1e-10
    mid = 0.5 * (samples.t[:-1] + samples.t[1:])
    exact = law.evaluate(mid)
    assert np.abs(motion.evaluate(mid).a - exact.a).max() < 1e-9  # quintic Hermite
    a, da, dda = motion.state(0.123)
    assert a.shape == da.shape == dda.shape == (3,)
    assert motion.duration == pytest.approx(2.0) and motion.start == 0.0
    with pytest.raises(InvalidParameter, match="defined on"):
        motion.evaluate(2.5)
    with pytest.raises(noc.ShapeError):
        motion.evaluate([0.2, 0.1])


# ------------------------------------------------------------------ the command line


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


FAST = ("--rtol", "1e-8", "--atol", "1e-10", "--quiet")


def test_cli_simulate_writes_csv_and_plot(tmp_path, capsys):
    csv_path, png = tmp_path / "sim.csv", tmp_path / "sim.png"
    code, out, err = run(capsys, "simulate", "-t", "aggressive", "--perturb", "0.005",
                         "--duration", "0.5", "--samples", "51", "-o", str(csv_path),
                         "--plot", str(png), *FAST)
    assert code == 0, err
    assert err == ""
    assert "tracking error" in out and "wrote" in out
    header = csv_path.read_text().splitlines()[0].split(",")
    assert header == ["t", "a1", "a2", "a3", "da1", "da2", "da3", "a_ref1", "a_ref2", "a_ref3",
                      "tau1", "tau2", "tau3", "energy", "work"]
    data = np.loadtxt(csv_path, delimiter=",", skiprows=1)
    assert data.shape == (51, 15)
    assert data[-1, 0] == pytest.approx(0.5)
    error = data[:, 1:4] - data[:, 7:10]
    assert error[0, 0] == pytest.approx(0.005)
    w = np.sqrt(KP)
    assert error[-1, 0] == pytest.approx(0.005 * (1 + w * 0.5) * np.exp(-w * 0.5), abs=1e-10)
    assert png.stat().st_size > 1000


def test_cli_open_loop_from_a_csv_trajectory(tmp_path, capsys, robot):
    traj = seed(robot.params).sample(201)
    src = tmp_path / "motion.csv"
    write_csv(src, traj.as_columns())
    out_csv = tmp_path / "sim.csv"
    code, out, err = run(capsys, "simulate", "-t", str(src), "--controller", "open-loop",
                         "--duration", "1.0", "--samples", "11", "-o", str(out_csv), *FAST)
    assert code == 0, err
    data = np.loadtxt(out_csv, delimiter=",", skiprows=1)
    # feedforward from the interpolated reference reproduces it (the interpolation is exact
    # to ~1e-9 m between samples 10 ms apart)
    assert np.abs(data[:, 1:4] - data[:, 7:10]).max() < 1e-6
    code, _, err = run(capsys, "simulate", "-t", str(src), "--duration", "3", "-o",
                       str(tmp_path / "x.csv"), *FAST)
    assert code == 2 and "longer than the trajectory" in err


def test_cli_refuses_to_overwrite_and_bad_options(tmp_path, capsys):
    target = tmp_path / "sim.csv"
    target.write_text("keep me")
    cases = [
        (["-o", str(target)], "--force"),
        (["--controller", "open-loop", "--kp", "10", "-o", str(tmp_path / "a.csv")], "--kp"),
        (["--perturb", "0.1", "0.2", "-o", str(tmp_path / "b.csv")], "--perturb"),
        (["--duration", "-1", "-o", str(tmp_path / "c.csv")], "--duration"),
        (["--payload-mass", "-2", "-o", str(tmp_path / "d.csv")], "payload"),
        (["-t", "nosuch.csv", "-o", str(tmp_path / "e.csv")], "nosuch.csv"),
    ]
    for extra, needle in cases:
        argv = ["simulate", *(["-t", "seed"] if "-t" not in extra else []), *extra,
                "--duration", "0.1", *FAST]
        if "--duration" in extra:
            argv = ["simulate", "-t", "seed", *extra, *FAST]
        code, _, err = run(capsys, *argv)
        assert code == 2, (extra, err)
        assert len(err.strip().splitlines()) == 1 and needle in err, (extra, err)
        assert err.startswith("psp3 simulate: error:")
    assert target.read_text() == "keep me"


def test_cli_start_outside_the_workspace_names_the_time(tmp_path, capsys):
    code, _, err = run(capsys, "simulate", "-t", "seed", "--perturb", "0.5", "--duration", "0.1",
                       "-o", str(tmp_path / "sim.csv"), *FAST)
    assert code == 2
    assert "t = 0 s" in err and "workspace" in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "sim.csv").exists()


def test_cli_help_lists_simulate(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    assert "simulate" in capsys.readouterr().out
