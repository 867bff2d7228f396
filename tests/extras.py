"""Test files that need an optional extra skip, with the reason and the command, where it is absent.

``tests/conftest.py`` asks :func:`missing` about each test file before pytest imports it. A file
needs the modules it imports (anywhere in it, or in the helper modules of ``tests/`` that it
imports) that are in :data:`OPTIONAL`, and those that :data:`NEEDS` lists for its folder. Where
one is absent the whole file is reported as skipped, with the extra to install; nothing fails at
collection.

On CI (``CI`` set, see ``tests/browser.py``) an absent module of the ``test`` extra is a failure:
the README's test command, ``pip install -e ".[test]" && pytest``, must install everything that
its tests need. The ``docs`` extra is separate (``.ci/run`` installs it after the test command
and runs ``tests/docs`` again with ``PSP3_REQUIRE_EXTRAS=docs``, which makes its absence a
failure there too).
"""

from __future__ import annotations

import ast
import importlib.util
import os
from functools import cache
from pathlib import Path

from browser import on_ci

TESTS = Path(__file__).parent

#: A module that a test may import -> the extras that install it ("test" installs every one
#: that its tests need; "docs" is only in the docs extra).
OPTIONAL: dict[str, tuple[str, ...]] = {
    "sphinx": ("docs",),
    "myst_nb": ("docs",),
    "furo": ("docs",),
    "meshcat": ("viz", "test"),
    "umsgpack": ("viz", "test"),
    "distributed": ("sweep", "test"),
    "dask": ("sweep", "test"),
    "pandas": ("sweep", "test"),
    "pyarrow": ("sweep", "test"),
    "bokeh": ("sweep", "test"),
    "mujoco": ("test",),
    "example_robot_data": ("test",),
    "hypothesis": ("test",),
}

#: Test folders or files (relative to ``tests/``) whose tests need modules that they do not
#: import themselves (the code under test imports them).
NEEDS: dict[str, tuple[str, ...]] = {
    "psp3_pin/sweep": ("distributed", "pandas", "pyarrow", "bokeh"),
    "docs/test_docs_site.py": ("sphinx", "myst_nb", "furo"),  # through docs/_ext/public_api.py
    "docs/test_docs_own_robot.py": ("meshcat",),  # the page's viewer cell
}


def imported(path: Path) -> set[str]:
    """The top-level names of the modules a Python file imports, anywhere in it, and those that
    the helper modules of ``tests/`` it imports import (followed once each)."""
    return set(_imported(path.resolve()))


@cache
def _imported(path: Path) -> frozenset[str]:
    names: set[str] = set()
    try:
        tree = ast.parse(path.read_text(), str(path))
    except (OSError, SyntaxError):
        return frozenset()  # pytest reports the file itself
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
              and node.func.attr == "importorskip" and node.args
              and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)):
            names.add(node.args[0].value.split(".")[0])
    helpers = set()
    for name in names:
        for folder in (path.parent, TESTS):
            helper = folder / f"{name}.py"
            if helper.is_file() and helper.resolve() != path:
                helpers |= _imported(helper.resolve())
    return frozenset(names | helpers)


def needed(path: Path) -> set[str]:
    """The optional modules that the tests of a file need."""
    names = {n for n in imported(path) if n in OPTIONAL}
    relative = path.resolve().relative_to(TESTS.resolve()).as_posix()
    for where, modules in NEEDS.items():
        if relative == where or relative.startswith(where + "/"):
            names |= set(modules)
    return names


def required_extras() -> set[str]:
    """The extras whose absence fails the tests rather than skips them: ``test`` on CI, and
    those that ``PSP3_REQUIRE_EXTRAS`` names (comma-separated)."""
    extras = {e.strip() for e in os.environ.get("PSP3_REQUIRE_EXTRAS", "").split(",")}
    return ({"test"} if on_ci() else set()) | (extras - {""})


def absent(module: str) -> bool:
    return importlib.util.find_spec(module) is None


def missing(path: Path) -> tuple[str, bool] | None:
    """Why a test file cannot run here and whether that is a failure, or None where it can.

    The reason names the absent modules and the command that installs them.
    """
    if TESTS.resolve() not in path.resolve().parents:
        return None  # the notebooks
    gone = sorted(m for m in needed(path) if absent(m))
    if not gone:
        return None
    extras = sorted({OPTIONAL[m][0] for m in gone})
    required = required_extras()
    fail = any(set(OPTIONAL[m]) & required for m in gone)
    install = " ".join(f'pip install -e ".[{e}]"' for e in extras)
    where = path.resolve().relative_to(TESTS.resolve().parent).as_posix()
    reason = f"{where} needs {', '.join(gone)} (the {'/'.join(extras)} extra): {install}"
    if fail:
        reason += " (required here: " + ", ".join(sorted(required)) + " must be installed)"
    return reason, fail
