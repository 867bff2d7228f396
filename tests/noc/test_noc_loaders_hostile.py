"""Hostile robot files, case by case: names, limits, aliases, inertias, messages (issue 27).

The Hypothesis corpus (tests/noc/hostile) mutates the files at random in a guarded
subprocess; here each rule has its exact message, and MuJoCo is asked where it is the judge.
"""

import time

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from common import ROOT, one_line_error

import noc
import noc.cli
from noc import loaders
from noc.errors import MAX_MESSAGE, one_line, shown
from noc.loaders import read_closure_file, read_mjcf

FIVEBAR = ROOT / "robots" / "fivebar"
MJCF = (FIVEBAR / "fivebar.xml").read_text()
URDF = (FIVEBAR / "fivebar.urdf").read_text()


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def refused(load, *args, **kwargs):
    with pytest.raises(noc.InvalidFile) as info:
        load(*args, **kwargs)
    err = info.value
    assert "\n" not in str(err)
    return err


def mujoco_refuses(path):
    try:
        mujoco.MjModel.from_xml_path(str(path))
    except ValueError:
        return True
    return False


def never(*args, **kwargs):
    raise AssertionError("Pinocchio must not parse this file")


# ------------------------------------------------------------------ 1. names


def test_a_connect_to_a_missing_site_is_refused_as_mujoco_refuses_it(tmp_path):
    path = write(tmp_path, "five.xml", MJCF.replace('site2="tip2"', 'site2="nosuchsite"'))
    # Pinocchio's parser alone is not asked here: on such a file it reads past its tables
    # (the joint it reports is garbage, 0 or any number, and repeated loads have crashed)
    assert mujoco_refuses(path)
    err = refused(noc.chain_from_mjcf, path)
    assert err.path == str(path) and err.line == 46
    assert err.reason.startswith('<connect tip> site2="nosuchsite": no site of that name in the '
                                 "file (MuJoCo refuses such a reference)")
    assert "the site names are: tip1, tip2" in err.reason


@pytest.mark.parametrize("old, new, says", [
    ('site1="tip1"', 'site1="tip_1"', '<connect tip> site1="tip_1": no site of that name'
     " in the file (MuJoCo refuses such a reference); the closest site names: tip1"),
    ('joint="theta2"', 'joint="theta3"', '<motor theta2> joint="theta3": no joint of that name'
     " in the file (MuJoCo refuses such a reference); the closest joint names: theta2, theta1"),
    ('<connect name="tip" site1="tip1" site2="tip2"/>',
     '<connect name="tip" body1="distal1" body2="distl2" anchor="0.16 0 0"/>',
     '<connect tip> body2="distl2": no body of that name in the file (MuJoCo refuses such a '
     "reference); the closest body names: distal2, distal1"),
    ('<connect name="tip" site1="tip1" site2="tip2"/>',
     '<weld name="w" body1="distal1" body2="nobody"/>', '<weld w> body2="nobody": no body'),
])
def test_every_reference_is_checked_with_the_closest_names(tmp_path, old, new, says):
    path = write(tmp_path, "five.xml", MJCF.replace(old, new))
    assert mujoco_refuses(path)
    assert refused(read_mjcf, path).reason.startswith(says)


def test_the_other_mjcf_references(tmp_path):
    rich = (ROOT / "tests" / "noc" / "hostile" / "rich.xml").read_text()
    read_mjcf(write(tmp_path, "rich.xml", rich))  # every reference resolves
    for old, new in [('class="arm" type', 'class="arms" type'),
                     ('material="steel"', 'material="stel"'),
                     ('tendon="elbows"', 'tendon="elbow"'), ('objname="tip1"', 'objname="t1"'),
                     ('target="effector"', 'target="efector"'),
                     ('<joint joint="elbow1"', '<joint joint="elbow9"'),
                     ('actuator="theta1"', 'actuator="theta9"')]:
        assert rich.count(old) == 1, old
        path = write(tmp_path, "bad.xml", rich.replace(old, new))
        attr = new.split("=")[0].split()[-1]
        assert mujoco_refuses(path), old
        assert f'{attr}="{new.split(chr(34))[1]}": no ' in refused(read_mjcf, path).reason


def test_a_mesh_named_after_its_file_is_found(tmp_path):
    # MuJoCo names a mesh without a name after its file: a geom may use that name
    text = MJCF.replace("<worldbody>", '<asset><mesh file="parts/arm.stl"/></asset><worldbody>')
    text = text.replace('<geom name="proximal1" type="capsule" size="0.006" '
                        'fromto="0 0 0 0.12 0 0"', '<geom name="proximal1" type="mesh" mesh="arm"')
    read_mjcf(write(tmp_path, "mesh.xml", text))
    err = refused(read_mjcf, write(tmp_path, "bad.xml", text.replace('mesh="arm"', 'mesh="am"')))
    assert 'mesh="am": no mesh of that name in the file' in err.reason and "arm" in err.reason


def test_transmission_joints_are_not_counted_as_joints(monkeypatch):
    text = URDF.replace("</robot>", '<transmission name="t"><joint name="theta1"/>'
                        '</transmission></robot>')
    n = URDF.count("<joint ")
    monkeypatch.setattr(loaders, "MAX_JOINTS", n)
    noc.read_urdf(text)
    monkeypatch.setattr(loaders, "MAX_JOINTS", n - 1)
    assert f"more than {n - 1} joints" in refused(noc.read_urdf, text).reason


@pytest.mark.parametrize("old, new, kind", [
    ('site name="tip2"', 'site name="tip1"', "site"),
    ('joint name="elbow2"', 'joint name="elbow1"', "joint"),
    ('body name="distal2"', 'body name="distal1"', "body"),
])
def test_a_repeated_mjcf_name_is_refused_as_mujoco_refuses_it(tmp_path, old, new, kind):
    path = write(tmp_path, "dup.xml", MJCF.replace(old, new))
    assert mujoco_refuses(path)
    name = new.split('"')[1]
    err = refused(read_mjcf, path)
    assert err.reason.startswith(f'two {kind}s are named "{name}" (lines ')
    # a geom may share a site's name: names are unique within a kind only
    read_mjcf(write(tmp_path, "ok.xml", MJCF.replace('geom name="distal2"',
                                                       'geom name="tip1"')))


def test_a_repeated_urdf_name_is_refused():
    text = URDF.replace('<link name="distal2"', '<link name="distal1"', 1)
    assert 'two links are named "distal1"' in refused(noc.read_urdf, text).reason


@pytest.mark.parametrize("tag, attrs", [("frame", 'pos="0 0 0.01"'),
                                        ("replicate", 'count="2" euler="0 0 90"')])
def test_elements_whose_bodies_pinocchio_drops_are_refused(tmp_path, tag, attrs):
    # Pinocchio 4.1 drops the bodies inside them (MuJoCo reads them): another mechanism
    text = MJCF.replace('<body name="effector" pos="0.16 0 0">',
                        f'<{tag} {attrs}><body name="effector" pos="0.16 0 0">', 1)
    text = text.replace("</body>\n        </body>\n      </body>",
                        f"</body></{tag}>\n        </body>\n      </body>", 1)
    path = write(tmp_path, f"{tag}.xml", text)
    assert not mujoco_refuses(path)
    model = pin.buildModelFromMJCF(str(path))
    assert not model.existFrame("effector")  # dropped, with its 0.03 kg
    err = refused(read_mjcf, path)
    assert err.reason.startswith(f"<{tag}> is not supported: Pinocchio 4.1's MJCF parser drops "
                                 "what is inside it")


def test_an_equality_pinocchio_ignores_is_refused(tmp_path):
    # (an <equality><joint> is read as a joint coupling: tests/noc/loaders)
    text = MJCF.replace("</equality>", '<flex flex="skin"/></equality>')
    err = refused(read_mjcf, write(tmp_path, "j.xml", text))
    assert "<flex> in <equality> is not supported" in err.reason


@pytest.mark.parametrize("old, new, says", [
    ('<parent link="proximal1"/>', '<parent link="proximal_1"/>',
     '<parent link="proximal_1">: no link of that name in the file; the closest link names: '
     "proximal1"),
    ('<child link="distal2"/>', '<child link="distal1"/>', 'link "distal1" is already the '
     "child of another joint; a URDF is a tree (write a loop as a closure)"),
])
def test_urdf_links_are_checked_before_pinocchio(tmp_path, old, new, says, monkeypatch):
    assert old in URDF
    monkeypatch.setattr(loaders.pin, "buildModelFromXML", never)
    assert says in refused(noc.read_urdf, URDF.replace(old, new)).reason


def test_urdf_mimic_transmission_and_loops(tmp_path):
    base = ('<robot name="r"><link name="a"/><link name="b"/><link name="c"/>'
            '<joint name="j1" type="revolute"><parent link="a"/><child link="b"/>'
            '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>MIMIC'
            '</joint><joint name="j2" type="fixed"><parent link="b"/><child link="c"/></joint>'
            "EXTRA</robot>")
    text = base.replace("MIMIC", '<mimic joint="j3"/>').replace("EXTRA", "")
    assert 'mimic joint="j3">: no joint of that name' in refused(noc.read_urdf, text).reason
    text = base.replace("MIMIC", "").replace(
        "EXTRA", '<transmission name="t"><joint name="j9"/></transmission>')
    assert '<joint name="j9">: no joint of that name' in refused(noc.read_urdf, text).reason
    loop = base.replace("MIMIC", "").replace(
        "EXTRA", '<joint name="j3" type="fixed"><parent link="c"/><child link="a"/></joint>')
    assert "do not form one tree: no root link (a loop)" in refused(noc.read_urdf, loop).reason


# ------------------------------------------------------------------ 2./3. limits


def nested_bodies(depth, joints=0):
    body = ('<body name="b{k}" pos="0 0 0.01">{joint}'
            '<inertial pos="0 0 0" mass="0.1" diaginertia="1e-4 1e-4 1e-4"/>')
    parts = [body.format(k=k, joint=f'<joint name="j{k}"/>' if k < joints else "")
             for k in range(depth)]
    return "<mujoco><worldbody>" + "".join(parts) + "</body>" * depth + "</worldbody></mujoco>"


def test_the_depth_limit_is_exact_and_checked_while_parsing(tmp_path, monkeypatch):
    # <mujoco>, <worldbody>, the bodies and the last one's <inertial>: MAX_DEPTH - 3 bodies
    deepest = loaders.MAX_DEPTH - 3
    model, _, _ = read_mjcf(write(tmp_path, "ok.xml", nested_bodies(deepest)))
    # the bodies, and noc_mjcf_root: the placed top-level body wrapped for Pinocchio's parser
    assert len([f for f in model.frames if f.type == pin.FrameType.BODY]) == deepest + 1
    assert "too deep" in refused(read_mjcf, write(tmp_path, "no.xml",
                                                  nested_bodies(deepest + 1))).reason
    monkeypatch.setattr(loaders.pin, "buildModelAndConstraintsFromMJCF", never)
    path = write(tmp_path, "deep.xml", nested_bodies(20_000))  # Pinocchio crashes on it
    t = time.perf_counter()
    err = refused(read_mjcf, path)
    assert time.perf_counter() - t < 1.0
    assert err.reason == (f"too deep: elements nested more than {loaders.MAX_DEPTH} levels (at "
                          f"<inertial>); at most {loaders.MAX_DEPTH} are accepted "
                          "(noc.loaders.MAX_DEPTH)")
    assert err.line == 1


def test_urdf_tree_depth_is_measured_without_recursion(monkeypatch):
    link = '<link name="l{}"/>'
    joint = ('<joint name="j{0}" type="fixed"><parent link="l{1}"/><child link="l{0}"/>'
             "</joint>")
    n = loaders.MAX_DEPTH + 1
    # written leaf first, so that a naive walk meets every link before its parent
    parts = [joint.format(k, k - 1) for k in range(n, 0, -1)]
    text = ('<robot name="deep">' + "".join(link.format(k) for k in range(n + 1))
            + "".join(parts) + "</robot>")
    monkeypatch.setattr(loaders, "MAX_BODIES", n + 1)
    monkeypatch.setattr(loaders, "MAX_JOINTS", n)
    monkeypatch.setattr(loaders.pin, "buildModelFromXML", never)
    err = refused(noc.read_urdf, text)
    assert err.reason == (f"too deep: a chain of {n} joints from the root link; at most "
                          f"{loaders.MAX_DEPTH} are accepted (noc.loaders.MAX_DEPTH)")


def test_mjcf_coordinates_are_counted_before_pinocchio(tmp_path, monkeypatch):
    n = loaders.MAX_CHAIN_NV + 1
    path = write(tmp_path, "many.xml", nested_bodies(n, joints=n))
    monkeypatch.setattr(loaders.pin, "buildModelAndConstraintsFromMJCF", never)
    err = refused(read_mjcf, path)
    assert err.reason.startswith(f"too large: its joints have {n} velocity coordinates; at most "
                                 f"{loaders.MAX_CHAIN_NV} are accepted")
    ball = MJCF.replace('<joint name="elbow1" type="hinge" axis="0 -1 0"/>',
                        '<joint name="elbow1" type="ball"/>')
    monkeypatch.setattr(loaders, "MAX_CHAIN_NV", 5)
    assert "its joints have 6 velocity coordinates" in refused(
        read_mjcf, write(tmp_path, "ball.xml", ball)).reason


def test_the_counts_are_refused_where_they_pass(tmp_path, monkeypatch):
    monkeypatch.setattr(loaders, "MAX_BODIES", 4)
    err = refused(read_mjcf, write(tmp_path, "f.xml", MJCF))
    assert err.reason == ("too large: more than 4 bodies; at most 4 are accepted "
                          "(noc.loaders.MAX_BODIES)") and err.line == 32  # the fifth body
    monkeypatch.setattr(loaders, "MAX_BODIES", 1001)
    monkeypatch.setattr(loaders, "MAX_ELEMENTS", 10)
    assert "more than 10 XML elements" in refused(read_mjcf, tmp_path / "f.xml").reason
    monkeypatch.setattr(loaders, "MAX_ELEMENTS", 200_000)
    monkeypatch.setattr(loaders, "MAX_CLOSURES", 0)
    assert refused(read_mjcf, tmp_path / "f.xml").reason == (
        "too many closures: 1 <connect>, <weld> and <joint>; at most 0 are accepted "
        "(noc.loaders.MAX_CLOSURES)")
    yaml = write(tmp_path, "c.yaml", (FIVEBAR / "fivebar.yaml").read_text())
    assert "closed_loop has 1 pairs; at most 0" in refused(read_closure_file, yaml).reason


def test_the_coordinate_limit_is_exact(tmp_path, monkeypatch):
    # (the real limit's largest admitted file, 200 hinges, takes 0.26 GB: benchmarks/hostile.py)
    monkeypatch.setattr(loaders, "MAX_CHAIN_NV", 20)
    model, _, _ = read_mjcf(write(tmp_path, "20.xml", nested_bodies(20, joints=20)))
    assert model.nv == 20
    err = refused(read_mjcf, write(tmp_path, "21.xml", nested_bodies(21, joints=21)))
    assert "its joints have 21 velocity coordinates; at most 20" in err.reason


# ------------------------------------------------------------------ 4. YAML and messages


def test_a_billion_laughs_closure_file_is_refused_in_milliseconds(tmp_path):
    lines = ['a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    for prev, k in zip("abcdefgh", "bcdefghi", strict=True):
        lines.append(f"{k}: &{k} [" + ",".join([f"*{prev}"] * 9) + "]")
    lines.append("closed_loop: *i")
    path = write(tmp_path, "lol.yaml", "\n".join(lines) + "\n")
    t = time.perf_counter()
    err = refused(read_closure_file, path)
    assert time.perf_counter() - t < 0.1
    assert err.reason.startswith(f"refused: more than {loaders.MAX_YAML_NODES} values once its "
                                 "aliases are expanded (noc.loaders.MAX_YAML_NODES)")
    assert err.line == 5  # the alias that passed the limit (9^5 values)


def test_aliases_within_the_limit_still_work(tmp_path):
    text = ("closed_loop: [&p [tip1, tip2], *p]\ntype: [&t 3d, *t]\n"
            "name_mot: [theta1, theta2]\n")
    closures = read_closure_file(write(tmp_path, "ok.yaml", text)).closures
    assert [(c.frame1, c.frame2, c.kind) for c in closures] == [("tip1", "tip2", "point")] * 2


def test_deep_yaml_is_refused_without_recursion(tmp_path):
    path = write(tmp_path, "deep.yaml", "closed_loop: " + "[" * 100_000 + "]" * 100_000)
    assert "nested more than 20 levels" in refused(read_closure_file, path).reason


def test_values_shown_in_messages_are_bounded():
    assert len(shown("x" * 10**6)) <= 80 and shown("tip2") == "'tip2'"
    nested = []
    for _ in range(10_000):
        nested = [nested]
    assert shown(nested) == "[[[[...]]]]"
    assert len(one_line("a\nb " * 10**6)) <= MAX_MESSAGE
    with pytest.raises(noc.InvalidChain) as info:
        noc.Closure("f" * 10**6, "g", "point" * 10**5)
    assert len(str(info.value)) < 300


def test_a_megabyte_name_makes_a_short_error(tmp_path):
    text = (FIVEBAR / "fivebar.yaml").read_text().replace("'tip2'", "'" + "q" * 900_000 + "'")
    err = refused(noc.chain_from_urdf, FIVEBAR / "fivebar.urdf",
                  closures=write(tmp_path, "long.yaml", text))
    assert len(str(err)) < 800 and "characters]" in err.reason


def test_the_cli_caps_every_error_line(tmp_path, capsys):
    # a message that is long by construction (every frame listed): capped where it is printed
    status = noc.cli.main(["info", "--urdf", str(FIVEBAR / "fivebar.urdf"), "--actuated",
                           "x" * 100_000])
    assert status == 2
    line = one_line_error(capsys)
    assert len(line) <= MAX_MESSAGE + 40 and line.startswith("noc info: error: ")


def test_noc_cli_refuses_hostile_files_in_one_line(tmp_path, capsys):
    for path in (write(tmp_path, "deep.xml", nested_bodies(50_000)),
                 write(tmp_path, "site.xml", MJCF.replace('site2="tip2"', 'site2="zz"'))):
        assert noc.cli.main(["info", "--mjcf", str(path)]) == 2
        assert str(path) in one_line_error(capsys)


# ------------------------------------------------------------------ 8. masses and inertias


@pytest.mark.parametrize("inertia, says", [
    ('fullinertia="1e-4 1e-4 1e-4 2e-4 0 0"', "<body proximal1> <inertial> fullinertia: the "
     "inertia matrix is not positive semi-definite (principal moments [-0.0001, 0.0001, 0.0003]"),
    ('fullinertia="1e-4 1e-4 3e-4 0 0 0"', "<body proximal1> <inertial> fullinertia: the "
     "principal moments [0.0001, 0.0001, 0.0003] kg m^2 violate the triangle inequality"),
    ('diaginertia="1e-4 1e-4 3e-4"', "<body proximal1> <inertial> diaginertia: the principal "
     "moments [0.0001, 0.0001, 0.0003] kg m^2 violate the triangle inequality"),
])
def test_mjcf_inertias_are_validated_as_urdf_ones(tmp_path, inertia, says):
    text = MJCF.replace('diaginertia="2.18e-06 7.4e-05 7.218e-05"', inertia, 1)
    path = write(tmp_path, "i.xml", text)
    assert mujoco_refuses(path)
    err = refused(read_mjcf, path)
    assert err.reason.startswith(says) and err.line == 19 and err.path == str(path)


def test_the_urdf_loader_says_the_same_of_the_same_inertia():
    old = URDF[URDF.index("<inertia ", URDF.index('<link name="proximal1"')):]
    old = old[:old.index("/>")]
    new = '<inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="3e-4"'
    err = refused(noc.read_urdf, URDF.replace(old, new))
    assert ('link "proximal1": the principal moments [0.0001, 0.0001, 0.0003] kg m^2 violate '
            "the triangle inequality") in err.reason


# ------------------------------------------------------------------ issue 29


def test_a_static_mjcf_root_body_needs_no_inertia(tmp_path):
    # MuJoCo reads a static body without <inertial>; Pinocchio, under inertiafromgeom="false",
    # does not. The loader gives it a zero one in the copy Pinocchio reads; the file is kept.
    text = MJCF.replace('<inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>', "")
    path = write(tmp_path, "bare.xml", text)
    with pytest.raises(ValueError, match="Cannot get inertia from geom"):
        pin.buildModelFromMJCF(str(path))
    assert not mujoco_refuses(path)
    bare = noc.chain_from_mjcf(path)
    assert path.read_text() == text
    ref = noc.chain_from_mjcf(FIVEBAR / "fivebar.xml")
    t = np.linspace(0, 1, 5)
    qa = np.column_stack([0.1 * np.sin(t), 0.1 * np.cos(t) - 0.1])
    dqa = np.column_stack([0.1 * np.cos(t), -0.1 * np.sin(t)])
    ddqa = -qa - np.array([0.0, 0.1])
    tau, tau_ref = (noc.inverse_dynamics(c, qa, dqa, ddqa) for c in (bare, ref))
    assert np.abs(tau - tau_ref).max() <= 1e-12 * np.abs(tau_ref).max()
    assert noc.check_constraint_dynamics(bare, qa, dqa, ddqa).ok(1e-9)


def test_the_top_level_hint_is_complete(tmp_path):
    # two top-level bodies without inertia, under inertiafromgeom="false": the hint, done
    # exactly as written (nest them in a body with no joint and nothing else), loads
    two = MJCF.replace('<body name="base">', "").replace(
        "    </body>\n  </worldbody>", "  </worldbody>").replace(
        '<inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>', "").replace(
        '<geom name="base_bar"', '<site name="bar"')
    err = refused(read_mjcf, write(tmp_path, "two.xml", two))
    assert 'a <body name="base"> with no joint; it needs no inertia' in err.reason
    fixed = two.replace("<worldbody>", '<worldbody><body name="base">').replace(
        "</worldbody>", "</body></worldbody>")
    chain = noc.chain_from_mjcf(write(tmp_path, "fixed.xml", fixed))
    assert chain.nv == 4 and chain.actuated == ("theta1", "theta2")


def test_a_moving_body_without_inertia_is_told_what_to_write(tmp_path):
    text = MJCF.replace(
        '<inertial pos="0.06 0 0" mass="0.06" diaginertia="2.18e-06 7.4e-05 7.218e-05"/>', "",
        1)
    err = refused(read_mjcf, write(tmp_path, "m.xml", text))
    assert err.reason.startswith('<body proximal1> moves but has no <inertial>, and <compiler '
                                 'inertiafromgeom="false"> takes none from its geoms: give it '
                                 '<inertial pos="..." mass="..." diaginertia="..."/>')


def test_a_urdf_without_closures_says_so_first(tmp_path, capsys):
    path = FIVEBAR / "fivebar.urdf"  # its closure is in fivebar.yaml
    assert noc.cli.main(["info", "--urdf", str(path)]) == 2
    line = one_line_error(capsys)
    assert line.startswith(f"noc info: error: {path}: no closure found: a URDF is a tree")
    assert "--closures robot.yaml" in line and "actuated" in line
    assert noc.cli.main(["info", "--urdf", str(path), "--actuated", "theta1"]) == 2
    line = one_line_error(capsys)
    assert line.startswith(f"noc info: error: {path}: no closure found")
    assert line.index("no closure found") < line.index("underactuated")
    with pytest.raises(noc.MobilityError):  # the type is kept
        noc.chain_from_urdf(path, ["theta1"])


def test_unknown_frames_list_only_the_frames_a_user_can_choose():
    chain = noc.chain_from_mjcf(FIVEBAR / "fivebar.xml")
    assert any(f.name.startswith("noc_com_") for f in chain.model.frames)
    with pytest.raises(noc.UnknownName) as info:
        noc.Closure("tip1", "tip3").frame_ids(chain.model)
    err = info.value
    assert "noc_com_" not in str(err) and all(not v.startswith("noc_com_") for v in err.valid)
    assert str(err) == ('"tip3" is not a frame name of the model; the closest frame names: '
                        "tip2, tip1")
    with pytest.raises(noc.UnknownName) as info:
        noc.Closure("tip1", "zzzzzzz").frame_ids(chain.model)
    assert "noc_com_" not in str(info.value) and "valid frame names: universe" in str(info.value)
