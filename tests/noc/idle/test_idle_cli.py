"""``noc info`` lists the idle coordinates with their joints and says when a robot is redundantly
actuated; ``noc inverse-dynamics`` computes such robots. The robot is a planar five-bar whose
second distal link is a rod with two ball ends (a ball of three revolutes at its elbow and a
point closure at the tip), written here as a URDF and an example-parallel-robots YAML whose
zero pose closes the loop.
"""

import numpy as np
import pytest
from common import DATA

import noc
from noc.cli import main

LINK = ('<link name="{name}"><inertial><origin xyz="{c}"/><mass value="{m}"/>'
        '<inertia ixx="{i[0]}" ixy="{i[3]}" ixz="0" iyy="{i[1]}" iyz="0" izz="{i[2]}"/>'
        '</inertial></link>')
JOINT = ('<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
         '<origin xyz="{xyz}"/><axis xyz="{axis}"/>'
         '<limit lower="-3" upper="3" effort="10" velocity="10"/></joint>')
FIXED = ('<joint name="{name}" type="fixed"><parent link="{parent}"/><child link="{child}"/>'
         '<origin xyz="{xyz}"/></joint>')


def urdf() -> str:
    """Cranks up from O1 = (0, 0, 0) and O2 = (1, 0, 0); the two links meet at P = (.5, 0, 1.1)."""
    links = [LINK.format(name="ground", c="0 0 0", m=1.0, i=(1, 1, 1, 0)),
             LINK.format(name="l_crank1", c="0 0 0.3", m=1.0, i=(0.03, 0.03, 2e-4, 0)),
             LINK.format(name="l_crank2", c="0 0 0.3", m=1.2, i=(0.04, 0.04, 2e-4, 0)),
             LINK.format(name="l_distal1", c="0.25 0 0.25", m=1.4, i=(0.05, 0.07, 0.03, 1e-3)),
             LINK.format(name="l_bx", c="0 0 0", m=0.001, i=(1e-6, 1e-6, 1e-6, 0)),
             LINK.format(name="l_by", c="0 0 0", m=0.001, i=(1e-6, 1e-6, 1e-6, 0)),
             LINK.format(name="rod", c="-0.2 0.02 0.25", m=0.9, i=(0.05, 0.03, 0.06, 2e-3)),
             '<link name="closedloop1_A"/>', '<link name="closedloop1_B"/>']
    joints = [JOINT.format(name="crank1", parent="ground", child="l_crank1", xyz="0 0 0",
                           axis="0 1 0"),
              JOINT.format(name="crank2", parent="ground", child="l_crank2", xyz="1 0 0",
                           axis="0 1 0"),
              JOINT.format(name="elbow1", parent="l_crank1", child="l_distal1", xyz="0 0 0.6",
                           axis="0 1 0"),
              JOINT.format(name="ball_x", parent="l_crank2", child="l_bx", xyz="0 0 0.6",
                           axis="1 0 0"),
              JOINT.format(name="ball_y", parent="l_bx", child="l_by", xyz="0 0 0",
                           axis="0 1 0"),
              JOINT.format(name="ball_z", parent="l_by", child="rod", xyz="0 0 0",
                           axis="0 0 1"),
              FIXED.format(name="tip_a", parent="l_distal1", child="closedloop1_A",
                           xyz="0.5 0 0.5"),
              FIXED.format(name="tip_b", parent="rod", child="closedloop1_B",
                           xyz="-0.5 0 0.5")]
    return ('<?xml version="1.0"?>\n<robot name="fivebar_rod">\n  '
            + "\n  ".join(links + joints) + "\n</robot>\n")


YAML = """closed_loop: [['closedloop1_A', 'closedloop1_B']]
type: ['3d']
name_mot: ['crank1', 'crank2']
"""


@pytest.fixture
def robot(tmp_path):
    (tmp_path / "robot.urdf").write_text(urdf())
    (tmp_path / "robot.yaml").write_text(YAML)
    return ["--urdf", str(tmp_path / "robot.urdf"), "--closures", str(tmp_path / "robot.yaml")]


def test_the_loaded_robot_has_one_idle_spin(robot):
    chain = noc.chain_from_urdf(robot[1], closures=robot[3])
    assert (chain.dof, chain.na, len(chain.idle)) == (3, 2, 1)
    assert chain.idle[0].name == "spin of rod about its line ball_z--closedloop1_B"


def test_info_lists_the_idle_coordinates(robot, capsys):
    status = main(["info", *robot])
    out, err = capsys.readouterr()
    assert status == 0 and err == ""
    assert "degrees of freedom at the reference pose: 3 (nv 6 - rank 3 of the 3 closure " \
           "rows)" in out
    assert "idle coordinates: 1 (free spins with no force on them" in out
    assert "    1  spin of rod about its line ball_z--closedloop1_B (joints ball_x, ball_z)" \
        in out or "    1  spin of rod about its line ball_z--closedloop1_B (joints ball_x, " \
        "ball_y, ball_z)" in out
    assert "redundantly actuated" not in out


def test_info_says_redundantly_actuated(capsys):
    epr = DATA / "loaders" / "fourbar_epr"
    status = main(["info", "--urdf", str(epr / "robot.urdf"), "--closures",
                   str(epr / "robot.yaml"), "--actuated", "crank,rocker"])
    out, err = capsys.readouterr()
    assert status == 0 and err == ""
    assert "redundantly actuated: 1 internal-force direction(s)" in out
    assert "idle coordinates" not in out


def test_a_pendulum_is_refused_on_the_command_line(robot, tmp_path, capsys):
    text = urdf().replace(
        "</robot>", LINK.format(name="bob", c="0 0 -0.3", m=0.5, i=(0.01, 0.01, 0.002, 0))
        + JOINT.format(name="swing", parent="l_distal1", child="bob", xyz="0.25 0 0.25",
                       axis="0 1 0") + "\n</robot>")
    (tmp_path / "robot.urdf").write_text(text)
    status = main(["info", *robot])
    out, err = capsys.readouterr()
    assert status == 2 and len(err.strip().splitlines()) == 1
    assert "not an idle spin" in err and "swing" in err


def test_inverse_dynamics_of_the_idle_robot(robot, tmp_path, capsys):
    chain = noc.chain_from_urdf(robot[1], closures=robot[3])
    t = np.linspace(0.0, 1.0, 21)
    q0 = chain.qa_of(chain.q_reference)
    qa = q0 + 0.1 * np.column_stack([np.sin(t), np.sin(2 * t)])
    dqa = 0.1 * np.column_stack([np.cos(t), 2 * np.cos(2 * t)])
    ddqa = -0.1 * np.column_stack([np.sin(t), 4 * np.sin(2 * t)])
    assert noc.check_constraint_dynamics(chain, qa, dqa, ddqa).ok()
