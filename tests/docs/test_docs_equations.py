"""The equation page covers the paper (eq. 1-33), and every object the pages name exists.

The build also fails on a page's unresolved reference (``docs/_ext/public_api.py``); this test
needs no build: it reads the Markdown and imports what it names.
"""

import importlib
import re
from pathlib import Path

import pytest

DOCS = Path(__file__).parents[2] / "docs"
EQUATIONS = DOCS / "equations.md"
ROLE = re.compile(r"\{(func|meth|attr|class|exc|data|mod|obj)\}`~?([\w.]+)`")
PAPER_EQUATIONS = set(range(1, 34))


def equation_rows(text: str) -> dict[int, str]:
    """Table rows whose first cell is an equation number: number -> the row."""
    rows = {}
    for line in text.splitlines():
        match = re.match(r"\|\s*(\d+)\s*\|", line)
        if match:
            number = int(match.group(1))
            if number in rows:
                raise AssertionError(f"eq. {number} has two rows")
            rows[number] = line
    return rows


def references(text: str) -> list[tuple[str, str]]:
    """The (role, target) of every Python cross-reference of a MyST page."""
    return ROLE.findall(text)


def resolve(target: str) -> object:
    """The object a dotted name stands for, as Python reads it: attributes from the top package,
    a submodule where there is no such attribute; a dataclass or NamedTuple field by name."""
    parts = target.split(".")
    obj = importlib.import_module(parts[0])
    for i, name in enumerate(parts[1:], start=1):
        if hasattr(obj, name):
            obj = getattr(obj, name)
        elif isinstance(obj, type) and name in getattr(obj, "__dataclass_fields__", {}):
            obj = obj.__dataclass_fields__[name]
        elif isinstance(obj, type) and name in getattr(obj, "_fields", ()):
            obj = getattr(obj, name)
        elif isinstance(obj, type(importlib)):
            try:
                obj = importlib.import_module(".".join(parts[:i + 1]))
            except ImportError:
                raise AttributeError(f"{target}: no {name} in {obj.__name__}") from None
        else:
            raise AttributeError(f"{target}: {name} is not an attribute of {obj!r}")
    return obj


def test_every_equation_of_the_paper_has_a_row_with_the_code_that_computes_it():
    rows = equation_rows(EQUATIONS.read_text())
    assert set(rows) == PAPER_EQUATIONS
    for number, row in rows.items():
        cells = [c.strip() for c in row.strip().strip("|").split("|")]
        assert len(cells) == 6, f"eq. {number}: {len(cells)} cells"
        _, paper, symbol, code, shape, _ = cells
        assert paper and symbol and shape, f"eq. {number}: an empty cell"
        assert references(code), f"eq. {number} names no function or attribute"


def test_the_readings_that_differ_from_the_paper_are_explained():
    text = EQUATIONS.read_text()
    for topic in ("Units of Table 3", "Forces, not torques", "duplicated $a_2$"):
        assert topic in text


@pytest.mark.parametrize("page", sorted(DOCS.glob("*.md")), ids=lambda p: p.name)
def test_every_object_a_page_names_exists(page):
    for role, target in references(page.read_text()):
        obj = resolve(target)
        if role in ("func", "meth"):
            assert callable(obj), f"{page.name}: {target} is not callable"
        if role in ("class", "exc"):
            assert isinstance(obj, type), f"{page.name}: {target} is not a class"


def test_the_equation_table_names_each_of_its_objects():
    assert len({t for _, t in references(EQUATIONS.read_text())}) >= 40


def test_a_missing_equation_and_a_renamed_function_are_caught():
    rows = EQUATIONS.read_text().splitlines()
    without_17 = "\n".join(r for r in rows if not r.startswith("| 17 |"))
    assert set(equation_rows(without_17)) == PAPER_EQUATIONS - {17}
    with pytest.raises(AssertionError, match="two rows"):
        equation_rows("| 3 | a |\n| 3 | b |")
    with pytest.raises(AttributeError):
        resolve("noc.inverse_dynamic")
    with pytest.raises(AttributeError):
        resolve("noc.State.twist")
    assert resolve("noc.State.twists") is importlib.import_module("noc").State.twists
