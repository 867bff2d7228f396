"""chain.closure_row_names: one name per closure row, in the order of phi, Phi and lambda."""

import mechanisms as mm
from common import DATA

import noc
from noc.cli import main

EXPECTED = {
    "revolute": ["force x", "force y", "force z", "moment about n1", "moment about n2"],
    "prismatic": ["force along n1", "force along n2", "moment about n1", "moment about n2",
                  "moment about a"],
    "cylindrical": ["force along n1", "force along n2", "moment about n1", "moment about n2"],
    "universal": ["force x", "force y", "force z", "moment about a x a2"],
    "planar": ["force along a", "moment about n1", "moment about n2"],
    "distance": ["force along p1 - p2"],
    "point": ["force x", "force y", "force z"],
    "frame": ["force x", "force y", "force z", "moment x", "moment y", "moment z"],
}


def test_every_kind_names_its_rows():
    for kind, names in EXPECTED.items():
        a, b = mm.built(kind)
        assert a.closure_row_names == [f"c0 {n}" for n in names]
        assert len(a.closure_row_names) == a.nc == noc.CLOSURE_KINDS[kind]
        assert b.closure_row_names == [f"c0 {n}" for n in EXPECTED["frame"]]


def test_noc_info_names_the_rows(capsys):
    folder = DATA / "loaders" / "fourbar_epr"
    status = main(["info", "--urdf", str(folder / "robot.urdf"), "--closures",
                   str(folder / "robot.yaml")])
    out = capsys.readouterr().out
    assert status == 0
    assert ": 3 rows, rank 2 (force x, force y, force z)" in out
