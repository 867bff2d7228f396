"""The checks of an inverse-dynamics run: each passes on the true forces and fails on a
planted fault (a perturbed force, a missing term, a wrong energy), with its verdict."""

import numpy as np
import pytest
from common import NONSYM

import noc
import psp3_pin.report as report
from psp3_pin import Psp3
from psp3_pin.cli import main
from psp3_pin.energy import energy
from psp3_pin.fast import FastDynamics
from psp3_pin.trajectories import aggressive, seed

NAMES = ("constraint_dynamics", "cut_agreement", "noc_form", "power_rate", "power_balance")


def verdicts(run):
    return {c.name: c.verdict for c in run.checks.items()}


@pytest.fixture(scope="module")
def traj():
    return aggressive().sample(801)


@pytest.mark.parametrize("method", ["compiled", "rnea", "noc"])
def test_true_forces_pass_every_check(robot, traj, method):
    run = report.run_inverse_dynamics(robot, traj, method=method, max_checked=21)
    assert verdicts(run) == dict.fromkeys(NAMES, "PASS")
    assert run.checks.passed and not run.checks.failed()
    ref = noc.inverse_dynamics(robot.chain("platform"), traj.a, traj.da, traj.dda)
    assert np.abs(run.tau - ref).max() <= 1e-12 * np.abs(ref).max()


@pytest.mark.parametrize("cut", ["spherical", "platform", "floating"])
def test_a_perturbed_force_fails_every_check(robot, traj, cut, monkeypatch):
    true = FastDynamics.inverse

    def perturbed(self, a, da, dda):
        return true(self, a, da, dda) * (1.0 + 1e-4)  # a 0.01 % error on every force

    monkeypatch.setattr(FastDynamics, "inverse", perturbed)
    run = report.run_inverse_dynamics(robot, traj, cut=cut, max_checked=21)
    assert verdicts(run) == dict.fromkeys(NAMES, "FAIL")
    for c in run.checks.items():
        assert c.residual > 10 * c.threshold, c
    # the exact checks see a 1 ppm error too; the quadrature of the work cannot at this
    # sampling, and says so by its threshold rather than by a false FAIL
    monkeypatch.setattr(FastDynamics, "inverse",
                        lambda self, a, da, dda: true(self, a, da, dda) * (1.0 + 1e-6))
    run = report.run_inverse_dynamics(robot, traj, cut=cut, max_checked=21)
    assert verdicts(run) == dict.fromkeys(NAMES[:4], "FAIL") | {"power_balance": "PASS"}


def test_a_missing_velocity_term_fails_every_check(robot, traj, monkeypatch):
    true = FastDynamics.inverse
    monkeypatch.setattr(FastDynamics, "inverse",
                        lambda self, a, da, dda: true(self, a, np.zeros_like(da), dda))
    run = report.run_inverse_dynamics(robot, traj, max_checked=21)
    assert verdicts(run) == dict.fromkeys(NAMES, "FAIL")


def test_a_wrong_energy_fails_the_power_balance_alone(robot, traj, monkeypatch):
    def no_rotation(params, a, da):  # the platform's rotational energy forgotten
        return energy(params.replace(platform_inertia=((0, 0, 0), (0, 0, 0), (0, 0, 0))),
                      a, da)

    monkeypatch.setattr(report, "closed_form_energy", no_rotation)
    run = report.run_inverse_dynamics(robot, traj, max_checked=21)
    assert verdicts(run) == dict.fromkeys(NAMES[:4], "PASS") | {"power_balance": "FAIL"}


def test_a_wrong_energy_rate_fails_the_power_rate_alone(robot, traj, monkeypatch):
    true = report.energy_rate

    def no_gravity_work(params, a, da, dda):
        return true(params.replace(gravity=(0.0, 0.0, -9.80)), a, da, dda)

    monkeypatch.setattr(report, "energy_rate", no_gravity_work)
    run = report.run_inverse_dynamics(robot, traj, max_checked=21)
    assert verdicts(run) == dict.fromkeys(NAMES, "PASS") | {"power_rate": "FAIL"}


def test_a_wrong_other_cut_fails_the_cut_agreement_alone(robot, traj, monkeypatch):
    heavy = Psp3(robot.params.replace(slider_mass=robot.params.slider_mass * (1 + 1e-6)))
    chain = robot.chain

    def other(cut="spherical"):
        return heavy.chain(cut) if cut == "platform" else chain(cut)

    monkeypatch.setattr(robot, "chain", other)
    run = report.run_inverse_dynamics(robot, traj, cut="spherical", max_checked=21)
    assert verdicts(run)["cut_agreement"] == "FAIL"
    assert verdicts(run)["constraint_dynamics"] == "PASS"


def test_power_threshold_follows_the_sampling(robot):
    thresholds = []
    for n in (201, 401, 801, 1601):
        run = report.run_inverse_dynamics(robot, aggressive().sample(n), max_checked=5)
        c = run.checks.items()[4]
        assert c.verdict == "PASS" and c.residual <= c.threshold
        thresholds.append(c.threshold)
    # Simpson's rule: the estimate falls like h^4 until it meets the floor
    assert thresholds[0] / thresholds[1] > 8 and thresholds[1] / thresholds[2] > 8


def test_the_command_exits_1_when_a_check_fails(tmp_path, capsys, monkeypatch):
    true = FastDynamics.inverse
    monkeypatch.setattr(FastDynamics, "inverse",
                        lambda self, a, da, dda: true(self, a, da, dda) + 1e-4)
    out = tmp_path / "f.csv"
    assert main(["inverse-dynamics", "-t", "aggressive", "--samples", "2001", "-o", str(out),
                 "--quiet"]) == 1
    captured = capsys.readouterr()
    assert captured.out.count("FAIL") == 5
    assert "5 check(s) FAILED" in captured.err and "Traceback" not in captured.err
    assert out.exists()  # the forces are written, with the verdict beside them
    assert main(["inverse-dynamics", "-t", "aggressive", "--samples", "201", "-o",
                 str(tmp_path / "g.csv"), "--quiet", "--no-check"]) == 0
    assert "checks: not run (--no-check)" in capsys.readouterr().out


@pytest.mark.parametrize("params", [None, NONSYM], ids=["seed", "nonsym"])
def test_closed_form_energy_equals_pinocchio_on_every_cut(params):
    robot = Psp3(params)
    for traj in (aggressive(robot.params).sample(31), seed(robot.params).sample(7)):
        kin, pot = energy(robot.params, traj.a, traj.da, chunk=4)
        for cut in ("spherical", "platform", "floating"):
            chain = robot.chain(cut)
            for k in range(len(traj.t)):
                q = robot.configuration(traj.a[k], cut)
                dq = robot.velocity(traj.a[k], traj.da[k], cut)
                k_pin, p_pin = noc.energy(chain, q, dq)
                assert kin[k] == pytest.approx(k_pin, rel=1e-12, abs=1e-14)
                assert pot[k] == pytest.approx(p_pin, rel=1e-12, abs=1e-14)


def test_checks_use_the_given_forces_in_constraint_dynamics(robot, traj):
    chain = robot.chain("platform")
    a, da, dda = traj.a[::40], traj.da[::40], traj.dda[::40]
    tau = FastDynamics(robot.params).inverse(a, da, dda)
    good = noc.check_constraint_dynamics(chain, a, da, dda, tau_a=tau)
    assert good.acceleration_error.max() < 1e-12 and good.force_error.max() < 1e-12
    bad = noc.check_constraint_dynamics(chain, a, da, dda, tau_a=tau + [1e-3, 0.0, 0.0])
    assert bad.acceleration_error.min() > 1e-5
    with pytest.raises(noc.ShapeError):
        noc.check_constraint_dynamics(chain, a, da, dda, tau_a=tau[:3])


def test_simulate_checks_pass_and_fail_on_wrong_dynamics(tmp_path, capsys, monkeypatch):
    argv = ["simulate", "-t", "aggressive", "--duration", "0.5", "--samples", "51", "--quiet"]
    assert main([*argv, "-o", str(tmp_path / "a.csv")]) == 0
    out = capsys.readouterr().out
    assert out.count("PASS") == 2 and "change of energy" in out
    true = FastDynamics.forward
    monkeypatch.setattr(FastDynamics, "forward",  # a 0.1 % error in the accelerations
                        lambda self, a, da, tau: true(self, a, da, tau) * (1.0 + 1e-3))
    assert main([*argv, "-o", str(tmp_path / "b.csv")]) == 1
    captured = capsys.readouterr()
    assert "work - dissipation = change of energy" in captured.err and "FAILED" in captured.err
    assert main([*argv, "-o", str(tmp_path / "c.csv"), "--no-check"]) == 0
