"""The import graph of noc and psp3_pin, read from the source: no cycle, nothing runs back up.

Every ``import`` and ``from ... import`` of every module counts, wherever it stands (at the
top, inside a function, under ``if TYPE_CHECKING:``): an import that runs later is still a
dependency. An import names a module of the two packages if ``from X import y`` has a module
``X.y``, else the module (or package ``__init__``) ``X``.

The layer order, from the ground up (the same as in ``docs/architecture.md``): a module may
import its own stage and the stages below, never one above. Each stage is a list of groups
(a subpackage or a top-level module); the groups must not import each other in a circle
either, and neither may the modules.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: The stages, from the ground up. A group is a module or a subpackage (with its modules); a
#: package's own ``__init__`` (``noc``, ``psp3_pin``) is its top.
LAYERS: tuple[tuple[str, ...], ...] = (
    # noc: foundations, the mechanism, one sample, the dynamics, their users, the entry points
    ("noc.errors", "noc.validation", "noc._linalg"),
    ("noc.model",),
    ("noc.sample",),
    ("noc.compiled",),
    ("noc.dynamics",),
    ("noc.verify", "noc.simulate", "noc._ode", "noc.identification", "noc.loaders",
     "noc.viewer"),
    ("noc.cli", "noc.__main__", "noc"),
    # psp3_pin, on top of noc: foundations, the model, the closed forms, the compiled kernels,
    # the robot and its motions, what uses them, sweeps, the command line
    ("psp3_pin.errors", "psp3_pin.validation", "psp3_pin._csv", "psp3_pin._io",
     "psp3_pin._quaternion", "psp3_pin.checks"),
    ("psp3_pin.model",),
    ("psp3_pin.kinematics",),
    ("psp3_pin.fast",),
    ("psp3_pin.robot", "psp3_pin.actuators", "psp3_pin.energy", "psp3_pin.workspace",
     "psp3_pin.trajectories"),
    ("psp3_pin.control", "psp3_pin.report", "psp3_pin.optimisation",
     "psp3_pin.identification", "psp3_pin.viz"),
    ("psp3_pin.sweep",),
    ("psp3_pin.cli", "psp3_pin.__main__", "psp3_pin"),
)

PACKAGES = ("noc", "psp3_pin")


def find_modules(root: Path, packages: tuple[str, ...]) -> dict[str, tuple[Path, bool]]:
    """Every module below ``root/<package>``: dotted name -> (file, is a package ``__init__``)."""
    found = {}
    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            is_package = parts[-1] == "__init__"
            found[".".join(parts[:-1] if is_package else parts)] = (path, is_package)
    return found


def _known(name: str, modules: dict) -> str | None:
    """``name`` or its nearest enclosing module among ``modules``."""
    while name and name not in modules:
        name = name.rpartition(".")[0]
    return name or None


def imported(name: str, path: Path, is_package: bool, modules: dict) -> set[str]:
    """The modules of ``modules`` that the module ``name`` imports, anywhere in its source."""
    package = name if is_package else name.rpartition(".")[0]
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            out.update(filter(None, (_known(a.name, modules) for a in node.names)))
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[:len(package.split(".")) - node.level + 1]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            for alias in node.names:
                target = f"{source}.{alias.name}"
                found = target if target in modules else _known(source, modules)
                if found:
                    out.add(found)
    out.discard(name)
    return out


def import_graph(root: Path = ROOT, packages: tuple[str, ...] = PACKAGES
                 ) -> dict[str, set[str]]:
    """module -> the modules it imports, for every module of ``packages`` below ``root``."""
    modules = find_modules(root, packages)
    return {m: imported(m, path, is_pkg, modules) for m, (path, is_pkg) in modules.items()}


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one node (Tarjan), sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(found)


def group_of(module: str, layers: tuple[tuple[str, ...], ...] = LAYERS) -> str | None:
    """The group of ``module``: the longest entry of ``layers`` that is it or contains it.

    A package's root entry (``noc``) holds its ``__init__`` only, so that a new module is not
    silently put on the top floor.
    """
    best = None
    for stage in layers:
        for group in stage:
            inside = module == group or ("." in group and module.startswith(group + "."))
            if inside and (best is None or len(group) > len(best)):
                best = group
    return best


def stage_of(group: str, layers: tuple[tuple[str, ...], ...] = LAYERS) -> int:
    """The index of the stage that lists ``group``."""
    return next(k for k, stage in enumerate(layers) if group in stage)


def upward(graph: dict[str, set[str]], layers: tuple[tuple[str, ...], ...] = LAYERS
           ) -> list[str]:
    """Every import from a lower stage to a higher one, as ``a -> b``."""
    bad = []
    for a, targets in sorted(graph.items()):
        for b in sorted(targets):
            if stage_of(group_of(b, layers), layers) > stage_of(group_of(a, layers), layers):
                bad.append(f"{a} -> {b}")
    return bad


def group_graph(graph: dict[str, set[str]], layers: tuple[tuple[str, ...], ...] = LAYERS
                ) -> dict[str, set[str]]:
    """The graph of the groups: group A imports group B if a module of A imports one of B."""
    out: dict[str, set[str]] = {}
    for a, targets in graph.items():
        ga = group_of(a, layers)
        out.setdefault(ga, set()).update(group_of(b, layers) for b in targets)
        out[ga].discard(ga)
    return out


# ---------------------------------------------------------------------------- the house


@pytest.fixture(scope="module")
def graph() -> dict[str, set[str]]:
    return import_graph()


def test_every_module_has_a_stage(graph):
    assert [m for m in graph if group_of(m) is None] == []
    listed = [g for stage in LAYERS for g in stage]
    assert len(listed) == len(set(listed))


def test_no_module_imports_a_higher_stage(graph):
    assert upward(graph) == []


def test_no_cycle_between_modules(graph):
    assert cycles(graph) == []


def test_no_cycle_between_subpackages(graph):
    assert cycles(group_graph(graph)) == []


def test_noc_never_imports_psp3_pin(graph):
    assert [f"{a} -> {b}" for a, bs in graph.items() if a.startswith("noc")
            for b in bs if b.startswith("psp3_pin")] == []


# ---------------------------------------------------------------------------- planted faults


def _tree(tmp_path: Path, files: dict[str, str]) -> dict[str, set[str]]:
    for name, text in files.items():
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return import_graph(tmp_path, ("pkg",))


def test_a_planted_cycle_is_found(tmp_path):
    graph = _tree(tmp_path, {
        "pkg/__init__.py": "",
        "pkg/low.py": "def f():\n    from .high import g  # a late import counts\n",
        "pkg/high.py": "from pkg.low import f\n",
        "pkg/alone.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
                        "    from . import low\n",
    })
    assert graph["pkg.alone"] == {"pkg.low"}
    assert cycles(graph) == [["pkg.high", "pkg.low"]]


def test_a_planted_cycle_through_three_subpackages_is_found(tmp_path):
    graph = _tree(tmp_path, {
        "pkg/__init__.py": "",
        "pkg/a/__init__.py": "", "pkg/a/m.py": "from ..b import m\n",
        "pkg/b/__init__.py": "", "pkg/b/m.py": "from ..c.m import x\n",
        "pkg/c/__init__.py": "", "pkg/c/m.py": "import pkg.a.m\nx = 1\n",
    })
    layers = (("pkg.a", "pkg.b", "pkg.c"), ("pkg",))
    assert cycles(graph) == [["pkg.a.m", "pkg.b.m", "pkg.c.m"]]
    assert cycles(group_graph(graph, layers)) == [["pkg.a", "pkg.b", "pkg.c"]]


def test_a_planted_import_up_the_stages_is_found(tmp_path):
    graph = _tree(tmp_path, {
        "pkg/__init__.py": "from .top import run\n",
        "pkg/base.py": "def helper():\n    from pkg.top import run\n",
        "pkg/top.py": "from . import base\nrun = base\n",
    })
    layers = (("pkg.base",), ("pkg.top",), ("pkg",))
    assert upward(graph, layers) == ["pkg.base -> pkg.top"]
    assert upward({"pkg.top": {"pkg.base"}}, layers) == []


def test_the_real_house_with_a_planted_arrow_fails(graph):
    planted = {m: set(t) for m, t in graph.items()}
    planted["noc.model.chain"].add("noc.sample.state")  # the chain importing the state
    assert upward(planted) == ["noc.model.chain -> noc.sample.state"]
    assert ["noc.model.chain", "noc.sample.state"] in [
        [m for m in c if m in ("noc.model.chain", "noc.sample.state")] for c in cycles(planted)]
    assert ["noc.model", "noc.sample"] in cycles(group_graph(planted))


# ---------------------------------------------------------------------------- old paths, protocols


OLD_PATHS = {
    "noc.assembly": "noc.model.assembly", "noc.bodies": "noc.sample.bodies",
    "noc.chain": "noc.model.chain", "noc.closures": "noc.model.closures",
    "noc.complement": "noc.sample.complement", "noc.derivatives": "noc.dynamics.derivatives",
    "noc.forces": "noc.sample.forces", "noc.friction": "noc.dynamics.friction",
    "noc.mobility": "noc.model.mobility", "noc.rates": "noc.sample.rates",
    "noc.state": "noc.sample.state", "noc.twists": "noc.sample.twists",
    "psp3_pin.model.robot": "psp3_pin.robot",
}


@pytest.mark.parametrize("old", sorted(OLD_PATHS))
def test_the_old_module_paths_still_import(old):
    import importlib

    assert importlib.import_module(old) is importlib.import_module(OLD_PATHS[old])


def test_the_old_names_of_noc_dynamics_stay():
    import noc
    import noc.dynamics
    from noc.assembly import residual_and_jacobian
    from noc.dynamics import Friction, inverse_dynamics, spd_solve, validated  # noqa: F401

    assert Friction is noc.Friction and inverse_dynamics is noc.inverse_dynamics
    assert residual_and_jacobian is noc.model.closing.residual_and_jacobian
    assert noc.chain is noc.model.chain and noc.state.State is noc.State
    assert callable(noc.complement) and callable(noc.twists)  # the functions, not the modules


def missing_members(protocol: type, cls: type) -> list[str]:
    """The members of ``protocol`` that ``cls`` neither has nor assigns to its instances."""
    import typing

    members = set(typing.get_type_hints(protocol)) | {
        n for n, v in vars(protocol).items() if callable(v) or isinstance(v, property)}
    members -= set(vars(typing.Protocol)) | {"__init__"}
    return sorted(m for m in members if not (hasattr(cls, m) or m in _instance_attrs(cls)))


def _instance_attrs(cls: type) -> set[str]:
    """The attributes that ``cls`` (and its bases) declare or its methods assign to ``self``."""
    import inspect
    import textwrap

    names = set()
    for klass in cls.__mro__[:-1]:  # not object
        names |= set(vars(klass).get("__annotations__", {}))
        tree = ast.parse(textwrap.dedent(inspect.getsource(klass)))
        names |= {node.attr for node in ast.walk(tree)
                  if isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store)
                  and isinstance(node.value, ast.Name) and node.value.id == "self"}
    return names


def test_the_chain_and_the_state_satisfy_the_protocols_read_below_them():
    import noc
    from noc.identification.consistent import Identified
    from noc.model.closing import Closable
    from noc.model.mobility import Counted
    from noc.sample.protocol import Sample

    for protocol, cls in ((Sample, noc.State), (Closable, noc.ClosedChain),
                          (Counted, noc.ClosedChain), (Identified, noc.Identification)):
        assert missing_members(protocol, cls) == [], protocol.__name__


def test_a_planted_missing_protocol_member_is_found():
    from typing import Protocol

    import noc
    from noc.sample.protocol import Sample

    class Wider(Sample, Protocol):
        _not_there: int

        def nor_this(self) -> None:
            """A member noc.State does not have."""

    assert missing_members(Wider, noc.State) == ["_not_there", "nor_this"]
