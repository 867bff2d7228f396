"""The campaign's runs, without a cluster: the payload in the true robot's model, the
closed loop against a perfect model, a planted model error, the disturbance, failures."""

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest

from psp3_pin import Psp3Params
from psp3_pin import kinematics as kin
from psp3_pin.errors import InvalidParameter
from psp3_pin.fast import FastDynamics
from psp3_pin.sweep.campaign import (
    CampaignTask,
    Disturbance,
    draw_runs,
    plant_chain,
    simulate_run,
)
from psp3_pin.sweep.campaign_config import CampaignConfig, Distribution
from psp3_pin.trajectories import named


def test_the_payload_is_a_point_mass_at_its_offset_in_the_platform_frame():
    params = Psp3Params()
    offset = np.array([0.03, -0.02, 0.01])
    chain = plant_chain(params, 0.25, offset)
    a = np.array([0.52, 0.47, 0.50])
    q = chain.complete(a)
    data = chain.model.createData()
    com = pin.centerOfMass(chain.model, data, q)
    total = pin.computeTotalMass(chain.model)
    # independently: the closed-form pose places the sliders, the platform and the payload
    pose = kin.direct_kinematics(params, a)
    sliders = params.rail_points + a[:, None] * np.array([0.0, 0.0, 1.0])
    payload = pose.position + pose.rotation @ offset
    masses = 3 * params.slider_mass + params.platform_mass + 0.25
    want = (params.slider_mass * sliders.sum(axis=0) + params.platform_mass * pose.position
            + 0.25 * payload) / masses
    assert total == pytest.approx(masses, rel=1e-14)
    assert np.abs(com - want).max() < 1e-12
    bare = plant_chain(params, 0.0, offset).model
    assert pin.computeTotalMass(bare) == pytest.approx(masses - 0.25, rel=1e-14)
    with pytest.raises(InvalidParameter, match="mass must be >= 0 kg"):
        plant_chain(params, -0.1, offset)


def tiny(**changes):
    base = CampaignConfig(runs=1, duration=0.1, outputs=11, rtol=1e-9, atol=1e-11)
    return dataclasses.replace(base, **changes)


def one_run(cfg):
    task = CampaignTask(cfg, draw_runs(cfg))
    return simulate_run(task, 0, FastDynamics(), named(cfg.trajectory))


def test_a_perfect_model_tracks_exactly_and_a_wrong_one_does_not():
    perfect = one_run(tiny())
    assert perfect["status"] == "ok"
    assert perfect["peak_tracking_error"] < 1e-8  # e'' + kd e' + kp e = 0 from e = 0
    assert perfect["energy_residual"] < 1e-7
    # the peak force is the compiled inverse dynamics of the reference (the loop is exact)
    ref = named("aggressive").evaluate(np.linspace(0.0, 0.1, 11))
    tau = FastDynamics().inverse(ref.a, ref.da, ref.dda)
    assert perfect["peak_force"] == pytest.approx(np.abs(tau).max(), rel=1e-6)
    # planted faults: an unmodelled payload, friction or a start error must show
    heavy = one_run(tiny(true=(("payload_mass", Distribution("fixed", 0.3, 0.3)),)))
    assert heavy["peak_tracking_error"] > 1e-5
    rough = one_run(tiny(true=(("coulomb", Distribution("fixed", 1.0, 1.0)),)))
    assert rough["peak_tracking_error"] > 1e-6 and rough["energy_residual"] < 1e-6
    # the Coulomb friction is the tanh of the config's velocity: a wider one differs
    wide = one_run(dataclasses.replace(tiny(true=(("coulomb", Distribution("fixed", 1.0, 1.0)),
                                                  )), coulomb_velocity=0.05))
    assert abs(wide["peak_tracking_error"] - rough["peak_tracking_error"]) > 1e-9
    start = one_run(tiny(initial=Distribution("fixed", 0.002, 0.002)))
    assert start["peak_tracking_error"] == pytest.approx(0.002 * math.sqrt(3), rel=1e-6)


def test_failed_runs_are_rows_with_the_reason():
    light = one_run(tiny(true=(("slider_mass", Distribution("fixed", -0.2, -0.2)),)))
    assert light["status"].startswith("invalid parameters: invalid parameter slider_mass")
    assert math.isnan(light["peak_force"])
    off = one_run(tiny(initial=Distribution("fixed", 0.5, 0.5)))
    assert off["status"].startswith(("unreachable pose", "failed")) and \
        math.isnan(off["peak_tracking_error"])


def test_the_disturbance_has_its_rms_and_is_reproducible():
    d = Disturbance.draw(7, rms=0.3, bandwidth=20.0)
    t = np.linspace(0.0, 500.0, 400001)
    values = np.array([d(s) for s in t[::40]])
    rms = np.sqrt(np.mean(values**2, axis=0))
    assert np.all(np.abs(rms - 0.3) < 0.03)
    assert np.array_equal(Disturbance.draw(7, 0.3, 20.0)(1.234), d(1.234))
    assert np.all(d.freq > 0) and np.all(d.freq <= 20.0)


def test_the_plant_dynamics_with_a_payload_against_independent_routes():
    import noc

    params = Psp3Params()
    traj = named("aggressive").sample(9)
    # a payload at P is a heavier platform: the compiled dynamics of that robot
    at_p = plant_chain(params, 0.2, np.zeros(3))
    heavier = FastDynamics(params.replace(platform_mass=params.platform_mass + 0.2))
    tau = noc.inverse_dynamics(at_p, traj.a, traj.da, traj.dda)
    want = heavier.inverse(traj.a, traj.da, traj.dda)
    assert np.abs(tau - want).max() < 1e-9 * np.abs(want).max()
    # off P, at rest: the actuators carry the whole weight, and an offset toward leg 1
    # loads leg 1 more than the centred payload does
    home = np.array(params.home_a)
    zero = np.zeros(3)
    off = plant_chain(params, 0.2, np.array([0.05, 0.0, 0.0]))
    static = noc.inverse_dynamics(off, home, zero, zero)
    weight = (3 * params.slider_mass + params.platform_mass + 0.2) * 9.81
    assert abs(static.sum() - weight) < 1e-12 * weight
    centred = noc.inverse_dynamics(at_p, home, zero, zero)
    assert static[0] > centred[0] + 1e-3
