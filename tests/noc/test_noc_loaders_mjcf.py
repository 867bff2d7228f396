"""MJCF files: equality constraints as closures, actuators, and the top-level-body caveat."""

import fourbar
import numpy as np
import pinocchio as pin
import pytest
from common import DATA, ROOT

import noc
from noc.loaders import read_mjcf
from psp3_pin import Psp3
from psp3_pin.trajectories import aggressive

LOADERS = DATA / "loaders"
FOURBAR = LOADERS / "fourbar.xml"
WELD = LOADERS / "fourbar_weld.xml"
TWO_TOP = LOADERS / "fourbar_two_top.xml"

T = np.linspace(0.0, 1.0, 7)
QA = (0.3 + 0.8 * np.sin(2 * T))[:, None]
DQA = (1.6 * np.cos(2 * T))[:, None]
DDQA = (-3.2 * np.sin(2 * T))[:, None]


def direct_forces(q_guess):
    m = fourbar.model()
    ref = noc.ClosedChain(m, noc.find_closures(m), ["crank"])
    return noc.inverse_dynamics(ref, QA, DQA, DDQA, q_guess=q_guess)


@pytest.mark.parametrize("up", [True, False])
def test_connect_fourbar_equals_the_direct_one(up):
    chain = noc.chain_from_mjcf(FOURBAR)
    assert chain.actuated == ("crank",)  # from <actuator>
    assert [(c.frame1, c.frame2, c.kind) for c in chain.closures] == [
        ("coupler_tip", "rocker_tip", "point")]
    g = fourbar.guess(0.3, up)
    tau = noc.inverse_dynamics(chain, QA, DQA, DDQA, q_guess=g)
    tau_ref = direct_forces(g)
    assert np.abs(tau - tau_ref).max() <= 1e-12 * np.abs(tau_ref).max()
    assert noc.check_constraint_dynamics(chain, QA, DQA, DDQA, q_guess=g).ok(1e-9)


def test_weld_fourbar_equals_the_direct_one():
    chain = noc.chain_from_mjcf(WELD)
    assert [(c.frame1, c.frame2, c.kind) for c in chain.closures] == [
        ("tip_site", "rocker_tip", "frame")]
    # the zero pose does not close the weld; the loader assembled it
    assert np.linalg.norm(chain.residual(pin.neutral(chain.model))) > 0.1
    assert np.linalg.norm(chain.residual(chain.q_reference)) < 1e-14
    g = fourbar.guess(0.3)
    g4 = np.array([g[0], g[1], g[2] - g[1], g[2]])  # tip hinge: rocker angle minus coupler's
    tau = noc.inverse_dynamics(chain, QA, DQA, DDQA, q_guess=g4)
    tau_ref = direct_forces(g)
    assert np.abs(tau - tau_ref).max() <= 1e-12 * np.abs(tau_ref).max()
    assert noc.check_constraint_dynamics(chain, QA, DQA, DDQA, q_guess=g4).ok(1e-9)


def test_the_caveat_is_real_and_refused_with_the_fix():
    # Pinocchio 4.1 itself drops the second top-level body without a word
    assert pin.buildModelFromMJCF(str(TWO_TOP)).nq == 2
    with pytest.raises(noc.InvalidFile) as info:
        noc.chain_from_mjcf(TWO_TOP)
    err = info.value
    assert err.path == str(TWO_TOP) and err.line == 14
    assert '2 top-level bodies under <worldbody>' in err.reason
    assert 'silently drop "l_rocker" (line 14)' in err.reason
    assert "one world-fixed root body" in err.reason and "Nest" in err.reason


def test_nesting_the_bodies_as_the_message_says_fixes_it(tmp_path):
    text = TWO_TOP.read_text()
    fixed = tmp_path / "fixed.xml"
    fixed.write_text(text.replace("<worldbody>", '<worldbody><body name="base">')
                     .replace("</worldbody>", "</body></worldbody>"))
    chain = noc.chain_from_mjcf(fixed)
    g = fourbar.guess(0.3)
    tau = noc.inverse_dynamics(chain, QA, DQA, DDQA, q_guess=g)
    assert np.abs(tau - direct_forces(g)).max() <= 1e-12 * np.abs(tau).max()


def test_a_body_anchor_connect_holds_at_the_zero_pose(tmp_path):
    # MuJoCo's semantics: body2's anchor is where body1's is at the zero pose. With the bodies
    # placed in a closed pose of the four-bar (crank at 0.3 rad), the zero pose closes the
    # loop and is kept as the reference; the anchor on the rocker gets a frame of its own
    q = noc.chain_from_mjcf(FOURBAR).complete([0.3], fourbar.guess(0.3))

    def quat(angle):  # about y, MuJoCo's order w x y z
        return f'quat="{float(np.cos(angle / 2))!r} 0 {float(np.sin(angle / 2))!r} 0"'

    text = FOURBAR.read_text().replace(
        '<connect name="loop" site1="coupler_tip" site2="rocker_tip"/>',
        '<connect body1="l_coupler" body2="l_rocker" anchor="1.2 0 0"/>')
    text = text.replace('<body name="l_crank">', f'<body name="l_crank" {quat(q[0])}>')
    text = text.replace('pos="0.4 0 0">', f'pos="0.4 0 0" {quat(q[1])}>')
    text = text.replace('pos="1.0 0 0">', f'pos="1.0 0 0" {quat(q[2])}>')
    path = tmp_path / "anchor.xml"
    path.write_text(text)
    model, closures, _ = read_mjcf(path)
    assert [(c.frame1, c.frame2) for c in closures] == [("coupler_tip", "mjcf_connect_0_2")]
    frame = model.frames[model.getFrameId("mjcf_connect_0_2")]
    assert frame.placement.translation == pytest.approx([0.8, 0.0, 0.0], abs=1e-12)
    chain = noc.chain_from_mjcf(path)
    assert np.array_equal(chain.q_reference, np.zeros(3))
    assert np.linalg.norm(chain.residual(chain.q_reference)) < 1e-15


def test_gravity_and_actuated_override(tmp_path):
    path = tmp_path / "g.xml"
    path.write_text(FOURBAR.read_text().replace('gravity="0 0 -9.81"', 'gravity="0 0 -1.62"'))
    chain = noc.chain_from_mjcf(path, ["rocker"])
    assert chain.actuated == ("rocker",)
    assert chain.model.gravity.linear == pytest.approx([0.0, 0.0, -1.62], abs=0)
    assert noc.chain_from_mjcf(path, gravity=(0, 0, 0)).model.gravity.linear.any() == 0


def edit(tmp_path, old, new):
    text = FOURBAR.read_text()
    assert old in text
    path = tmp_path / "bad.xml"
    path.write_text(text.replace(old, new, 1))
    return path


BAD = [
    ('pos="0.4 0 0"', 'pos="0.4 nan 0"', "<body l_coupler> pos='0.4 nan 0' is not finite"),
    ('pos="0.4 0 0"', 'pos="0.4 1_0 0"', "is not a list of numbers"),
    ('mass="2.0"', 'mass="-2.0"', "mass='-2.0' is negative"),
    ('diaginertia="1e-4 0.24 0.24"', 'diaginertia="1e-4 -0.24 0.24"', "is negative"),
    ('mass="2.0"', 'mass="inf"', "is not finite"),
    ('site2="rocker_tip"', 'site2="coupler_tip"', "closes no loop"),
    ('<motor name="crank_motor" joint="crank" gear="1"/>', "", "no <actuator> element drives"),
    ('<motor name="crank_motor" joint="crank" gear="1"/>', '<motor name="m" site="rocker_tip"/>',
     "<actuator> motor m: drives no joint"),
    ("<worldbody>", '<include file="other.xml"/><worldbody>', "<include file='other.xml'> is not"),
    ("<mujoco", "<!DOCTYPE m [<!ENTITY a 'x'>]><mujoco", "forbidden XML construct"),
    ("</worldbody>", "</worldbody></mujoco><x>", "malformed XML"),
]


@pytest.mark.parametrize("old, new, message", BAD)
def test_bad_mjcf_files_name_the_file_and_the_element(tmp_path, old, new, message):
    path = edit(tmp_path, old, new)
    with pytest.raises(noc.InvalidFile) as info:
        noc.chain_from_mjcf(path)
    assert type(info.value) is noc.InvalidFile
    assert info.value.path == str(path) and str(path) in str(info.value)
    assert message in info.value.reason


def test_bad_files_give_the_line(tmp_path):
    path = edit(tmp_path, 'mass="2.0"', 'mass="-2.0"')
    with pytest.raises(noc.InvalidFile) as info:
        noc.chain_from_mjcf(path)
    assert info.value.line == FOURBAR.read_text().splitlines().index(
        next(x for x in FOURBAR.read_text().splitlines() if 'mass="2.0"' in x)) + 1


def test_other_bad_mjcf_files(tmp_path):
    with pytest.raises(noc.InvalidFile, match="no such file"):
        noc.chain_from_mjcf(tmp_path / "none.xml")
    (tmp_path / "robot.urdf").write_text("<robot name='r'/>")
    with pytest.raises(noc.InvalidFile,
                       match="not an MJCF file: the root element is <robot>, not <mujoco>"):
        noc.chain_from_mjcf(tmp_path / "robot.urdf")
    with pytest.raises(noc.UnknownName, match='"cranck" is not a joint name'):
        noc.chain_from_mjcf(FOURBAR, ["cranck"])


def test_an_actuator_on_a_composite_joint_is_refused(tmp_path):
    path = edit(tmp_path, '<joint name="crank" type="hinge" axis="0 1 0"/>',
                '<joint name="crank" type="hinge" axis="0 1 0"/>'
                '<joint name="crank_z" type="hinge" axis="0 0 1"/>')
    with pytest.raises(noc.InvalidFile) as info:
        noc.chain_from_mjcf(path)
    assert '<actuator> joint[0]: "crank" is not a joint of the model' in info.value.reason
    assert "Composite_crank" in info.value.reason


def test_the_committed_psp3_mjcf_loads_unchanged_and_gives_the_psp3_forces():
    # robots/psp3/psp3.xml: three hinges and a slide in one body (a Pinocchio composite
    # joint), two site connects, three motors, a zero pose that the loader assembles
    chain = noc.chain_from_mjcf(ROOT / "robots" / "psp3" / "psp3.xml")
    assert chain.actuated == ("a1", "a2", "a3") and chain.nc == 6
    assert np.linalg.norm(chain.residual(chain.q_reference)) < 1e-14
    motion = aggressive().sample(11)
    tau = noc.inverse_dynamics(chain, motion.a, motion.da, motion.dda)
    tau_ref = noc.inverse_dynamics(Psp3().chain("spherical"), motion.a, motion.da, motion.dda)
    assert np.abs(tau - tau_ref).max() <= 1e-12 * np.abs(tau_ref).max()
    assert noc.check_constraint_dynamics(chain, motion.a, motion.da, motion.dda).ok(1e-9)


def test_the_closure_keeps_the_site_the_file_names(tmp_path):
    # two sites at the same place: the connect's own site names the closure frame
    text = FOURBAR.read_text()
    assert 'name="coupler_tip"' in text and 'site1="coupler_tip"' in text
    line = next(x for x in text.splitlines() if 'name="coupler_tip"' in x)
    twin = line.replace('name="coupler_tip"', 'name="coupler_pin"')
    text = text.replace(line, twin + "\n" + line).replace('site1="coupler_tip"',
                                                           'site1="coupler_pin"')
    path = tmp_path / "twin.xml"
    path.write_text(text)
    chain = noc.chain_from_mjcf(path)
    assert chain.closures[0].frame1 == "coupler_pin"
    assert noc.chain_from_mjcf(FOURBAR).closures[0].frame1 == "coupler_tip"
