"""Tests of the closed-form kinematics of the 3-PSP (psp3_pin.kinematics)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from psp3_pin.errors import ShapeError, SingularConfiguration, WorkspaceError
from psp3_pin.kinematics import (
    Pose,
    angles_from_rotation,
    angular_velocity_matrix,
    check_limits,
    closure_residual,
    direct_kinematics,
    inverse_kinematics,
    inverse_kinematics_position,
    rates_from_actuated,
    rates_from_task,
    rotation,
)
from psp3_pin.model.params import Psp3Params

SEED = Psp3Params()
SKEW = Psp3Params(rail_radii=(0.17, 0.19, 0.2), rail_angles=(0.0, 2.0, 4.3),
                  arm_angles=(0.0, 2.2, 4.2))
PARAMS = [pytest.param(SEED, id="seed"), pytest.param(SKEW, id="non-symmetric")]
DEG = math.pi / 180.0


def random_task(rng: np.random.Generator, n: int, tilt: float = 20.0 * DEG
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    z = 0.5 + rng.uniform(-0.05, 0.05, n)
    return z, rng.uniform(-tilt, tilt, n), rng.uniform(-tilt, tilt, n)


def independent_closure(params: Psp3Params, pose: Pose) -> np.ndarray:
    """|P + b_i R e_i - (V_i + a_i z)| recomputed here from the definitions (N, 3)."""
    p = np.atleast_2d(pose.position)
    r = pose.rotation.reshape(-1, 3, 3)
    b = np.atleast_2d(pose.b)
    a = np.atleast_2d(pose.a)
    out = np.zeros_like(b)
    for k in range(p.shape[0]):
        for i in range(3):
            s = params.rail_points[i] + a[k, i] * np.array([0.0, 0.0, 1.0])
            out[k, i] = np.linalg.norm(p[k] + b[k, i] * r[k] @ params.arm_directions[i] - s)
    return out


def pose_fields(pose: Pose) -> dict[str, np.ndarray]:
    return {f.name: getattr(pose, f.name) for f in dataclasses.fields(pose)}


# ------------------------------------------------------------------------------- poses


def test_home_pose_is_level_and_centred() -> None:
    pose = direct_kinematics(SEED, [0.5, 0.5, 0.5])
    np.testing.assert_allclose(pose.position, [0.0, 0.0, 0.5], atol=1e-12)
    np.testing.assert_allclose(pose.b, [0.18, 0.18, 0.18], atol=1e-12)
    np.testing.assert_allclose(pose.rotation, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(pose.angles, 0.0, atol=1e-12)
    np.testing.assert_allclose(pose.spheres[:, 2], 0.5, atol=1e-15)
    assert pose.a.shape == (3,) and pose.rotation.shape == (3, 3)
    assert pose.spheres.shape == (3, 3) and not pose.batched
    assert float(pose.z) == pytest.approx(0.5, abs=1e-12)
    np.testing.assert_allclose(pose.tilt, 0.0, atol=1e-12)
    np.testing.assert_allclose(pose.parasitic, 0.0, atol=1e-12)
    back = inverse_kinematics(SEED, 0.5, 0.0, 0.0)
    np.testing.assert_allclose(back.a, 0.5, atol=1e-12)


@pytest.mark.parametrize("params", PARAMS)
def test_closure_at_random_workspace_points(params: Psp3Params) -> None:
    rng = np.random.default_rng(1)
    pose = inverse_kinematics(params, *random_task(rng, 200))
    assert independent_closure(params, pose).max() < 1e-12
    np.testing.assert_allclose(closure_residual(params, pose), 0.0, atol=1e-12)
    np.testing.assert_allclose(pose.b, np.linalg.norm(pose.spheres - pose.position[:, None],
                                                      axis=2), atol=1e-12)
    rots = pose.rotation
    np.testing.assert_allclose(rots @ np.swapaxes(rots, 1, 2), np.broadcast_to(np.eye(3), (200, 3,
                               3)), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(rots), 1.0, atol=1e-12)
    a = pose.a + rng.uniform(-0.02, 0.02, (200, 3))
    dk = direct_kinematics(params, a)
    assert independent_closure(params, dk).max() < 1e-12
    np.testing.assert_allclose(dk.a, a, atol=0.0)


@pytest.mark.parametrize("params", PARAMS)
def test_round_trips(params: Psp3Params) -> None:
    rng = np.random.default_rng(2)
    z, theta, phi = random_task(rng, 300)
    ik = inverse_kinematics(params, z, theta, phi)
    dk = direct_kinematics(params, ik.a)
    for name, value in pose_fields(ik).items():
        np.testing.assert_allclose(getattr(dk, name), value, atol=1e-12, err_msg=name)
    np.testing.assert_allclose(dk.tilt, np.stack([theta, phi], axis=1), atol=1e-12)
    np.testing.assert_allclose(dk.z, z, atol=1e-12)
    ik2 = inverse_kinematics(params, dk.z, dk.angles[:, 0], dk.angles[:, 1])
    np.testing.assert_allclose(ik2.a, dk.a, atol=1e-12)
    np.testing.assert_allclose(ik2.angles, dk.angles, atol=1e-12)


def test_rotation_helpers() -> None:
    rng = np.random.default_rng(3)
    ang = rng.uniform(-1.2, 1.2, (50, 3))
    r = rotation(ang[:, 0], ang[:, 1], ang[:, 2])

    def rx(t: float) -> np.ndarray:
        return np.array([[1, 0, 0], [0, math.cos(t), -math.sin(t)], [0, math.sin(t), math.cos(t)]])

    def ry(t: float) -> np.ndarray:
        return np.array([[math.cos(t), 0, math.sin(t)], [0, 1, 0], [-math.sin(t), 0, math.cos(t)]])

    def rz(t: float) -> np.ndarray:
        return np.array([[math.cos(t), -math.sin(t), 0], [math.sin(t), math.cos(t), 0], [0, 0, 1]])

    for k in range(50):
        np.testing.assert_allclose(r[k], rx(ang[k, 0]) @ ry(ang[k, 1]) @ rz(ang[k, 2]),
                                   atol=1e-15)
    np.testing.assert_allclose(angles_from_rotation(r), ang, atol=1e-12)
    assert rotation(0.1, 0.2, 0.3).shape == (3, 3)
    assert angles_from_rotation(r[0]).shape == (3,)
    e = angular_velocity_matrix(ang[:, 0], ang[:, 1])
    np.testing.assert_allclose(np.linalg.det(e), np.cos(ang[:, 1]), atol=1e-14)


@pytest.mark.parametrize("params", PARAMS)
def test_parasitic_motion_is_small_but_not_zero(params: Psp3Params) -> None:
    rng = np.random.default_rng(4)
    z, theta, phi = random_task(rng, 100, tilt=5.0 * DEG)
    theta = np.where(np.abs(theta) < 1.0 * DEG, 2.0 * DEG, theta)
    phi = np.where(np.abs(phi) < 1.0 * DEG, -2.0 * DEG, phi)
    home = inverse_kinematics(params, 0.5, 0.0, 0.0)
    pose = inverse_kinematics(params, z, theta, phi)
    drift = pose.parasitic - home.parasitic
    assert np.all(np.abs(drift[:, :2]) < 1e-3)  # x, y [m]
    assert np.all(np.abs(drift[:, 2]) < 0.5 * DEG)  # lambda [rad]
    assert np.all(np.linalg.norm(drift, axis=1) > 1e-7)
    # it is a second-order effect: at 20 deg it is larger, but still a few mm
    big = inverse_kinematics(params, 0.5, 20.0 * DEG, -15.0 * DEG)
    assert 1e-4 < np.abs(big.parasitic[:2] - home.parasitic[:2]).max() < 0.02


@pytest.mark.parametrize("params", PARAMS)
def test_batched_equals_looped(params: Psp3Params) -> None:
    rng = np.random.default_rng(5)
    z, theta, phi = random_task(rng, 8)
    batch = inverse_kinematics(params, z, theta, phi)
    dk = direct_kinematics(params, batch.a)
    da = rng.normal(size=(8, 3)) * 0.1
    dda = rng.normal(size=(8, 3))
    ra = rates_from_actuated(params, dk, da, dda)
    rt = rates_from_task(params, batch, z * 0.1, theta, phi, z, -phi, theta)
    for k in range(8):
        one = inverse_kinematics(params, z[k], theta[k], phi[k])
        one_dk = direct_kinematics(params, batch.a[k])
        assert not one.batched and one_dk.a.shape == (3,)
        for name, value in pose_fields(one).items():
            np.testing.assert_array_equal(getattr(batch, name)[k], value, err_msg=name)
            np.testing.assert_allclose(getattr(dk, name)[k], getattr(one_dk, name), atol=1e-15)
        one_ra = rates_from_actuated(params, one_dk, da[k], dda[k])
        one_rt = rates_from_task(params, one, z[k] * 0.1, theta[k], phi[k], z[k], -phi[k],
                                 theta[k])
        for f in dataclasses.fields(one_ra):
            np.testing.assert_allclose(getattr(ra, f.name)[k], getattr(one_ra, f.name),
                                       rtol=1e-12, atol=1e-14, err_msg=f.name)
            np.testing.assert_allclose(getattr(rt, f.name)[k], getattr(one_rt, f.name),
                                       rtol=1e-12, atol=1e-14, err_msg=f.name)
    # scalars broadcast against arrays
    mixed = inverse_kinematics(params, 0.5, theta, phi)
    np.testing.assert_allclose(mixed.z, 0.5)


# ------------------------------------------------------------------------------- rates


def central(f, t: float, h: float) -> np.ndarray:
    return (f(t + h) - f(t - h)) / (2.0 * h)


def second(f, t: float, h: float) -> np.ndarray:
    return (-f(t + 2 * h) + 16 * f(t + h) - 30 * f(t) + 16 * f(t - h) - f(t - 2 * h)) / (12 * h * h)


def pose_vector(pose: Pose) -> np.ndarray:
    """(P, angles, b) stacked, shape (9,)."""
    return np.concatenate([pose.position, pose.angles, pose.b])


def rates_vector(r) -> np.ndarray:
    return np.concatenate([r.velocity, r.angle_rates, r.db])


def accel_vector(r) -> np.ndarray:
    return np.concatenate([r.acceleration, r.angle_accelerations, r.ddb])


def assert_close_rel(got: np.ndarray, want: np.ndarray, rel: float) -> None:
    scale = max(np.abs(want).max(), 1e-3)
    assert np.abs(got - want).max() < rel * scale, (got, want)


@pytest.mark.parametrize("params", PARAMS)
def test_rates_from_actuated_against_finite_differences(params: Psp3Params) -> None:
    rng = np.random.default_rng(6)
    for _ in range(4):
        amp, freq, ph0 = rng.uniform(0.01, 0.04, 3), rng.uniform(0.5, 2.0, 3), rng.uniform(0, 6, 3)
        home = np.asarray(params.home_a)

        def a_of(t: float, amp=amp, freq=freq, ph0=ph0, home=home) -> np.ndarray:
            return home + amp * np.sin(freq * t + ph0)

        def da_of(t: float, amp=amp, freq=freq, ph0=ph0) -> np.ndarray:
            return amp * freq * np.cos(freq * t + ph0)

        def dda_of(t: float, amp=amp, freq=freq, ph0=ph0) -> np.ndarray:
            return -amp * freq**2 * np.sin(freq * t + ph0)

        def q_of(t: float) -> np.ndarray:
            return pose_vector(direct_kinematics(params, a_of(t)))

        def omega_of(t: float) -> np.ndarray:
            return rates_from_actuated(params, direct_kinematics(params, a_of(t)),
                                       da_of(t)).angular_velocity

        t = rng.uniform(0.0, 3.0)
        pose = direct_kinematics(params, a_of(t))
        r = rates_from_actuated(params, pose, da_of(t), dda_of(t))
        assert_close_rel(rates_vector(r), central(q_of, t, 1e-5), 1e-7)
        assert_close_rel(accel_vector(r), second(q_of, t, 1e-3), 1e-6)
        assert_close_rel(r.angular_acceleration, central(omega_of, t, 1e-5), 1e-7)
        np.testing.assert_allclose(r.da, da_of(t))
        np.testing.assert_allclose(r.dda, dda_of(t))
        # omega from dR/dt R^T
        rdot = central(lambda s: direct_kinematics(params, a_of(s)).rotation, t, 1e-5)
        w = rdot @ pose.rotation.T
        assert_close_rel(r.angular_velocity, np.array([w[2, 1], w[0, 2], w[1, 0]]), 1e-7)


@pytest.mark.parametrize("params", PARAMS)
def test_rates_from_task_against_finite_differences(params: Psp3Params) -> None:
    rng = np.random.default_rng(7)
    for _ in range(4):
        amp = np.array([0.03, 15.0 * DEG, 15.0 * DEG]) * rng.uniform(0.3, 1.0, 3)
        freq, ph0 = rng.uniform(0.5, 2.0, 3), rng.uniform(0, 6, 3)
        base = np.array([0.5, 0.0, 0.0])

        def task(t: float, amp=amp, freq=freq, ph0=ph0, base=base) -> np.ndarray:
            return base + amp * np.sin(freq * t + ph0)

        def dtask(t: float, amp=amp, freq=freq, ph0=ph0) -> np.ndarray:
            return amp * freq * np.cos(freq * t + ph0)

        def ddtask(t: float, amp=amp, freq=freq, ph0=ph0) -> np.ndarray:
            return -amp * freq**2 * np.sin(freq * t + ph0)

        def full(t: float) -> np.ndarray:
            pose = inverse_kinematics(params, *task(t))
            return np.concatenate([pose_vector(pose), pose.a])

        t = rng.uniform(0.0, 3.0)
        pose = inverse_kinematics(params, *task(t))
        r = rates_from_task(params, pose, *dtask(t), *ddtask(t))
        assert_close_rel(np.concatenate([rates_vector(r), r.da]), central(full, t, 1e-5), 1e-7)
        assert_close_rel(np.concatenate([accel_vector(r), r.dda]), second(full, t, 1e-3), 1e-6)
        np.testing.assert_allclose(r.angle_rates[:2], dtask(t)[1:])
        np.testing.assert_allclose(r.velocity[2], dtask(t)[0])

        # consistent with rates_from_actuated fed with the actuated rates found
        ra = rates_from_actuated(params, pose, r.da, r.dda)
        for f in dataclasses.fields(ra):
            np.testing.assert_allclose(getattr(ra, f.name), getattr(r, f.name), rtol=1e-9,
                                       atol=1e-12, err_msg=f.name)


def test_rates_zero_input_accelerations() -> None:
    pose = inverse_kinematics(SEED, 0.5, 0.1, -0.05)
    r = rates_from_actuated(SEED, pose, [0.1, -0.05, 0.02])
    np.testing.assert_array_equal(r.dda, 0.0)
    assert np.abs(r.acceleration).max() > 0.0  # centripetal terms remain
    r0 = rates_from_actuated(SEED, pose, [0.1, -0.05, 0.02], np.zeros(3))
    np.testing.assert_array_equal(r.acceleration, r0.acceleration)
    rt = rates_from_task(SEED, pose, 0.0, 0.0, 0.0)
    for f in dataclasses.fields(rt):
        np.testing.assert_allclose(getattr(rt, f.name), 0.0, atol=1e-15)


# ------------------------------------------------------------------ position inverse kinematics


@pytest.mark.parametrize("params", PARAMS)
def test_position_ik_contains_the_original_pose(params: Psp3Params) -> None:
    rng = np.random.default_rng(8)
    poses = inverse_kinematics(params, *random_task(rng, 25))
    for k in range(25):
        found = inverse_kinematics_position(params, *poses.position[k])
        errors = [np.abs(f.angles - poses.angles[k]).max() for f in found]
        assert min(errors) < 1e-9
        best = found[int(np.argmin(errors))]
        np.testing.assert_allclose(best.a, poses.a[k], atol=1e-10)
        tilts = [float(np.sum(f.tilt**2)) for f in found]
        assert tilts == sorted(tilts)
        for f in found:
            assert not f.batched
            assert independent_closure(params, f).max() < 1e-10
            np.testing.assert_allclose(f.position, poses.position[k], atol=1e-10)
            check_limits(params, f)  # only poses within the limits are returned


def test_position_ik_pairs_and_level_pose() -> None:
    level = inverse_kinematics_position(SEED, 0.0, 0.0, 0.5)
    np.testing.assert_allclose(level[0].angles, 0.0, atol=1e-7)
    np.testing.assert_allclose(level[0].a, 0.5, atol=1e-9)
    # a tilted pose and its mirror (-theta, -phi) have the same x, y, lambda
    pose = inverse_kinematics(SEED, 0.48, 0.2, -0.1)
    found = inverse_kinematics_position(SEED, *pose.position)
    angles = np.array([f.angles for f in found])
    assert len(found) == 2
    np.testing.assert_allclose(angles[0, :2], -angles[1, :2], atol=1e-10)
    np.testing.assert_allclose(angles[0, 2], angles[1, 2], atol=1e-10)
    everything = inverse_kinematics_position(SEED, *pose.position, check_limits=False)
    assert len(everything) == 2  # one lambda (mod pi), one s^2, two sign pairs


# ------------------------------------------------------------------------------- errors


def test_nan_input_names_the_row() -> None:
    a = np.full((4, 3), 0.5)
    a[2, 1] = np.nan
    with pytest.raises(ShapeError) as info:
        direct_kinematics(SEED, a)
    assert info.value.row == 2
    with pytest.raises(ShapeError) as info:
        inverse_kinematics(SEED, [0.5, 0.5, np.inf], 0.0, 0.0)
    assert info.value.row == 2
    pose = direct_kinematics(SEED, np.full((4, 3), 0.5))
    da = np.zeros((4, 3))
    da[3, 0] = np.nan
    with pytest.raises(ShapeError) as info:
        rates_from_actuated(SEED, pose, da)
    assert info.value.row == 3
    with pytest.raises(ShapeError):
        inverse_kinematics_position(SEED, np.nan, 0.0, 0.5)


def test_wrong_shapes() -> None:
    with pytest.raises(ShapeError):
        direct_kinematics(SEED, [0.5, 0.5])
    with pytest.raises(ShapeError):
        direct_kinematics(SEED, np.full((2, 4), 0.5))
    with pytest.raises(ShapeError):
        direct_kinematics(SEED, np.zeros((0, 3)))
    with pytest.raises(ShapeError):
        direct_kinematics(SEED, "0.5, 0.5, 0.5")
    with pytest.raises(ShapeError):
        inverse_kinematics(SEED, [0.5, 0.5], [0.0, 0.0, 0.0], 0.0)
    with pytest.raises(ShapeError):
        inverse_kinematics(SEED, np.full((2, 2), 0.5), 0.0, 0.0)
    single = direct_kinematics(SEED, [0.5, 0.5, 0.5])
    batch = direct_kinematics(SEED, np.full((3, 3), 0.5))
    with pytest.raises(ShapeError):
        rates_from_actuated(SEED, single, np.zeros((3, 3)))
    with pytest.raises(ShapeError):
        rates_from_actuated(SEED, batch, np.zeros((2, 3)))
    with pytest.raises(ShapeError):
        rates_from_actuated(SEED, batch, np.zeros(3))
    with pytest.raises(ShapeError):
        rates_from_task(SEED, single, [0.0, 0.0], 0.0, 0.0)
    with pytest.raises(ShapeError):
        rates_from_task(SEED, batch, [0.0, 0.0], 0.0, 0.0)
    with pytest.raises(ShapeError):
        rates_from_actuated(SEED, "not a pose", np.zeros(3))
    with pytest.raises(ShapeError):
        inverse_kinematics_position(SEED, [0.0, 0.0], 0.0, 0.5)
    with pytest.raises(ShapeError):
        angles_from_rotation(np.eye(2))


def test_out_of_workspace_actuated_positions() -> None:
    with pytest.raises(WorkspaceError):  # exists, but far too tilted
        direct_kinematics(SEED, [0.2, 0.8, 0.2])
    steep = direct_kinematics(SEED, [0.2, 0.8, 0.2], check_limits=False)
    assert independent_closure(SEED, steep).max() < 1e-12
    with pytest.raises(WorkspaceError) as info:  # the Fermat point does not exist
        direct_kinematics(SEED, [0.5, 1.5, -0.5], check_limits=False)
    assert "Fermat" in str(info.value) and info.value.sample is None
    a = np.full((5, 3), 0.5)
    a[3] = [0.5, 3.0, -2.0]
    with pytest.raises(WorkspaceError) as info:
        direct_kinematics(SEED, a, check_limits=False)
    assert info.value.sample == 3
    with pytest.raises(WorkspaceError):
        inverse_kinematics(SEED, 0.5, 1.6, 0.0, check_limits=False)
    with pytest.raises(WorkspaceError):  # outside the triangle of the rails
        inverse_kinematics_position(SEED, 0.3, 0.0, 0.5)
    with pytest.raises(WorkspaceError):  # reachable only with a huge tilt
        inverse_kinematics_position(SEED, 0.06, 0.0, 0.5)


def test_limits_name_the_sample() -> None:
    theta = np.array([0.0, 0.1, 0.2, 50.0 * DEG, 0.0])
    with pytest.raises(WorkspaceError) as info:
        inverse_kinematics(SEED, 0.5, theta, 0.0)
    assert info.value.sample == 3 and "theta" in str(info.value)
    loose = inverse_kinematics(SEED, 0.5, theta, 0.0, check_limits=False)
    with pytest.raises(WorkspaceError) as info:
        check_limits(SEED, loose)
    assert info.value.sample == 3
    with pytest.raises(WorkspaceError) as info:
        direct_kinematics(SEED, [[0.5, 0.5, 0.5], [0.85, 0.85, 0.85]])
    assert info.value.sample == 1 and "a_limits" in str(info.value)
    with pytest.raises(WorkspaceError) as info:
        direct_kinematics(SEED, [0.85, 0.85, 0.85])
    assert info.value.sample is None
    short = SEED.replace(b_limits=(0.05, 0.17))
    with pytest.raises(WorkspaceError) as info:
        direct_kinematics(short, [0.5, 0.5, 0.5])
    assert "b_limits" in str(info.value)
    check_limits(SEED, direct_kinematics(SEED, [0.5, 0.5, 0.5]))


def test_singular_rates_system() -> None:
    pose = direct_kinematics(SEED, [0.5, 0.5, 0.5])
    broken = dataclasses.replace(pose, b=np.zeros(3))
    with pytest.raises(SingularConfiguration) as info:
        rates_from_actuated(SEED, broken, np.zeros(3))
    np.testing.assert_array_equal(info.value.q, [0.5, 0.5, 0.5])
    with pytest.raises(SingularConfiguration):
        rates_from_task(SEED, broken, 0.0, 0.0, 0.0)


def test_pose_arrays_are_read_only() -> None:
    pose = direct_kinematics(SEED, [0.5, 0.5, 0.5])
    with pytest.raises(ValueError):
        pose.a[0] = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        pose.a = np.zeros(3)  # type: ignore[misc]
