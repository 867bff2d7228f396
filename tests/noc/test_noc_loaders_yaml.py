"""URDF + closure file (example-parallel-robots YAML) and the frame-name conventions."""

import shutil

import fourbar
import numpy as np
import pinocchio as pin
import pytest
from common import DATA

import noc
from noc.loaders import read_closure_file

EPR = DATA / "loaders" / "fourbar_epr"
URDF = EPR / "robot.urdf"
ONSHAPE = DATA / "loaders" / "fourbar_onshape.urdf"

T = np.linspace(0.0, 1.0, 7)
QA = (0.3 + 0.8 * np.sin(2 * T))[:, None]
DQA = (1.6 * np.cos(2 * T))[:, None]
DDQA = (-3.2 * np.sin(2 * T))[:, None]


def direct(q_reference=None):
    m = fourbar.model()
    return noc.ClosedChain(m, noc.find_closures(m), ["crank"], q_reference=q_reference)


def same_dynamics(chain, embed=lambda q: q, atol=1e-12):
    """Inverse dynamics equal to the four-bar built directly, and constraintDynamics agrees."""
    ref = direct()
    for up in (True, False):
        g = fourbar.guess(0.3, up)
        tau = noc.inverse_dynamics(chain, QA, DQA, DDQA, q_guess=embed(g))
        tau_ref = noc.inverse_dynamics(ref, QA, DQA, DDQA, q_guess=g)
        assert np.abs(tau - tau_ref).max() <= atol * np.abs(tau_ref).max()
        assert noc.check_constraint_dynamics(chain, QA, DQA, DDQA, q_guess=embed(g)).ok(1e-9)


@pytest.mark.parametrize("closures, frames", [
    ("robot.yaml", ("closedloop1_A", "closedloop1_B")),
    ("robot_joint_frames.yaml", ("closedloop1_B_frame", "closedloop1_A_frame")),
])
def test_closure_file_gives_the_fourbar(closures, frames):
    chain = noc.chain_from_urdf(URDF, closures=EPR / closures)
    assert chain.actuated == ("crank",)  # name_mot
    assert [(c.frame1, c.frame2, c.kind) for c in chain.closures] == [(*frames, "point")]
    same_dynamics(chain)


def test_the_files_reference_pose_is_assembled():
    chain = noc.chain_from_urdf(URDF, closures=EPR / "robot.yaml")
    neutral = pin.neutral(chain.model)
    assert np.linalg.norm(chain.residual(neutral)) == pytest.approx(0.2, rel=1e-12)
    assert np.linalg.norm(chain.residual(chain.q_reference)) < 1e-14
    # the closed pose closest to the file's, every joint free: nearer than with the crank held
    held = noc.assemble(chain, neutral[chain.idx_qa], neutral)
    moved = np.linalg.norm(pin.difference(chain.model, neutral, chain.q_reference))
    assert 0.0 < moved < np.linalg.norm(pin.difference(chain.model, neutral, held))
    # a given q_reference is kept as it is
    q = fourbar.guess(0.0)
    given = noc.chain_from_urdf(URDF, closures=EPR / "robot.yaml", q_reference=q)
    assert np.array_equal(given.q_reference, q)


def test_actuated_overrides_name_mot():
    chain = noc.chain_from_urdf(URDF, ["rocker"], closures=EPR / "robot.yaml")
    assert chain.actuated == ("rocker",)


def test_a_universal_knee_keeps_the_planar_dynamics():
    chain = noc.chain_from_urdf(URDF, closures=EPR / "robot_ujoint.yaml")
    assert list(chain.model.names) == ["universe", "crank", "knee_Y", "knee_Z", "rocker"]
    assert chain.model.existFrame("knee")  # the joint's name stays a frame
    same_dynamics(chain, lambda g: np.array([g[0], g[1], 0.0, g[2]]))


def test_spherical_and_fixed_retyping(tmp_path):
    model, _ = noc.read_urdf(URDF)
    for kind, nq, nv, names in (("SPHERICAL", 6, 5, ["crank", "knee", "rocker"]),
                                ("FIXED", 2, 2, ["crank", "rocker"])):
        path = tmp_path / f"{kind}.yaml"
        path.write_text("closed_loop: [[closedloop1_A, closedloop1_B]]\ntype: [3d]\n"
                        f"name_mot: [crank]\njoint_name: [knee]\njoint_type: [{kind}]\n")
        new = read_closure_file(path).apply(model)
        assert (new.nq, new.nv, list(new.names)[1:]) == (nq, nv, names)
        total = sum(new.inertias[j].mass for j in range(new.njoints))
        assert total == pytest.approx(4.5, rel=1e-14)
        if kind == "SPHERICAL":
            assert new.joints[new.getJointId("knee")].shortname() == "JointModelSpherical"


def test_onshape_frames_are_point_closures_by_default():
    chain = noc.chain_from_urdf(ONSHAPE, ["crank"])
    assert [(c.frame1, c.frame2, c.kind) for c in chain.closures] == [
        ("closing_tip_1", "closing_tip_2", "point")]
    same_dynamics(chain)
    # welding the coupler to the rocker makes a structure: the file's pose cannot be
    # assembled, and the loader says so (closures that cannot be assembled are bad input)
    with pytest.raises(noc.errors.InvalidFile, match="could not be assembled") as info:
        noc.chain_from_urdf(ONSHAPE, ["crank"], onshape_kind="frame")
    assert str(ONSHAPE) in str(info.value)
    # given a reference pose, the user takes the responsibility: the chain is made as asked
    welded = noc.chain_from_urdf(ONSHAPE, ["crank"], onshape_kind="frame",
                                 q_reference=np.zeros(3))
    assert welded.closures[0].kind == "frame" and welded.nc == 6


def test_onshape_hinge_pairs_and_incomplete_pairs():
    text = ONSHAPE.read_text()
    pair = ('<link name="closing_tip_{0}_z"/><joint name="z{0}" type="fixed">'
            '<parent link="{1}"/><child link="closing_tip_{0}_z"/><origin xyz="{2} 0.1 0"/>'
            '</joint>')
    extra = pair.format(1, "l_coupler", 1.2) + pair.format(2, "l_rocker", 0.8) + "</robot>"
    hinge = noc.chain_from_urdf(text.replace("</robot>", extra), ["crank"])
    assert [c.frame1 for c in hinge.closures] == ["closing_tip_1", "closing_tip_1_z"]
    assert hinge.nc == 6
    assert noc.chain_from_urdf(text.replace("</robot>", extra), ["crank"], onshape_kind="frame",
                               q_reference=fourbar.guess(0.3)).nc == 6  # the _z pair skipped
    half = text.replace('"closing_tip_2"', '"tip_2"')
    with pytest.raises(noc.InvalidChain, match="closing_tip_1 and closing_tip_2"):
        noc.chain_from_urdf(half, ["crank"])
    with pytest.raises(noc.InvalidChain, match="onshape_kind"):
        noc.chain_from_urdf(text, ["crank"], onshape_kind="ball")


def test_without_a_closure_file_the_actuated_joints_are_needed():
    with pytest.raises(noc.InvalidChain, match="give the actuated joints") as info:
        noc.chain_from_urdf(ONSHAPE)
    assert str(ONSHAPE) in str(info.value)


GOOD = "closed_loop: [[closedloop1_A, closedloop1_B]]\ntype: ['3d']\nname_mot: [crank]\n"

BAD = [
    ("closed_loop: [[closedloop1_A, closedloop1_B]\ntype: [3d]\n", "malformed YAML"),
    ("- closed_loop\n- type\n", "must be a mapping"),
    ("closed_loop: [[closedloop1_A, closedloop1_B]]\nname_mot: [crank]\n", "missing key type"),
    ("type: [3d]\nname_mot: [crank]\n", "missing key closed_loop"),
    ("closed_loop: [[closedloop1_A, closedloop1_B]]\ntype: [3d]\n", "missing key name_mot"),
    (GOOD.replace("['3d']", "[3d, 6d]"), "closed_loop has 1 pairs but type has 2"),
    (GOOD.replace("closedloop1_B]]", "closedloop1_B, x]]"), "closed_loop[0]: must be a pair"),
    (GOOD.replace("closedloop1_B]]", "3]]"), "closed_loop[0][1]: 3 is not a frame name"),
    (GOOD.replace("closedloop1_B]]", "closedloop1_A]]"), "closed_loop[0]: the pair joins"),
    (GOOD.replace("closedloop1_B]]", "closedloop1_C]]"),
     'closed_loop[0][1]: "closedloop1_C" is not a frame of the model; the closest frame names: '
     "closedloop1_B, closedloop1_A, closedloop1_B_frame, closedloop1_A_frame"),
    (GOOD.replace("closedloop1_B]]", "l_coupler]]"), "closed_loop[0]: frames "),
    (GOOD.replace("'3d'", "'4d'"), "type[0]: unknown closure type '4d'"),
    (GOOD.replace("'3d'", "3"), "type[0]: 3 is not a name"),
    (GOOD.replace("[crank]", "[cranck]"),
     'name_mot[0]: "cranck" is not a joint of the model; the closest joint names: crank'),
    (GOOD.replace("[crank]", "[crank, crank]"), 'name_mot[1]: joint "crank" is given twice'),
    (GOOD.replace("[crank]", "crank"), "name_mot: must be a list"),
    (GOOD + "name_mots: [crank]\n", "unknown key name_mots"),
    (GOOD + "joint_name: [knee]\n", "missing key joint_type"),
    (GOOD + "joint_name: [knee]\njoint_type: [HELICAL]\n", "joint_type[0]: unknown joint type"),
    (GOOD + "joint_name: [knee, rocker]\njoint_type: [FIXED]\n",
     "joint_name has 2 entries but joint_type has 1"),
    (GOOD + "joint_name: [kne]\njoint_type: [FIXED]\n",
     'joint_name[0]: "kne" is not a joint of the model; the closest joint names: knee'),
    (GOOD.replace("[crank]", "[knee]") + "joint_name: [knee]\njoint_type: [SPHERICAL]\n",
     'name_mot[0]: joint "knee" has nq=4, nv=3'),
]


@pytest.mark.parametrize("text, message", BAD)
def test_bad_closure_files_name_the_file_and_the_key(tmp_path, text, message):
    path = tmp_path / "robot.yaml"
    path.write_text(text)
    with pytest.raises(noc.InvalidFile) as info:
        noc.chain_from_urdf(URDF, closures=path)
    assert type(info.value) is noc.InvalidFile
    assert info.value.path == str(path) and str(path) in str(info.value)
    assert message in info.value.reason


def test_malformed_yaml_gives_the_line(tmp_path):
    path = tmp_path / "robot.yaml"
    path.write_text("type: [3d]\nclosed_loop: [[a, b]\nname_mot: [crank]\n")
    with pytest.raises(noc.InvalidFile) as info:
        read_closure_file(path)
    assert info.value.line == 3 and f"{path}:3:" in str(info.value)


def test_missing_and_oversized_closure_files(tmp_path, monkeypatch):
    with pytest.raises(noc.InvalidFile, match="no such file"):
        noc.chain_from_urdf(URDF, closures=tmp_path / "none.yaml")
    path = tmp_path / "robot.yaml"
    path.write_text(GOOD + "#" * 2000 + "\n")
    monkeypatch.setattr(noc.loaders, "MAX_FILE_BYTES", 1000)
    with pytest.raises(noc.InvalidFile, match="at most 1000") as info:
        read_closure_file(path)
    assert info.value.path == str(path)


@pytest.mark.parametrize("old, new, message", [
    ('<mass value="1.0"/>', '<mass value="-1.0"/>', 'link "l_crank": mass -1 kg is negative'),
    ('<mass value="1.0"/>', '<mass value="nan"/>', "is not finite"),
    ('iyy="0.24"', 'iyy="inf"', "is not finite"),
])
def test_bad_urdf_of_a_closure_file_names_the_urdf(tmp_path, old, new, message):
    folder = tmp_path / "robot"
    shutil.copytree(EPR, folder)
    urdf = folder / "robot.urdf"
    assert old in urdf.read_text()
    urdf.write_text(urdf.read_text().replace(old, new, 1))
    with pytest.raises(noc.InvalidFile) as info:
        noc.chain_from_urdf(urdf, closures=folder / "robot.yaml")
    assert info.value.path == str(urdf) and message in info.value.reason


def test_frame_pairs_on_one_body_are_refused_naming_the_urdf():
    text = fourbar.URDF.replace('<parent link="l_rocker"/><child link="loop_1_point_2"/>',
                                '<parent link="l_coupler"/><child link="loop_1_point_2"/>')
    assert text != fourbar.URDF
    with pytest.raises(noc.InvalidFile) as info:
        noc.chain_from_urdf(text, ["crank"])
    assert info.value.path == "<string>"
    assert ('closure loop_1_point_1 / loop_1_point_2: frames "loop_1_point_1" and '
            '"loop_1_point_2" are on the same body (joint "knee")') in info.value.reason
    with pytest.raises(noc.InvalidFile, match='"tip" is not a frame of the model'):
        noc.chain_from_urdf(fourbar.URDF, ["crank"],
                            closures=[noc.Closure("tip", "loop_1_point_2")])
