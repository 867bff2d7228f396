"""The closure file's closure kinds: ``type`` beside 3d / 6d, and the axis, axis2, length lists.

Issue 24, item 1 (the file side): every kind of ``noc.CLOSURE_KINDS`` is read, with its axis
given in the pair's first frame; a missing, needless or malformed entry is refused with the
key, the closure and the line. The published example-parallel-robots files still load
unchanged (``NOC_EXAMPLE_PARALLEL_ROBOTS``).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

import noc
from noc.loaders import read_closure_file

HEADER = "closed_loop:\n  - [a1, a2]\n  - [b1, b2]\n  - [c1, c2]\n"


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "robot.yaml"
    path.write_text(text)
    return path


def test_every_kind_is_read_with_its_options(tmp_path):
    text = ("closed_loop: [[p1, p2], [w1, w2], [r1, r2], [s1, s2], [y1, y2], [u1, u2], "
            "[n1, n2], [d1, d2], [e1, e2]]\n"
            "type: [3D, 6d, Revolute, prismatic, cylindrical, universal, PLANAR, distance, "
            "distance]\n"
            "axis: [null, null, [0, 2, 0], [1, 0, 0], [0, 0, -3], [1, 0, 0], [0, 0, 1], null, "
            "null]\n"
            "axis2: [null, null, null, null, null, [0, 0.5, 0], null, null, null]\n"
            "length: [null, null, null, null, null, null, null, 0.25, null]\n"
            "name_mot: [m]\n")
    closures = read_closure_file(write(tmp_path, text)).closures
    assert closures == (
        noc.Closure("p1", "p2", "point"), noc.Closure("w1", "w2", "frame"),
        noc.Closure("r1", "r2", "revolute", axis=(0.0, 1.0, 0.0)),
        noc.Closure("s1", "s2", "prismatic", axis=(1.0, 0.0, 0.0)),
        noc.Closure("y1", "y2", "cylindrical", axis=(0.0, 0.0, -1.0)),
        noc.Closure("u1", "u2", "universal", axis=(1.0, 0.0, 0.0), axis2=(0.0, 1.0, 0.0)),
        noc.Closure("n1", "n2", "planar", axis=(0.0, 0.0, 1.0)),
        noc.Closure("d1", "d2", "distance", length=0.25),
        noc.Closure("e1", "e2", "distance"))  # null: the distance at the reference pose
    assert [c.size for c in closures] == [3, 6, 5, 5, 4, 4, 3, 1, 1]
    assert {c.kind for c in closures} == set(noc.CLOSURE_KINDS)


def test_the_axis_kinds_are_the_closures_own():
    # the file asks for an axis exactly where noc.Closure needs one
    from noc.loaders._closure_kinds import _TAKES

    for kind in noc.CLOSURE_KINDS:
        try:
            noc.Closure("a", "b", kind, axis2=(0, 1, 0) if kind == "universal" else None)
        except noc.InvalidChain as exc:
            assert "needs an axis" in str(exc) and kind in _TAKES["axis"]
        else:
            assert kind not in _TAKES["axis"]


def test_options_may_be_absent_and_lengths_written_as_yaml_strings(tmp_path):
    text = HEADER + "type: [3d, 6d, distance]\nlength: [null, null, 1e-3]\n"
    closures = read_closure_file(write(tmp_path, text)).closures
    assert [c.kind for c in closures] == ["point", "frame", "distance"]
    assert closures[2].length == 1e-3  # YAML 1.1 reads 1e-3 as a string


@pytest.mark.parametrize("lists, line, words", [
    # missing: the entry's line if the list is there, else the type's
    ("type: [revolute, 3d, 3d]\naxis:\n  - null\n  - null\n  - null\n", 7,
     ['axis[0] (the revolute closure "a1" -- "a2")', "needs axis", "give axis[0] as"]),
    ("type:\n  - 3d\n  - universal\n  - 3d\naxis: [null, [1, 0, 0], null]\n", 7,
     ['axis2[1] (the universal closure "b1" -- "b2")', "needs axis2"]),
    ("type:\n  - 3d\n  - 3d\n  - planar\n", 8, ["axis[2]", "a planar closure needs axis"]),
    # needless
    ("type: [3d, 3d, 3d]\naxis:\n  - null\n  - [0, 0, 1]\n  - null\n", 8,
     ['axis[1] (the point closure "b1" -- "b2")', "takes no axis", "give null", "revolute"]),
    ("type: [revolute, 3d, 3d]\naxis: [[0, 0, 1], null, null]\naxis2: [[1, 0, 0], null, null]\n",
     7, ["axis2[0]", "a revolute closure takes no axis2", "only universal"]),
    ("type: [3d, 6d, 3d]\nlength: [null, 0.3, null]\n", 6, ["length[1]", "takes no length"]),
    # malformed
    ("type: [prismatic, 3d, 3d]\naxis: [[1, 0], null, null]\n", 6,
     ["axis[0]", "[1, 0] is not an axis", "three finite numbers, not all zero"]),
    ("type: [prismatic, 3d, 3d]\naxis: [[0, 0, 0], null, null]\n", 6, ["is not an axis"]),
    ("type: [prismatic, 3d, 3d]\naxis: [[x, 0, 1], null, null]\n", 6, ["is not an axis"]),
    ("type: [prismatic, 3d, 3d]\naxis: [[.nan, 0, 1], null, null]\n", 6, ["is not an axis"]),
    ("type: [prismatic, 3d, 3d]\naxis: [[true, 0, 1], null, null]\n", 6, ["is not an axis"]),
    ("type: [3d, 3d, distance]\nlength: [null, null, -1]\n", 6,
     ["length[2]", "-1 is not a length"]),
    ("type: [3d, 3d, distance]\nlength: [null, null, [1]]\n", 6, ["is not a length"]),
    # lists of the wrong shape
    ("type: [revolute, 3d, 3d]\naxis: [[0, 0, 1], null]\n", 6,
     ["closed_loop has 3 pairs but axis has 2 entries"]),
    ("type: [revolute, 3d, 3d]\naxis: [0, 0, 1]\n", 6, ["axis[0]", "0 is not an axis"]),
    ("type: [revolute, 3d, 3d]\naxis: {x: 1}\n", 6, ["axis: must be a list"]),
    ("type: [revolue, 3d, 3d]\n", 5, ["type[0]: unknown closure type 'revolue'", "revolute"]),
])
def test_bad_entries_name_the_key_the_closure_and_the_line(tmp_path, lists, line, words):
    path = write(tmp_path, HEADER + lists + "name_mot: [m]\n")
    with pytest.raises(noc.errors.InvalidFile) as info:
        read_closure_file(path)
    err = info.value
    for word in words:
        assert word in err.reason, (word, err.reason)
    assert err.line == line, (err.line, err.reason)
    assert str(err).startswith(f"{path}:{line}: ")


def test_a_pair_error_gives_its_line(tmp_path):
    path = write(tmp_path, "closed_loop:\n  - [a1, a2]\n  - [b1, b1]\ntype: [3d, 3d]\n")
    with pytest.raises(noc.errors.InvalidFile) as info:
        read_closure_file(path)
    assert info.value.line == 3 and "joins frame \"b1\" to itself" in info.value.reason


def test_a_chain_gets_the_files_kinds(tmp_path):
    urdf = Path(__file__).parents[2] / "data" / "loaders" / "fourbar_epr" / "robot.urdf"
    text = (Path(__file__).parents[2] / "data" / "loaders" / "fourbar_epr" / "robot.yaml"
            ).read_text()
    assert "type: ['3d']" in text or "type: [3d]" in text
    path = write(tmp_path, text.replace("['3d']", "[revolute]").replace("[3d]", "[revolute]")
                 + "axis: [[0, 1, 0]]\n")
    expected = read_closure_file(path).closures
    assert expected[0].kind == "revolute" and expected[0].axis == (0.0, 1.0, 0.0)
    try:
        chain = noc.chain_from_urdf(urdf, closures=path)
    except noc.InvalidChain as exc:  # the equations of the kind are not computed on this branch
        assert "not computed yet" in str(exc)
    else:
        assert chain.closures == expected and chain.nc == 5


EPR = os.environ.get("NOC_EXAMPLE_PARALLEL_ROBOTS")


@pytest.mark.skipif(not EPR, reason="set NOC_EXAMPLE_PARALLEL_ROBOTS to the robots folder of "
                    "Gepetto's example-parallel-robots to read the published closure files")
def test_the_published_closure_files_load_unchanged():
    files = sorted(Path(EPR or "").glob("**/robot.yaml"))
    assert len(files) >= 9
    for path in files:
        described = read_closure_file(path)
        assert {c.kind for c in described.closures} <= {"point", "frame"}
        urdf = path.with_name("robot.urdf")
        if not urdf.exists():
            continue
        model, _ = noc.read_urdf(urdf)
        if path.parent.name == "disney_robot":  # its URDF spells a joint "left_s\u0125erical"
            with pytest.raises(noc.errors.InvalidFile, match="closest joint names: left_s"):
                described.apply(model)
            continue
        model = described.apply(model)  # joint_name / joint_type are read: joints retyped
        for joint, kind in described.joint_types.items():
            if kind == "SPHERICAL":
                jm = model.joints[model.getJointId(joint)]
                assert jm.shortname() == "JointModelSpherical"
        noc.loaders._common.check_closures(model, described.closures, str(path),
                                           described.keys)
        assert np.isfinite(model.nv)


def test_the_guide_lists_every_kind_the_file_reads():
    page = (Path(__file__).parents[3] / "docs" / "your-own-robot.md").read_text()
    for kind in noc.CLOSURE_KINDS:
        if kind in ("point", "frame"):  # written 3d / 6d in the table
            continue
        assert f'| `{kind}` | `"{kind}"`' in page, kind
