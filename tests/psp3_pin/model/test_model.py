"""The Pinocchio models built from the URDF, for both cuts."""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest

from noc.closures import Closure
from psp3_pin.errors import InvalidParameter
from psp3_pin.model import ACTUATED, CUTS, BuiltModel, build_model
from psp3_pin.model.params import Psp3Params

TOL = 1e-15

ODD = Psp3Params(
    rail_radii=(0.17, 0.19, 0.2),
    rail_angles=(0.0, 2.0, 4.3),
    arm_angles=(0.1, 2.2, 4.0),
    slider_mass=0.7,
    platform_mass=1.3,
    platform_inertia=((6e-3, 1e-4, -2e-4), (1e-4, 5e-3, 3e-4), (-2e-4, 3e-4, 1.05e-2)),
    gravity=(0.1, -0.2, -9.7),
)

JOINTS = {
    "spherical": {"a1", "a2", "a3", "theta1", "phi1", "lambda1", "b1", "b2", "b3"},
    "platform": {f"{n}{i}" for n in ("a", "theta", "phi", "lambda", "b") for i in (1, 2, 3)},
    "floating": {"a1", "a2", "a3", "platform_free", "b1", "b2", "b3"},
}
PLATFORM = {"spherical": "platform", "platform": "platform1", "floating": "platform"}
#: The joint that carries the platform's mass, per cut.
PLATFORM_JOINT = {"spherical": "b1", "platform": "b1", "floating": "platform_free"}
_UNIT = {"X": np.array([1.0, 0.0, 0.0]), "Y": np.array([0.0, 1.0, 0.0]),
         "Z": np.array([0.0, 0.0, 1.0])}


def joint(model: pin.Model, name: str) -> int:
    assert model.existJointName(name), name
    return model.getJointId(name)


def axis(model: pin.Model, name: str) -> tuple[str, np.ndarray]:
    """The kind ("P" or "R") and unit axis of a one-dof joint, from its Pinocchio type."""
    jm = model.joints[joint(model, name)]
    short = jm.shortname()
    if short in ("JointModelPrismaticUnaligned", "JointModelRevoluteUnaligned"):
        return short[10], np.asarray(jm.extract().axis)
    assert short[:-1] in ("JointModelP", "JointModelR"), short
    return short[-2], _UNIT[short[-1]]


def set_q(model: pin.Model, values: dict[str, float]) -> np.ndarray:
    q = np.zeros(model.nq)
    for name, value in values.items():
        jm = model.joints[joint(model, name)]
        assert jm.nq == 1
        q[jm.idx_q] = value
    return q


def home_q(model: pin.Model) -> np.ndarray:
    """Hand-assembled home pose of the seed robot: platform centred and level at z = 0.5 m."""
    values = {n: 0.0 for n in model.names[1:] if n != "platform_free"}
    values.update({f"a{i}": 0.5 for i in (1, 2, 3)})
    values.update({f"b{i}": 0.18 for i in (1, 2, 3)})
    q = set_q(model, values)
    if model.existJointName("platform_free"):  # the floating cut: P, then (x, y, z, w)
        start = model.joints[joint(model, "platform_free")].idx_q
        q[start:start + 7] = [0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 1.0]
    return q


@pytest.mark.parametrize("cut", CUTS)
def test_sizes_names_and_actuated(cut):
    built = build_model(cut=cut)
    assert isinstance(built, BuiltModel) and built.cut == cut
    model = built.model
    n = len(JOINTS[cut])
    assert model.njoints == n + 1
    assert set(model.names[1:]) == JOINTS[cut]
    assert built.actuated == ACTUATED == ("a1", "a2", "a3")
    if cut == "floating":  # the URDF floating joint is a free-flyer: nq 7, nv 6
        assert (model.nq, model.nv) == (13, 12)
        ff = model.joints[joint(model, "platform_free")]
        assert ff.shortname() == "JointModelFreeFlyer" and (ff.nq, ff.nv) == (7, 6)
        assert model.parents[joint(model, "platform_free")] == 0
    else:
        assert model.nq == model.nv == n
    for name in model.names[1:]:
        if name != "platform_free":
            assert model.joints[joint(model, name)].nq == 1


def test_cache_and_copy():
    assert build_model() is build_model(Psp3Params(), "spherical")
    assert build_model(ODD, "platform") is build_model(ODD.replace(), "platform")
    built = build_model(cut="platform")
    mine = built.copy()
    assert mine.model is not built.model and mine.model.nq == built.model.nq
    mine.model.inertias[1] = pin.Inertia.Zero()
    mine.visual_model.removeGeometryObject(mine.visual_model.geometryObjects[0].name)
    assert built.model.inertias[1].mass == 0.5
    assert built.visual_model.ngeoms == mine.visual_model.ngeoms + 1


@pytest.mark.parametrize("bad", ["weld", "", None])
def test_invalid_cut(bad):
    with pytest.raises(InvalidParameter):
        build_model(cut=bad)


def test_invalid_params():
    with pytest.raises(InvalidParameter):
        build_model({"slider_mass": 0.5})  # type: ignore[arg-type]


@pytest.mark.parametrize("cut", CUTS)
@pytest.mark.parametrize("params", [Psp3Params(), ODD], ids=["seed", "odd"])
def test_masses_and_inertias(cut, params):
    model = build_model(params, cut).model
    massive = {f"a{i}" for i in (1, 2, 3)} | {PLATFORM_JOINT[cut]}
    for name in model.names[1:]:
        inertia = model.inertias[joint(model, name)]
        if name not in massive:
            assert inertia.mass == 0.0 and np.all(inertia.inertia == 0.0), name
    for i in (1, 2, 3):
        slider = model.inertias[joint(model, f"a{i}")]
        assert slider.mass == params.slider_mass
        assert np.all(slider.lever == 0.0) and np.all(slider.inertia == 0.0)
    platform = model.inertias[joint(model, PLATFORM_JOINT[cut])]
    assert platform.mass == params.platform_mass
    assert np.all(platform.lever == 0.0)
    np.testing.assert_allclose(platform.inertia, params.inertia_matrix, rtol=0, atol=TOL)
    total = 3 * params.slider_mass + params.platform_mass
    assert abs(pin.computeTotalMass(model) - total) <= TOL


@pytest.mark.parametrize("cut", CUTS)
@pytest.mark.parametrize("params", [Psp3Params(), ODD], ids=["seed", "odd"])
def test_geometry_comes_through_exactly(cut, params):
    model = build_model(params, cut).model
    np.testing.assert_array_equal(model.gravity.linear, params.gravity_vector)
    np.testing.assert_array_equal(model.gravity.angular, np.zeros(3))
    rails, arms = params.rail_points, params.arm_directions
    for name in model.names[1:]:
        placement = model.jointPlacements[joint(model, name)]
        np.testing.assert_array_equal(placement.rotation, np.eye(3), err_msg=name)
        if name == "platform_free":
            assert placement.isIdentity()
            continue
        kind, unit = axis(model, name)
        i = int(name[-1]) - 1
        if name.startswith("a"):
            assert kind == "P"
            np.testing.assert_array_equal(unit, [0.0, 0.0, 1.0])
            np.testing.assert_allclose(placement.translation, rails[i], rtol=0, atol=TOL)
        elif name.startswith("b"):
            assert kind == "P"
            sign = 1.0 if (cut == "floating" or (cut == "spherical" and name != "b1")) else -1.0
            np.testing.assert_allclose(unit, sign * arms[i], rtol=0, atol=TOL)
            np.testing.assert_array_equal(placement.translation, np.zeros(3))
        else:
            assert kind == "R"
            np.testing.assert_array_equal(unit, _UNIT[{"t": "X", "p": "Y", "l": "Z"}[name[0]]])
            np.testing.assert_array_equal(placement.translation, np.zeros(3))
    limits = [("a1", params.a_limits), ("b2", params.b_limits)]
    if cut != "floating":
        limits.append(("phi1", (-params.angle_limit, params.angle_limit)))
    for name, value in limits:
        idx, idx_v = model.joints[joint(model, name)].idx_q, model.joints[joint(model, name)].idx_v
        assert (model.lowerPositionLimit[idx], model.upperPositionLimit[idx]) == value
        assert model.effortLimit[idx_v] == params.actuator_effort  # effort, velocity: size nv
        assert model.velocityLimit[idx_v] == params.actuator_velocity


def test_closures_found():
    spherical = build_model(cut="spherical").closures
    assert spherical == (Closure("loop_2_point_1", "loop_2_point_2", "point"),
                         Closure("loop_3_point_1", "loop_3_point_2", "point"))
    platform = build_model(cut="platform").closures
    assert platform == (Closure("loop_2_frame_1", "loop_2_frame_2", "frame"),
                        Closure("loop_3_frame_1", "loop_3_frame_2", "frame"))
    floating = build_model(cut="floating").closures
    assert floating == tuple(Closure(f"loop_{i}_point_1", f"loop_{i}_point_2", "point")
                             for i in (1, 2, 3))


@pytest.mark.parametrize("cut", CUTS)
def test_closure_frames_sit_on_the_right_joints(cut):
    built = build_model(cut=cut)
    model = built.model
    parents = {"spherical": {"loop_2_point_1": "b2", "loop_2_point_2": "a2",
                             "loop_3_point_1": "b3", "loop_3_point_2": "a3"},
               "platform": {"loop_2_frame_1": "b1", "loop_2_frame_2": "b2",
                            "loop_3_frame_1": "b1", "loop_3_frame_2": "b3"},
               "floating": {f"loop_{i}_point_{s}": f"{'b' if s == 1 else 'a'}{i}"
                            for i in (1, 2, 3) for s in (1, 2)}}[cut]
    for closure in built.closures:
        for name in (closure.frame1, closure.frame2):
            frame = model.frames[model.getFrameId(name)]
            assert frame.type == pin.FrameType.BODY
            assert model.names[frame.parentJoint] == parents[name]
            assert frame.placement.isIdentity()


@pytest.mark.parametrize("cut", CUTS)
def test_closures_hold_at_the_hand_assembled_home(cut):
    built = build_model(cut=cut)
    model = built.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, home_q(model))
    platform = data.oMf[model.getFrameId(PLATFORM[cut])]
    np.testing.assert_allclose(platform.translation, [0.0, 0.0, 0.5], rtol=0, atol=TOL)
    np.testing.assert_array_equal(platform.rotation, np.eye(3))
    for closure in built.closures:
        m1, m2 = (data.oMf[i] for i in closure.frame_ids(model))
        np.testing.assert_allclose(m1.translation, m2.translation, rtol=0, atol=TOL)
        if closure.kind == "frame":
            np.testing.assert_allclose(m1.rotation, m2.rotation, rtol=0, atol=TOL)
    for i in (1, 2, 3):  # the collars sit at S_i = V_i + 0.5 z
        collar = data.oMf[model.getFrameId(f"collar{i}")]
        expected = Psp3Params().rail_points[i - 1] + [0.0, 0.0, 0.5]
        np.testing.assert_allclose(collar.translation, expected, rtol=0, atol=TOL)


@pytest.mark.parametrize("cut", CUTS)
def test_closures_open_away_from_home(cut):
    model = build_model(cut=cut).model
    data = model.createData()
    q = home_q(model)
    q[model.joints[joint(model, "a2")].idx_q] = 0.6
    pin.framesForwardKinematics(model, data, q)
    closure = next(c for c in build_model(cut=cut).closures if c.frame1.startswith("loop_2_"))
    m1, m2 = (data.oMf[i] for i in closure.frame_ids(model))
    assert np.linalg.norm(m1.translation - m2.translation) > 0.05


@pytest.mark.parametrize("cut", CUTS)
def test_geometry_models_are_primitives(cut):
    built = build_model(cut=cut)
    for geometry in (built.visual_model, built.collision_model):
        objects = geometry.geometryObjects
        assert len(objects) == 17  # plate, 3 rails, 3 sliders, 3 x (ball, collar), hub, 3 arms
        kinds = {type(g.geometry) for g in objects}
        assert kinds <= {coal.Box, coal.Cylinder, coal.Sphere}
        assert kinds == {coal.Box, coal.Cylinder, coal.Sphere}
    colours = {tuple(np.round(g.meshColor, 3)) for g in built.visual_model.geometryObjects}
    assert len(colours) == 6
