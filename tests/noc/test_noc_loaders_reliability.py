"""noc.read_urdf and chain_from_urdf refuse non-physical inertials and oversized files.

The committed 3-PSP URDFs are modified in a temporary directory: a mass of nan, inf or -1, bad
inertias; Pinocchio's URDF parser would drop such an inertial (a message on stderr only) or
accept a negative mass. A 3000-link chain is generated here: it must be refused before Pinocchio
builds anything (its pin.Data alone would take about 64 nv^3 bytes).
"""


import numpy as np
import pinocchio as pin
import pytest
from common import ROOT

import noc
import noc.loaders as loaders
from psp3_pin import Psp3

URDF_DIR = ROOT / "urdf"
SPHERICAL = URDF_DIR / "psp3_spherical_cut.urdf"
SLIDER_MASS = '<mass value="0.5"/>'  # the first one is slider1's
PLATFORM_INERTIA = 'ixx="0.005655" ixy="0.0" ixz="0.0" iyy="0.005655" iyz="0.0" izz="0.01131"'


def line_of(text, snippet):
    """The 1-based line of the first occurrence of snippet."""
    return text[:text.index(snippet)].count("\n") + 1


def modified(tmp_path, old, new, source=SPHERICAL):
    text = source.read_text()
    assert old in text
    path = tmp_path / source.name
    path.write_text(text.replace(old, new, 1))
    return path, line_of(text, old)


def refused(call, *args):
    with pytest.raises(noc.InvalidFile) as info:
        call(*args)
    assert type(info.value) is noc.InvalidFile
    return info.value


# ------------------------------------------------------------------ masses


@pytest.mark.parametrize("value, says", [("nan", "not finite"), ("inf", "not finite"),
                                         ("-inf", "not finite"), ("-1", "negative"),
                                         ("-1e-12", "negative"), ("0.5kg", "not a number"),
                                         (" 0.5 ", "not a number"), ("0_5", "not a number")])
def test_a_bad_mass_is_refused_naming_file_link_and_line(tmp_path, value, says):
    path, line = modified(tmp_path, SLIDER_MASS, f'<mass value="{value}"/>')
    for err in (refused(noc.read_urdf, path), refused(noc.chain_from_urdf, path, ["a1"])):
        assert err.path == str(path) and err.line == line
        assert 'link "slider1"' in err.reason and says in err.reason
        assert str(err).startswith(f"{path}:{line}: ")


def test_a_missing_mass_is_refused(tmp_path):
    path, line = modified(tmp_path, SLIDER_MASS, "<mass/>")
    err = refused(noc.read_urdf, path)
    assert err.line == line and 'link "slider1"' in err.reason and "no value" in err.reason
    path, _ = modified(tmp_path, SLIDER_MASS, "")
    err = refused(noc.read_urdf, path)
    assert 'link "slider1"' in err.reason and "no <mass>" in err.reason


def test_the_valid_file_is_unchanged_and_its_masses_are_pinocchios(tmp_path):
    path, _ = modified(tmp_path, SLIDER_MASS, SLIDER_MASS)  # the same text
    model, text = noc.read_urdf(path)
    assert text == SPHERICAL.read_text()
    masses = {model.names[j]: model.inertias[j].mass for j in range(model.njoints)}
    assert masses == {"universe": 0.0, "a1": 0.5, "theta1": 0.0, "phi1": 0.0, "lambda1": 0.0,
                      "b1": 1.0, "b2": 0.0, "b3": 0.0, "a2": 0.5, "a3": 0.5}
    chain = noc.chain_from_urdf(path, ["a1", "a2", "a3"],
                                q_reference=Psp3().configuration(np.full(3, 0.5)))
    tau = noc.inverse_dynamics(chain, np.full(3, 0.5), np.zeros(3), np.zeros(3))
    assert tau == pytest.approx([8.175] * 3, rel=1e-9)  # (0.5 + 1.0 / 3) 9.81 [N]


@pytest.mark.parametrize("cut", ["spherical", "platform", "floating"])
def test_every_committed_urdf_passes_the_checks(cut):
    model, _ = noc.read_urdf(URDF_DIR / f"psp3_{cut}_cut.urdf")
    assert sum(model.inertias[j].mass for j in range(model.njoints)) == pytest.approx(
        2.5, rel=1e-12)  # 3 sliders of 0.5 kg and a 1 kg platform


def test_zero_mass_is_a_massless_link(tmp_path):
    path, _ = modified(tmp_path, SLIDER_MASS, '<mass value="0"/>')
    model, _ = noc.read_urdf(path)
    assert model.inertias[model.getJointId("a1")].mass == 0.0
    assert sum(model.inertias[j].mass for j in range(model.njoints)) == pytest.approx(
        2.0, rel=1e-12)


# ------------------------------------------------------------------ inertias


@pytest.mark.parametrize("inertia, says", [
    ('ixx="nan" ixy="0.0" ixz="0.0" iyy="0.005655" iyz="0.0" izz="0.01131"', "not finite"),
    ('ixx="0.005655" ixy="0.0" ixz="0.0" iyy="0.005655" iyz="inf" izz="0.01131"', "not finite"),
    ('ixx="0.005655" ixy="0.0" ixz="0.0" iyy="0.005655" izz="0.01131"', "no iyz"),
    ('ixx="-0.005655" ixy="0.0" ixz="0.0" iyy="0.005655" iyz="0.0" izz="0.01131"',
     "not positive semi-definite"),
    ('ixx="0.005655" ixy="0.01" ixz="0.0" iyy="0.005655" iyz="0.0" izz="0.01131"',
     "not positive semi-definite"),
    ('ixx="0.005655" ixy="0.0" ixz="0.0" iyy="0.005655" iyz="0.0" izz="0.0114"',
     "triangle inequality"),
    ('ixx="0.01" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"',
     "triangle inequality"),
])
def test_a_non_physical_inertia_is_refused_naming_file_link_and_line(tmp_path, inertia, says):
    path, line = modified(tmp_path, PLATFORM_INERTIA, inertia)
    err = refused(noc.read_urdf, path)
    assert err.path == str(path) and err.line == line
    assert 'link "platform"' in err.reason and says in err.reason


def test_a_flat_disc_at_the_triangle_equality_is_accepted(tmp_path):
    # the platform of the file is a flat disc: izz = ixx + iyy exactly (and rounded files
    # within INERTIA_RTOL of the trace pass as well)
    path, _ = modified(tmp_path, PLATFORM_INERTIA,
                       'ixx="0.005655" ixy="0.0" ixz="0.0" iyy="0.005655" iyz="0.0" '
                       'izz="0.01131001"')
    model, _ = noc.read_urdf(path)
    assert model.inertias[model.getJointId("b1")].inertia[2, 2] == pytest.approx(0.01131001,
                                                                                  rel=1e-12)


def test_a_non_finite_inertial_origin_is_refused(tmp_path):
    text = SPHERICAL.read_text()
    i = text.index(PLATFORM_INERTIA)
    origin = '<origin rpy="0 0 0" xyz="0 0 0"/>'
    j = text.rindex(origin, 0, i)
    path = tmp_path / "origin.urdf"
    path.write_text(text[:j] + '<origin rpy="0 0 0" xyz="0 nan 0"/>' + text[j + len(origin):])
    err = refused(noc.read_urdf, path)
    assert 'link "platform"' in err.reason and "xyz" in err.reason
    assert err.line == text[:j].count("\n") + 1


# ------------------------------------------------------------------ what Pinocchio built


def test_an_inertial_that_pinocchio_drops_is_reported(tmp_path, monkeypatch):
    # stand in for the URDF parser dropping slider1's inertial (as it does for a mass it
    # cannot read): the model then has 0 kg where the file has 0.5 kg
    build = pin.buildModelFromXML

    def dropping(text, *args):
        model = build(text, *args)
        model.inertias[model.getJointId("a1")] = pin.Inertia.Zero()
        return model

    monkeypatch.setattr(loaders.pin, "buildModelFromXML", dropping)
    err = refused(noc.read_urdf, SPHERICAL)
    assert 'joint "a1" carries 0 kg' in err.reason and "'slider1'" in err.reason
    assert "0.5 kg in the file" in err.reason and "dropped" in err.reason
    assert err.line == line_of(SPHERICAL.read_text(), '<link name="slider1">')


def test_a_link_that_pinocchio_drops_is_reported(monkeypatch):
    build = pin.buildModelFromXML

    def renaming(text, *args):  # the platform's body frame is missing from the model
        return build(text.replace('link name="platform"', 'link name="platform_x"')
                     .replace('link="platform"', 'link="platform_x"'), *args)

    monkeypatch.setattr(loaders.pin, "buildModelFromXML", renaming)
    err = refused(noc.read_urdf, SPHERICAL)
    assert 'Pinocchio dropped link "platform" (mass 1 kg)' in err.reason


def test_a_memory_error_of_pinocchio_is_an_invalid_file(monkeypatch):
    def exhausted(*args):
        raise MemoryError

    monkeypatch.setattr(loaders.pin, "buildModelFromXML", exhausted)
    err = refused(noc.read_urdf, SPHERICAL)
    assert "out of memory" in err.reason and err.path == str(SPHERICAL)


def test_a_memory_error_making_the_chain_is_an_invalid_file(monkeypatch):
    def exhausted(*args, **kwargs):
        raise MemoryError

    monkeypatch.setattr(loaders, "ClosedChain", exhausted)
    err = refused(noc.chain_from_urdf, SPHERICAL, ["a1", "a2", "a3"])
    assert "out of memory" in err.reason and "9 velocity coordinates" in err.reason


# ------------------------------------------------------------------ size


def serial_urdf(n_joints):
    """A serial chain of n_joints revolute joints and n_joints + 1 links of 1 kg."""
    link = ('<link name="l{}"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" '
            'iyy="1" iyz="0" izz="1"/></inertial></link>')
    parts = ['<robot name="serial">', link.format(0)]
    for i in range(1, n_joints + 1):
        parts.append(link.format(i))
        parts.append(f'<joint name="j{i}" type="revolute"><parent link="l{i - 1}"/>'
                     f'<child link="l{i}"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>'
                     '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>')
    parts.append("</robot>")
    return "\n".join(parts)


def test_a_3000_link_urdf_is_refused_before_pinocchio(tmp_path, monkeypatch):
    path = tmp_path / "big.urdf"
    path.write_text(serial_urdf(3000))

    def never(*args):
        raise AssertionError("Pinocchio must not parse a file beyond the limits")

    monkeypatch.setattr(loaders.pin, "buildModelFromXML", never)
    for err in (refused(noc.read_urdf, path), refused(noc.chain_from_urdf, path, ["j1"])):
        # refused in the streaming pass, at the first link beyond the limit (its line)
        assert err.reason == (f"too large: more than {loaders.MAX_BODIES} links; at most "
                              f"{loaders.MAX_BODIES} are accepted (noc.loaders.MAX_BODIES)")
        assert err.path == str(path) and err.line == 2 * loaders.MAX_BODIES + 1  # link l1001


def test_the_joint_limit_is_generous_and_exact():
    assert loaders.MAX_JOINTS >= 1000
    model, _ = noc.read_urdf(serial_urdf(loaders.MAX_JOINTS))
    assert model.njoints == loaders.MAX_JOINTS + 1
    assert sum(model.inertias[j].mass for j in range(model.njoints)) == pytest.approx(
        loaders.MAX_JOINTS + 1, rel=1e-12)
    err = refused(noc.read_urdf, serial_urdf(loaders.MAX_JOINTS + 1))
    assert f"more than {loaders.MAX_BODIES} links" in err.reason


def test_a_chain_too_large_for_pinocchios_data_is_refused_before_making_it(monkeypatch):
    def never(*args, **kwargs):
        raise AssertionError("the chain (and its pin.Data) must not be made")

    monkeypatch.setattr(loaders, "ClosedChain", never)
    err = refused(noc.chain_from_urdf, serial_urdf(loaders.MAX_CHAIN_NV + 1), ["j1"])
    assert f"{loaders.MAX_CHAIN_NV + 1} velocity coordinates" in err.reason
    assert err.path == "<string>"


def test_a_file_beyond_the_byte_limit_is_refused_unread(tmp_path, monkeypatch):
    monkeypatch.setattr(loaders, "MAX_FILE_BYTES", 1000)
    path, _ = modified(tmp_path, SLIDER_MASS, SLIDER_MASS)
    err = refused(noc.read_urdf, path)
    assert f"{path.stat().st_size} bytes" in err.reason and "at most 1000" in err.reason
    err = refused(noc.read_urdf, path.read_text())
    assert "characters" in err.reason
