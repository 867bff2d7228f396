"""Closed chains from URDF files: safe XML parsing and clear errors for bad files."""


import fourbar
import numpy as np
import pytest
from common import ROOT

import noc
from psp3_pin import Psp3

URDF_DIR = ROOT / "urdf"


def test_fourbar_file_gives_the_same_chain(tmp_path):
    path = tmp_path / "fourbar.urdf"
    path.write_text(fourbar.URDF)
    chain = noc.chain_from_urdf(path, ["crank"])
    ref = noc.ClosedChain(fourbar.model(), noc.find_closures(fourbar.model()), ["crank"])
    g = fourbar.guess(0.3)
    args = (np.array([0.3]), np.array([1.0]), np.array([0.5]))
    assert noc.inverse_dynamics(chain, *args, q_guess=g) == pytest.approx(
        noc.inverse_dynamics(ref, *args, q_guess=g), rel=1e-14)
    text_chain = noc.chain_from_urdf(fourbar.URDF, ["crank"])
    assert text_chain.nc == 3


@pytest.mark.parametrize("cut, nc", [("spherical", 6), ("platform", 12), ("floating", 9)])
def test_committed_psp3_urdfs_load_as_closed_chains(cut, nc):
    chain = noc.chain_from_urdf(URDF_DIR / f"psp3_{cut}_cut.urdf", ["a1", "a2", "a3"],
                                q_reference=Psp3().configuration(np.full(3, 0.5), cut))
    assert chain.nc == nc
    tau = noc.inverse_dynamics(chain, np.full(3, 0.5), np.zeros(3), np.zeros(3))
    assert tau == pytest.approx([8.175] * 3, rel=1e-12)  # by Newton from the reference


def test_malformed_xml_names_file_and_line(tmp_path):
    path = tmp_path / "bad.urdf"
    path.write_text('<?xml version="1.0"?>\n<robot name="x">\n  <link name="a">\n</robot>\n')
    with pytest.raises(noc.InvalidFile) as info:
        noc.read_urdf(path)
    assert info.value.line == 4 and str(path) in str(info.value)
    assert f"{path}:4:" in str(info.value)


def test_entity_expansion_and_external_entities_are_refused(tmp_path):
    bomb = ('<?xml version="1.0"?>\n<!DOCTYPE r [<!ENTITY a "aaaaaaaaaa">'
            '<!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;">]>\n<robot name="&b;"/>\n')
    external = ('<?xml version="1.0"?>\n<!DOCTYPE r [<!ENTITY x SYSTEM "http://127.0.0.1:9/x">]>'
                '\n<robot name="&x;"/>\n')
    for text in (bomb, external):
        path = tmp_path / "evil.urdf"
        path.write_text(text)
        with pytest.raises(noc.InvalidFile) as info:
            noc.read_urdf(path)
        assert "forbidden" in str(info.value)


def test_other_bad_files(tmp_path):
    with pytest.raises(noc.InvalidFile, match="no such file"):
        noc.read_urdf(tmp_path / "missing.urdf")
    (tmp_path / "notrobot.urdf").write_text("<sdf version='1.6'/>")
    with pytest.raises(noc.InvalidFile, match="root element"):
        noc.read_urdf(tmp_path / "notrobot.urdf")
    broken = ('<robot name="r"><link name="a"/><joint name="j" type="revolute">'
              '<parent link="a"/><child link="nowhere"/><axis xyz="0 0 1"/>'
              '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>')
    (tmp_path / "broken.urdf").write_text(broken)
    # refused before Pinocchio reads it, with the name and the closest names
    with pytest.raises(noc.InvalidFile,
                       match='<joint j> <child link="nowhere">: no link of that name in the '
                             "file; no link name is close; the link names are: a"):
        noc.read_urdf(tmp_path / "broken.urdf")
    (tmp_path / "badtype.urdf").write_text(broken.replace('link="nowhere"', 'link="b"')
                                           .replace('type="revolute"', 'type="bogus"')
                                           .replace("<link name=\"a\"/>",
                                                    '<link name="a"/><link name="b"/>'))
    with pytest.raises(noc.InvalidFile, match="Pinocchio"):
        noc.read_urdf(tmp_path / "badtype.urdf")
    (tmp_path / "binary.urdf").write_bytes(b"\xff\xfe\x00<robot")
    with pytest.raises(noc.InvalidFile):
        noc.read_urdf(tmp_path / "binary.urdf")
