"""The built documentation site: every public name in its inventory, and pages that render.

``.ci/run`` builds the site (``sphinx-build -W -b html docs docs/_build/html``) before the tests,
so on CI these check the real build. Without a build they skip locally and fail on CI (as the
real-browser tests do without chromium: see ``tests/browser.py``).
"""

import importlib
import pkgutil
import re
import sys
from pathlib import Path

import numpy as np
import pytest
from browser import dump_dom, on_ci, screenshot

ROOT = Path(__file__).parents[2]
HTML = ROOT / "docs" / "_build" / "html"
sys.path.insert(0, str(ROOT / "docs" / "_ext"))
from public_api import API_MODULES  # noqa: E402 (docs/_ext is not a package)


@pytest.fixture(scope="module")
def site() -> Path:
    if not (HTML / "index.html").is_file() or not (HTML / "objects.inv").is_file():
        message = (f"the documentation site is not built in {HTML} (pip install -e \".[docs]\" "
                   "&& sphinx-build -W -b html docs docs/_build/html)")
        if on_ci():
            pytest.fail(message + "; .ci/run builds it before the tests")
        pytest.skip(message)
    return HTML


def inventory_names(path: Path) -> set[str]:
    """The Python names of a Sphinx ``objects.inv``, by Sphinx's own inventory reader."""
    from sphinx.util.inventory import InventoryFile

    with open(path, "rb") as stream:
        inventory = InventoryFile.load(stream, "", lambda base, uri: uri)
    return {name for kind, items in inventory.items() if kind.startswith("py:")
            for name in items}


def public_names() -> set[str]:
    """Every name of every ``__all__`` of the packages and subpackages of noc and psp3_pin,
    and of the other modules that have an API page, as ``module.name``."""
    modules = set(API_MODULES)
    for top in ("noc", "psp3_pin"):
        package = importlib.import_module(top)
        modules.add(top)
        modules |= {info.name for info in pkgutil.walk_packages(package.__path__, top + ".")
                    if info.ispkg}
    names = set()
    for name in modules:
        module = importlib.import_module(name)
        names |= {f"{name}.{member}" for member in module.__all__}
    return names


def undocumented(names: set[str], inventory: set[str]) -> list[str]:
    return sorted(names - inventory)


def test_every_public_name_is_in_the_api_reference(site):
    names = public_names()
    assert len(names) > 200 and "noc.inverse_dynamics" in names
    assert undocumented(names, inventory_names(site / "objects.inv")) == []


def test_a_public_name_without_docs_is_caught(site):
    inventory = inventory_names(site / "objects.inv")
    assert undocumented({"noc.inverse_dynamics", "noc.not_documented"}, inventory) == [
        "noc.not_documented"]


def test_every_subpackage_has_an_api_page():
    for top in ("noc", "psp3_pin"):
        package = importlib.import_module(top)
        for info in pkgutil.walk_packages(package.__path__, top + "."):
            if info.ispkg:
                assert info.name in API_MODULES
                assert (ROOT / "docs" / "api" / f"{info.name}.rst").is_file()
    for name in API_MODULES:
        assert (ROOT / "docs" / "api" / f"{name}.rst").is_file()


def test_the_search_index_lists_the_api(site):
    index = (site / "searchindex.js").read_text()
    assert index.startswith("Search.setIndex(")
    for name in ("inverse_dynamics", "ClosedChain", "FastDynamics", "api/noc"):
        assert name in index


def rendered(image: np.ndarray) -> bool:
    """Whether a screenshot shows a page: not one flat colour (text, a sidebar, rules)."""
    grey = image.mean(axis=2)
    return grey.std() > 0.05 and (grey < 0.5).mean() > 0.005


def visible_text(dom: str) -> str:
    body = re.sub(r"<(script|style)\b.*?</\1>", " ", dom, flags=re.S)
    return re.sub(r"\s+", " ", re.sub(r"<[^>]+>", " ", body))


@pytest.mark.parametrize("page, title, words", [
    ("index.html", "psp3-noc", ["Natural Orthogonal Complement", "Getting started"]),
    ("api/noc.html", "noc", ["inverse_dynamics", "ClosedChain", "Parameters"]),
])
def test_pages_render_in_a_real_browser(site, chromium, tmp_path, page, title, words):
    html = site / page
    assert rendered(screenshot(chromium, html, tmp_path)), f"{page} looks blank"
    dom = dump_dom(chromium, html, tmp_path)
    match = re.search(r"<title>(.*?)</title>", dom, flags=re.S)
    assert match and title in match.group(1) and "psp3-noc" in match.group(1)
    text = visible_text(dom)
    for word in words:
        assert word in text, f"{page}: {word!r} not in the page's text"
    # furo's navigation sidebar, with the guide and the API reference
    assert 'class="sidebar-tree"' in dom
    sidebar = visible_text(dom[dom.index('class="sidebar-tree"'):])
    for entry in ("Getting started", "The paper, mapped to the code", "API reference"):
        assert entry in sidebar


def test_the_formulas_render_offline(site, chromium, tmp_path):
    """MathJax ships with the site (sphinx-mathjax-offline): no network needed, every formula
    of the equation page typeset by the browser."""
    html = site / "equations.html"
    source = html.read_text()
    scripts = re.findall(r'<script[^>]*src="([^"]*mathjax[^"]*)"', source)
    assert scripts and all(not src.startswith(("http:", "https:", "//")) for src in scripts)
    assert all((html.parent / src).is_file() for src in scripts)
    spans = source.count('class="math notranslate nohighlight"')
    assert spans > 50  # eq. 1-33 and the text around them
    dom = dump_dom(chromium, html, tmp_path)
    assert dom.count("<mjx-container") == spans


def test_a_blank_page_is_not_taken_for_a_rendered_one(chromium, tmp_path):
    blank = tmp_path / "blank.html"
    blank.write_text("<!doctype html><html><head><title>psp3-noc</title></head><body></body>"
                     "</html>")
    assert not rendered(screenshot(chromium, blank, tmp_path))
    assert "sidebar-tree" not in dump_dom(chromium, blank, tmp_path)


def code_cells(notebook: Path) -> int:
    import json

    return sum(c["cell_type"] == "code" for c in json.loads(notebook.read_text())["cells"])


@pytest.mark.parametrize("notebook", sorted((ROOT / "notebooks").glob("*.ipynb")),
                         ids=lambda p: p.stem)
def test_each_notebook_is_rendered_with_its_outputs(site, notebook):
    """Executed at build time: its page has outputs (the notebook itself has none)."""
    page = site / "notebooks" / f"{notebook.stem}.html"
    assert page.is_file(), f"{notebook.name} has no page: add it to a toctree"
    html = page.read_text()
    outputs = html.count('class="cell_output')
    assert outputs >= code_cells(notebook) // 2, f"{page.name}: {outputs} outputs"
    assert "Traceback" not in html


@pytest.mark.parametrize("page", ["getting-started", "your-own-robot", "psp3",
                                  "noc-for-your-robot", "simulation", "identification",
                                  "derivatives"])
def test_the_guides_examples_ran_at_build_time(site, page):
    html = (site / f"{page}.html").read_text()
    # every cell shown has an output (a cell tagged remove-input shows its output only)
    cells = re.findall(r'class="cell(?: tag_[\w-]+)* docutils container"', html)
    assert cells and html.count('class="cell_output') == len(cells)
