"""Which inertial parameters of the 3-PSP are identifiable, and why: the base parameters by hand.

Pinocchio's ten parameters of a body (origin o, rotation R_b, all in the body frame) are
``m, h = m c (mx, my, mz), I_o (Ixx, Ixy, Iyy, Ixz, Iyz, Izz)``; its energy is

    T = 1/2 m |v_o|^2 + v_o . (w x R_b h) + 1/2 w^T R_b I_o R_b^T w,   V = -m g.o - g.R_b h,

linear in them. Two parameter directions that change the energy in the same way along every
motion cannot be told apart by any measurement of the forces; one that does not change it at
all is unidentifiable. For the 3-PSP (frames of ``docs/architecture.md``):

- **slider i** only translates (w = 0) with o = S_i = V_i + a_i z: only its mass enters,
  through 1/2 m da_i^2 + m g0 a_i. Its first moments and inertia never enter.
- **collar i** has its origin at S_i too and the platform's orientation R: its mass enters
  exactly as the slider's (the base parameter ``slider_i.m + collar_i.m``), its rotational
  term 1/2 w^T R I R^T w is the platform's (``platform.I + collar_1.I + collar_2.I +
  collar_3.I``, six of them), and its first moment enters through da_i z . (w x R h) - g.R h,
  which no other body has: three base parameters per collar.
- **the platform** (origin P, orientation R) moves in space: its mass, its three first
  moments and (with the collars') its six inertias: ten.

That is 3 + 9 + 10 = :data:`PHYSICAL_RANK` = 22 base parameters for the physical bodies, the
rank of the floating cut, whose tree holds exactly these bodies. The other cuts add bodies:

- the platform cut ends legs 2 and 3 in massless copies of the platform, welded at P with
  orientation R: each of their ten parameters regroups with the platform's;
- the spherical and platform cuts hold the two links of the spherical joints (origin S_i):
  their masses regroup with the slider's. The first link turns about x only (w = theta' x):
  of its inertia only Ixx enters, of its first moment my and mz. The second link and the
  collar are joined by the revolute joint lambda_i about the second link's z: the collar's
  first moment along that axis (mz) enters as the link's, and the part diag(c, c, 0) of the
  collar-platform composite's inertia, invariant under the rotation about z, enters as the
  link's (Khalil's rule for a revolute joint), so only Ixx - Iyy of the composite stays free
  of the links. The links add 8 base parameters on the spherical cut (leg 1), 14 on the
  platform cut (the links of the three legs share the angles theta and phi, so some of their
  terms regroup across legs): ranks 22, 30 and 36 on the floating, spherical and platform
  cuts.

:func:`physical_regrouping` builds the 22 x p regrouping of the physical bodies on any cut
from these rules alone (no regressor), :func:`null_directions` the parameter changes the rules
say are invisible; the tests compare both with :func:`noc.base_parameters` and with an
energy-based rank that uses no accelerations at all.
"""

from __future__ import annotations

import numpy as np

import noc
from noc.errors import shown

from ..model import CUTS

__all__ = ["INERTIA", "PHYSICAL_RANK", "FIRST_MOMENTS", "null_directions",
           "physical_names", "physical_regrouping", "roles"]

#: Pinocchio's per-body order of the ten parameters (``pin.Inertia.toDynamicParameters``).
ORDER = ("m", "mx", "my", "mz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
FIRST_MOMENTS = ("mx", "my", "mz")
INERTIA = ("Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
#: The base parameters of the sliders, collars and platform (see the module docstring).
PHYSICAL_RANK = 22


def roles(cut: str) -> dict[str, str | list[str]]:
    """The joint that carries each physical body of a cut (its name in the parameter names).

    Returns:
        keys ``slider1..3``, ``collar1..3``, ``platform``; ``copies`` (the platform cut's
        massless platform copies, else empty) and ``links`` (the spherical joints' links as
        (first, second) joint names per leg that has them).
    """
    if cut not in CUTS:
        raise ValueError(f"unknown cut {shown(cut)}; one of {', '.join(CUTS)}")
    out: dict[str, str | list[str]] = {f"slider{i}": f"a{i}" for i in (1, 2, 3)}
    if cut == "floating":
        out.update({f"collar{i}": f"b{i}" for i in (1, 2, 3)}, platform="platform_free",
                   copies=[], links=[])
    elif cut == "spherical":
        out.update(collar1="lambda1", collar2="b2", collar3="b3", platform="b1", copies=[],
                   links=[("theta1", "phi1")])
    else:
        out.update({f"collar{i}": f"lambda{i}" for i in (1, 2, 3)}, platform="b1",
                   copies=["b2", "b3"], links=[(f"theta{i}", f"phi{i}") for i in (1, 2, 3)])
    return out


def physical_names(cut: str) -> list[str]:
    """The names of the 22 physical base parameters, in :func:`physical_regrouping`'s order.

    The same 22 combinations on every cut, so that their values can be compared. On the cuts
    with spherical links (``spherical``, ``platform``) the rule of a revolute joint (Khalil's
    regrouping) adds the links' terms: the collar's first moment along the lambda axis joins
    the second link's, and of the composite platform inertia about x and y only the
    difference Ixx - Iyy is free of the links (so it is the row used on every cut); Iyy joins
    the second links' Iyy.
    """
    roles(cut)
    links = cut != "floating"
    names = [f"slider{i}.m + collar{i}.m" + (" + links.m" if links else "") for i in (1, 2, 3)]
    names += ["platform.m"] + [f"platform.{k}" for k in FIRST_MOMENTS]
    names += [f"platform.{k} + collars.{k}" for k in INERTIA]
    names[7] = "platform.(Ixx - Iyy) + collars.(Ixx - Iyy)"
    if links:
        names[9] += " + links2.Iyy"
    names += [f"collar{i}.{k}" + (" + link2.mz" if links and k == "mz" and
                                   (cut == "platform" or i == 1) else "")
              for i in (1, 2, 3) for k in FIRST_MOMENTS]
    return names


def _index(chain: noc.ClosedChain) -> dict[str, int]:
    return {name: k for k, name in enumerate(noc.parameter_names(chain))}


def physical_regrouping(chain: noc.ClosedChain, cut: str) -> np.ndarray:
    """The regrouping of the physical bodies' parameters, by the rules of the module, (22, p).

    Row r gives the r-th of :func:`physical_names` as a combination of the chain's standard
    parameters (the spherical links' masses join the sliders', the platform copies' parameters
    the platform's).
    """
    idx, role = _index(chain), roles(cut)
    rows = np.zeros((PHYSICAL_RANK, len(idx)))
    platforms = [role["platform"], *role["copies"]]
    links = dict(enumerate(role["links"], start=1))
    for i in (1, 2, 3):
        for body in (role[f"slider{i}"], role[f"collar{i}"], *links.get(i, ())):
            rows[i - 1, idx[f"{body}.m"]] = 1.0
    for body in platforms:
        rows[3, idx[f"{body}.m"]] = 1.0
        for k, key in enumerate(FIRST_MOMENTS):
            rows[4 + k, idx[f"{body}.{key}"]] = 1.0
    composite = (*platforms, *(role[f"collar{i}"] for i in (1, 2, 3)))
    for k, key in enumerate(INERTIA):
        for body in composite:
            rows[7 + k, idx[f"{body}.{key}"]] = 1.0
    for i in (1, 2, 3):
        for k, key in enumerate(FIRST_MOMENTS):
            rows[13 + 3 * (i - 1) + k, idx[f"{role[f'collar{i}']}.{key}"]] = 1.0
    for body in composite:  # of Ixx and Iyy, the difference (see physical_names)
        rows[7, idx[f"{body}.Iyy"]] = -1.0
    if links:  # the revolute joint lambda_i about z of the second link (Khalil's rule)
        for i, (_first, second) in links.items():
            rows[9, idx[f"{second}.Iyy"]] = 1.0
            rows[13 + 3 * (i - 1) + 2, idx[f"{second}.mz"]] = 1.0
    return rows


def null_directions(chain: noc.ClosedChain, cut: str) -> tuple[list[str], np.ndarray]:
    """Parameter changes that the rules say no force measurement can see.

    Returns:
        (descriptions, directions (n, p)): each slider's nine non-mass parameters; the slider's
        mass against the collar's (and the spherical links'); each collar inertia against the
        platform's; each copy's parameter against the platform's; the first spherical link's
        mx, Ixy, Iyy, Ixz, Iyz, Izz.
    """
    idx, role = _index(chain), roles(cut)
    p = len(idx)
    text: list[str] = []
    rows: list[np.ndarray] = []

    def add(what: str, plus: str, minus: str | None = None) -> None:
        v = np.zeros(p)
        v[idx[plus]] = 1.0
        if minus is not None:
            v[idx[minus]] = -1.0
        text.append(what)
        rows.append(v)

    links = dict(enumerate(role["links"], start=1))
    for i in (1, 2, 3):
        slider, collar = role[f"slider{i}"], role[f"collar{i}"]
        for key in ORDER[1:]:
            add(f"slider{i}.{key} (the slider only translates)", f"{slider}.{key}")
        add(f"slider{i}.m - collar{i}.m (both at S_i)", f"{slider}.m", f"{collar}.m")
        for link in links.get(i, ()):
            add(f"slider{i}.m - {link}.m (the spherical link sits at S_i)", f"{slider}.m",
                f"{link}.m")
        for key in INERTIA:
            add(f"collar{i}.{key} - platform.{key} (same rotation R)", f"{collar}.{key}",
                f"{role['platform']}.{key}")
    for copy in role["copies"]:
        for key in ORDER:
            add(f"{copy}.{key} - platform.{key} (a copy welded at P)", f"{copy}.{key}",
                f"{role['platform']}.{key}")
    for i, (first, second) in links.items():
        for key in ("mx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz"):
            add(f"{first}.{key} (the first link turns about x only)", f"{first}.{key}")
        add(f"collar{i}.mz - {second}.mz (along the lambda axis, through S_i)",
            f"{role[f'collar{i}']}.mz", f"{second}.mz")
        v = np.zeros(p)
        for body, sign in ((role["platform"], 1.0), (second, -1.0)):
            v[idx[f"{body}.Ixx"]] = v[idx[f"{body}.Iyy"]] = sign
        text.append(f"platform.(Ixx + Iyy) - {second}.(Ixx + Iyy) (invariant under the "
                    "lambda rotation)")
        rows.append(v)
    return text, np.array(rows)
