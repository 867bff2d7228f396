"""The hostile corpus: Hypothesis mutations of robot files, run in a guarded subprocess.

``python corpus.py NAME ...`` runs the properties NAME (or all) in this process and prints one
line per property, ``ok NAME <seconds>``; a falsified property prints Hypothesis's
report and exits 1. :mod:`test_hostile_corpus` runs it under ``resource.setrlimit`` and a
timeout (:func:`guard.run_guarded`), so that a blow-up fails one test, not the machine.

Every property says what a loader must do with a hostile file: load it, or refuse it with one
:class:`noc.NocError` of one bounded line that names the file; and where MuJoCo is the judge
(a missing name, an inertia), refuse exactly what MuJoCo refuses.
"""

from __future__ import annotations

import atexit
import os
import shutil
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import noc
from noc import loaders
from noc.errors import MAX_MESSAGE
from noc.loaders import read_closure_file, read_mjcf

ROOT = Path(__file__).resolve().parents[3]
HERE = Path(__file__).resolve().parent
MJCF_FILES = [ROOT / "robots/fivebar/fivebar.xml", ROOT / "robots/delta/delta.xml",
              ROOT / "robots/3rps/rps3.xml", HERE / "rich.xml"]
URDF = ROOT / "robots/fivebar/fivebar.urdf"
YAML = ROOT / "robots/fivebar/fivebar.yaml"
WORK = Path(tempfile.mkdtemp(prefix="noc-hostile-"))
atexit.register(shutil.rmtree, WORK, ignore_errors=True)
#: Scales the examples of every property (the corpus's total time stays under about 40 s).
SCALE = float(os.environ.get("NOC_HOSTILE_SCALE", "1"))


def examples(n: int) -> settings:
    """Hypothesis settings: ``n`` examples (times SCALE), reproducible, no database."""
    return settings(max_examples=max(1, int(n * SCALE)), deadline=None, database=None,
                    derandomize=True, suppress_health_check=list(HealthCheck))


FRESH = st.text(alphabet="abcdefghijklmnopqrstuvwxyz_0123456789", min_size=1,
                max_size=12).map(lambda s: "zz" + s)  # never a name of the files


def write(name: str, data: str | bytes) -> Path:
    path = WORK / name
    if isinstance(data, str):
        path.write_text(data, encoding="utf-8")
    else:
        path.write_bytes(data)
    return path


def outcome(load, path) -> noc.NocError | None:
    """None if ``load(path)`` loads; the error if it is refused as it must be.

    A refusal must be a NocError whose message is one line, bounded, naming the file.
    """
    try:
        load(path)
    except noc.NocError as exc:
        text = str(exc)
        assert "\n" not in text and len(text) <= MAX_MESSAGE + 400, text[:300]
        assert isinstance(exc, noc.InvalidFile | noc.InvalidChain), type(exc)
        if isinstance(exc, noc.InvalidFile):
            assert exc.path == str(path)
        return exc
    return None


def mujoco_refuses(path: Path) -> bool:
    try:
        mujoco.MjModel.from_xml_path(str(path))
    except ValueError:
        return True
    return False


# ------------------------------------------------------------------ the properties


def references(root: ET.Element) -> list[tuple[int, str]]:
    """(element index, attribute) of every attribute that holds a name the file defines.

    Found from the names alone (any ``name``, a default's ``class``), not from the loader's
    table of MuJoCo's references: the test judges the loader, MuJoCo judges the test.
    """
    defined = {e.get("name") for e in root.iter() if e.get("name")}
    defined |= {e.get("class") for e in root.iter("default") if e.get("class")}
    return [(k, attr) for k, e in enumerate(root.iter()) for attr, v in e.attrib.items()
            if attr != "name" and not (e.tag == "default" and attr == "class")
            and v in defined]


@examples(60)
@given(st.data())
def mjcf_missing_names(data):
    """A reference to a name the file does not define: refused, as MuJoCo refuses it."""
    source = data.draw(st.sampled_from(MJCF_FILES))
    root = ET.parse(source).getroot()
    k, attr = data.draw(st.sampled_from(references(root)))
    new = data.draw(FRESH)
    elem = list(root.iter())[k]
    elem.set(attr, new)
    path = write("missing.xml", ET.tostring(root, encoding="unicode"))
    err = outcome(read_mjcf, path)
    assert mujoco_refuses(path), (source.name, elem.tag, attr)
    assert isinstance(err, noc.InvalidFile), (source.name, elem.tag, attr, err)
    assert f'{attr}="{new}"' in err.reason and f"<{elem.tag}" in err.reason, err.reason
    assert err.line is not None


@examples(60)
@given(st.data())
def mjcf_renamed(data):
    """A name renamed: refused exactly when MuJoCo refuses (a reference left behind, a repeat)."""
    source = data.draw(st.sampled_from(MJCF_FILES))
    root = ET.parse(source).getroot()
    named = [k for k, e in enumerate(root.iter()) if e.get("name")
             and e.tag in ("site", "joint", "body", "geom", "material", "texture", "fixed")]
    k = data.draw(st.sampled_from(named))
    elem = list(root.iter())[k]
    others = [e.get("name") for e in root.iter(elem.tag)
              if e.get("name") and e.get("name") != elem.get("name")]
    # a fresh name (references to the old one left behind), or another of its kind (repeated)
    repeat = bool(others) and data.draw(st.booleans())
    elem.set("name", data.draw(st.sampled_from(others)) if repeat else data.draw(FRESH))
    path = write("renamed.xml", ET.tostring(root, encoding="unicode"))
    err = outcome(read_mjcf, path)
    refused = mujoco_refuses(path)
    if refused:
        assert err is not None, (source.name, elem.tag)
    else:  # a body Pinocchio drops is our own refusal; nothing else may be
        assert err is None, (source.name, elem.tag, err)


def inertia_matrix(draw) -> np.ndarray:
    """A random symmetric matrix, near the boundaries of physical inertias as often as not."""
    # moments of 1e-3 or more in size: MuJoCo also refuses a moving body of tiny inertia
    moments = draw(st.lists(st.floats(-0.5, 2.0).filter(lambda x: abs(x) >= 1e-3),
                            min_size=3, max_size=3))
    angles = draw(st.lists(st.floats(-3.2, 3.2), min_size=3, max_size=3))
    a, b, c = angles
    rx = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    rz = np.array([[np.cos(c), -np.sin(c), 0], [np.sin(c), np.cos(c), 0], [0, 0, 1]])
    r = rz @ ry @ rx
    return r @ np.diag(moments) @ r.T


def physical(m: np.ndarray, margin: float) -> bool | None:
    """True / False for a clearly physical / unphysical inertia, None near the boundary."""
    e = np.linalg.eigvalsh(m)
    scale = max(float(np.trace(np.abs(m))), 1e-300)
    worst = min(e[0], e[0] + e[1] - e[2]) / scale
    return None if abs(worst) < margin else bool(worst > 0)


@examples(60)
@given(st.data())
def mjcf_inertias(data):
    """A body's fullinertia: refused exactly when it is not physical, and when MuJoCo refuses."""
    m = inertia_matrix(data.draw)
    verdict = physical(m, 1e-4)
    if verdict is None:
        return
    full = " ".join(repr(float(v)) for v in (m[0, 0], m[1, 1], m[2, 2], m[0, 1], m[0, 2],
                                             m[1, 2]))
    text = (ROOT / "robots/fivebar/fivebar.xml").read_text().replace(
        'diaginertia="2.18e-06 7.4e-05 7.218e-05"', f'fullinertia="{full}"', 1)
    path = write("inertia.xml", text)
    err = outcome(read_mjcf, path)
    assert (err is None) == verdict, (m, err)
    assert mujoco_refuses(path) == (not verdict), m
    if err is not None:
        assert "<body proximal1> <inertial> fullinertia" in err.reason, err.reason
        assert err.line == 19


@examples(60)
@given(st.data())
def urdf_inertias(data):
    """A link's inertia: refused exactly when it is not physical, naming the link."""
    m = inertia_matrix(data.draw)
    verdict = physical(m, 1e-4)
    if verdict is None:
        return
    text = URDF.read_text()
    start = text.index("<inertia ", text.index('<link name="proximal1"'))
    end = text.index("/>", start)
    entries = dict(ixx=m[0, 0], ixy=m[0, 1], ixz=m[0, 2], iyy=m[1, 1], iyz=m[1, 2],
                   izz=m[2, 2])
    new = "<inertia " + " ".join(f'{k}="{float(v)!r}"' for k, v in entries.items())
    path = write("inertia.urdf", text[:start] + new + text[end:])
    err = outcome(noc.read_urdf, path)
    assert (err is None) == verdict, (m, err)
    if err is not None:
        assert 'link "proximal1"' in err.reason, err.reason


@examples(40)
@given(st.data())
def urdf_missing_names(data):
    """A joint's parent or child link, renamed to a missing name: refused, naming it."""
    text = URDF.read_text()
    root = ET.fromstring(text)
    joint = data.draw(st.sampled_from(root.findall("joint")))
    side = data.draw(st.sampled_from(["parent", "child"]))
    new = data.draw(FRESH)
    joint.find(side).set("link", new)
    path = write("missing.urdf", ET.tostring(root, encoding="unicode"))
    err = outcome(noc.read_urdf, path)
    assert isinstance(err, noc.InvalidFile)
    assert f'<joint {joint.get("name")}> <{side} link="{new}">' in err.reason, err.reason


@examples(30)
@given(st.integers(1, 60), st.integers(1, 5))
def mjcf_deep(tens, kind):
    """Bodies nested up to 6 times MAX_DEPTH: loaded within it, refused beyond, quickly."""
    depth = tens * 100
    joint = '<joint name="j{k}" type="hinge"/>' if kind == 1 and depth <= 150 else ""
    parts = [f'<body name="b{k}" pos="0 0 0.01">{joint.format(k=k)}'
             '<inertial pos="0 0 0" mass="0.1" diaginertia="1e-4 1e-4 1e-4"/>'
             for k in range(depth)]
    text = ("<mujoco><worldbody>" + "".join(parts) + "</body>" * depth
            + "</worldbody></mujoco>")
    path = write("deep.xml", text)
    t = time.perf_counter()
    err = outcome(read_mjcf, path)
    # <mujoco>, <worldbody>, the bodies and the innermost one's <inertial>
    admitted = depth + 3 <= loaders.MAX_DEPTH and depth <= loaders.MAX_BODIES
    assert (err is None) == admitted, (depth, err)
    if err is not None:
        assert "noc.loaders.MAX_" in err.reason and time.perf_counter() - t < 2.0


@examples(20)
@given(st.integers(loaders.MAX_CHAIN_NV + 1, 5 * loaders.MAX_CHAIN_NV),
       st.sampled_from(["nested", "flat"]))
def mjcf_many_joints(n, shape):
    """More hinge coordinates than MAX_CHAIN_NV: refused before Pinocchio, in milliseconds."""
    body = ('<body name="b{k}" pos="0 0 0.01"><joint name="j{k}" type="hinge"/>'
            '<inertial pos="0 0 0" mass="0.1" diaginertia="1e-4 1e-4 1e-4"/>')
    if shape == "nested":
        inner = "".join(body.format(k=k) for k in range(n)) + "</body>" * n
    else:
        inner = "".join(body.format(k=k) + "</body>" for k in range(n))
    text = ('<mujoco><worldbody><body name="root">' + inner + "</body></worldbody></mujoco>")
    path = write("joints.xml", text)
    t = time.perf_counter()
    err = outcome(read_mjcf, path)
    assert err is not None and "noc.loaders.MAX_" in err.reason, err
    assert time.perf_counter() - t < 1.0


def bomb(levels: int, fanout: int, where: str) -> str:
    lines = [f'a0: &a0 [{", ".join(["lol"] * fanout)}]']
    for k in range(1, levels + 1):
        lines.append(f"a{k}: &a{k} [{', '.join([f'*a{k - 1}'] * fanout)}]")
    lines.append(f"{where}: *a{levels}")
    return "\n".join(lines) + "\n"


@examples(60)
@given(st.integers(1, 12), st.integers(2, 12),
       st.sampled_from(["closed_loop", "type", "name_mot", "other"]))
def yaml_aliases(levels, fanout, where):
    """Nested aliases: refused when they expand past MAX_YAML_NODES, in milliseconds."""
    path = write("bomb.yaml", bomb(levels, fanout, where))
    t = time.perf_counter()
    err = outcome(read_closure_file, path)
    elapsed = time.perf_counter() - t
    expanded = sum(fanout ** k for k in range(1, levels + 2))
    assert elapsed < 0.5, elapsed
    if expanded > 2 * loaders.MAX_YAML_NODES:
        assert err is not None and "MAX_YAML_NODES" in err.reason, err
    assert err is None or len(str(err)) < 1000


@examples(8)
@given(st.integers(1, 200_000), st.sampled_from("[{"))
@example(100_000, "[")
def yaml_deep(depth, bracket):
    """Nested flow collections: refused beyond MAX_YAML_DEPTH, never a RecursionError."""
    close = {"[": "]", "{": "}"}[bracket]
    inner = "x" if bracket == "[" else "x: y"
    path = write("deep.yaml", "closed_loop: " + bracket * depth + inner + close * depth + "\n")
    err = outcome(read_closure_file, path)
    assert err is not None


@examples(80)
@given(st.data())
def binary_data(data):
    """Random bytes spliced into any robot file: loaded or refused in one line, never more."""
    source = data.draw(st.sampled_from([*MJCF_FILES, URDF, YAML]))
    raw = source.read_bytes()
    at = data.draw(st.integers(0, len(raw)))
    junk = data.draw(st.binary(min_size=1, max_size=64))
    path = write("binary" + source.suffix, raw[:at] + junk + raw[at:])
    load = {".xml": read_mjcf, ".urdf": noc.read_urdf, ".yaml": read_closure_file}
    outcome(load[source.suffix], path)


@examples(15)
@given(st.integers(1000, 2_000_000), st.sampled_from(["frame", "type", "name_mot"]))
def yaml_long_values(size, key):
    """A huge value in a closure file: every message stays short."""
    text = YAML.read_text()
    long = "q" * size
    text = {"frame": text.replace("'tip2'", f"'{long}'"),
            "type": text.replace("['3d']", f"['{long}']"),
            "name_mot": text.replace("'theta2'", f"'{long}'")}[key]
    path = write("long.yaml", text)

    def load(p):
        return noc.chain_from_urdf(URDF, closures=p)

    try:
        load(path)
    except noc.NocError as exc:
        assert len(str(exc)) <= MAX_MESSAGE + 400
        return
    raise AssertionError("a missing name was accepted")


@examples(8)
@given(st.integers(loaders.MAX_JOINTS - 2, 6 * loaders.MAX_JOINTS), st.booleans())
def urdf_many_links(n, deep):
    """A URDF of n joints, as one chain or a star: loaded within the limits, refused beyond."""
    link = '<link name="l{}"/>'
    joint = ('<joint name="j{0}" type="fixed"><parent link="l{1}"/><child link="l{0}"/>'
             "</joint>")
    text = ('<robot name="many">' + "".join(link.format(k) for k in range(n + 1))
            + "".join(joint.format(k, k - 1 if deep else 0) for k in range(1, n + 1))
            + "</robot>")
    path = write("many.urdf", text)
    t = time.perf_counter()
    err = outcome(noc.read_urdf, path)
    admitted = n <= loaders.MAX_JOINTS and n + 1 <= loaders.MAX_BODIES and (
        not deep or n <= loaders.MAX_DEPTH)
    assert (err is None) == admitted, (n, deep, err)
    if err is not None:
        assert time.perf_counter() - t < 2.0


JSON = st.recursive(st.none() | st.booleans() | st.floats() | st.text(max_size=20),
                    lambda inner: st.lists(inner, max_size=4)
                    | st.dictionaries(st.text(max_size=8), inner, max_size=4), max_leaves=30)


@examples(40)
@given(JSON, st.integers(0, 5000), st.sampled_from(["[", '{"a":']))
@example(None, 100_000, "[")
def model_json(value, depth, opener):
    """Any JSON value, or one nested ``depth`` deep, as a model file: one line, never a crash."""
    import json

    from psp3_pin import Psp3
    from psp3_pin.identification.model_file import ModelFileError, read_model

    if not hasattr(model_json, "chain"):  # made once
        model_json.robot = Psp3()
        model_json.chain = model_json.robot.chain("spherical")
    robot = model_json.robot
    close = "]" if opener == "[" else "}"
    text = opener * depth + json.dumps(value) + close * depth
    path = write("model.json", text)
    try:
        read_model(path, robot.params, "spherical", model_json.chain)
    except ModelFileError as exc:
        assert "\n" not in str(exc) and len(str(exc)) <= MAX_MESSAGE
        return
    raise AssertionError("a model file that is not one was read")


PROPERTIES = {f.__name__: f for f in (
    mjcf_missing_names, mjcf_renamed, mjcf_inertias, urdf_inertias, urdf_missing_names,
    mjcf_deep, mjcf_many_joints, yaml_aliases, yaml_deep, binary_data, yaml_long_values,
    urdf_many_links, model_json)}


def main(names: list[str]) -> int:
    for name in names or list(PROPERTIES):
        t = time.perf_counter()
        PROPERTIES[name]()
        print(f"ok {name} {time.perf_counter() - t:.2f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
