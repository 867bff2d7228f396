"""The joint limits a robot file states (private): efforts and speeds for the warnings.

- URDF: ``<limit effort velocity>`` of each joint, as Pinocchio reads them
  (``model.effortLimit``, ``model.velocityLimit``);
- MJCF: the joint's ``actuatorfrcrange``, and for each actuator on the joint ``gear`` times
  its ``forcerange``, or, for a ``<motor>`` (whose control is a force), its ``ctrlrange``;
  where ``*limited="false"`` the range is ignored. Values set only through ``<default>``
  classes are not read. MJCF states no speed limits.

A limit that is zero, negative or infinite counts as not stated (URDF files often write
``effort="0"`` for a passive joint).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

import noc

from .output import short

__all__ = ["Limit", "file_limits"]


@dataclass(frozen=True)
class Limit:
    """The largest magnitude a file allows for one actuated joint's force or speed.

    Attributes:
        joint: the joint's name.
        value: the limit [N, N m, m/s or rad/s].
        source: where it comes from, in words (e.g. ``robot.urdf <limit effort>``).
    """

    joint: str
    value: float
    source: str


def _stated(value: float) -> bool:
    return math.isfinite(value) and value > 0.0


def _range(text: str | None) -> float | None:
    """max(|lo|, |hi|) of an MJCF range attribute, or None."""
    if text is None:
        return None
    try:
        lo, hi = (float(x) for x in text.split())
    except ValueError:
        return None
    value = max(abs(lo), abs(hi))
    return value if _stated(value) else None


def _mjcf_efforts(path: str, actuated: list[str]) -> dict[str, Limit]:
    _, _, root = noc.loaders.read_mjcf(path)
    path = short(path)
    out: dict[str, Limit] = {}

    def keep(joint: str, value: float | None, source: str) -> None:
        if joint in actuated and value is not None and _stated(value) and (
                joint not in out or value < out[joint].value):
            out[joint] = Limit(joint, value, source)

    for joint in root.iter("joint"):
        if joint.get("actuatorfrclimited", "auto") != "false":
            keep(joint.get("name", ""), _range(joint.get("actuatorfrcrange")),
                 f"{path} actuatorfrcrange")
    for block in root.findall("actuator"):
        for act in block:
            joint = act.get("joint")
            if joint is None:
                continue
            try:
                gear = abs(float((act.get("gear") or "1").split()[0]))
            except ValueError:
                continue
            label = f"<{act.tag}{' ' + act.get('name') if act.get('name') else ''}>"
            force = _range(act.get("forcerange"))
            if force is not None and act.get("forcelimited", "auto") != "false":
                keep(joint, gear * force, f"{path} {label} forcerange x gear")
            ctrl = _range(act.get("ctrlrange"))
            if act.tag == "motor" and ctrl is not None and act.get("ctrllimited",
                                                                    "auto") != "false":
                keep(joint, gear * ctrl, f"{path} {label} ctrlrange x gear")
    return out


def file_limits(chain: noc.ClosedChain, urdf: str | None, mjcf: str | None
                ) -> tuple[dict[str, Limit], dict[str, Limit]]:
    """The effort and the speed limits of the actuated joints that the robot's file states.

    Returns:
        (efforts, speeds): joint name -> :class:`Limit`, only for the joints with one.
    """
    efforts: dict[str, Limit] = {}
    speeds: dict[str, Limit] = {}
    model = chain.model
    if urdf:
        for name in chain.actuated:
            j = model.getJointId(name)
            idx = model.joints[j].idx_v
            effort = float(np.asarray(model.effortLimit)[idx])
            speed = float(np.asarray(model.velocityLimit)[idx])
            if _stated(effort):
                efforts[name] = Limit(name, effort, f"{short(urdf)} <limit effort>")
            if _stated(speed):
                speeds[name] = Limit(name, speed, f"{short(urdf)} <limit velocity>")
    elif mjcf:
        efforts = _mjcf_efforts(mjcf, list(chain.actuated))
    return efforts, speeds
