"""The docstrings' examples run: every ``>>>`` example of noc and psp3_pin, as a test.

Each module's examples run in a copy of its namespace, from the repository's top folder (the
examples name files such as ``robots/fivebar/fivebar.urdf``). None may be skipped: an example
that cannot run is not an example.
"""

import doctest
import importlib
import io
import pkgutil
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[2]
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def module_names():
    """Every module of noc and psp3_pin (not the ``__main__`` entry points)."""
    for top in ("noc", "psp3_pin"):
        package = importlib.import_module(top)
        yield top
        for info in pkgutil.walk_packages(package.__path__, top + "."):
            if info.name.rsplit(".", 1)[-1] != "__main__":
                yield info.name


def docstring_examples():
    """The docstrings with examples, each a ``doctest.DocTest``."""
    finder = doctest.DocTestFinder(exclude_empty=True)
    return [test for name in module_names()
            for test in finder.find(importlib.import_module(name)) if test.examples]


EXAMPLES = docstring_examples()


def run(test: doctest.DocTest) -> tuple[doctest.TestResults, str]:
    out = io.StringIO()
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    return runner.run(test, out=out.write), out.getvalue()


def test_the_packages_have_examples_and_none_is_skipped():
    assert len(EXAMPLES) >= 3
    skipped = [f"{t.name}: {e.source.strip()}" for t in EXAMPLES for e in t.examples
               if e.options.get(doctest.SKIP)]
    assert skipped == []


@pytest.mark.parametrize("test", EXAMPLES, ids=[t.name for t in EXAMPLES])
def test_docstring_example_runs(test, monkeypatch):
    monkeypatch.chdir(ROOT)
    results, report = run(test)
    assert results.failed == 0, report
    assert results.attempted == len(test.examples)


def test_a_wrong_expected_output_fails():
    """The harness can fail: an example whose printed value is wrong."""
    source = ">>> from psp3_pin.fast import FastDynamics\n>>> 1 + 1\n3\n"
    test = doctest.DocTestParser().get_doctest(source, {}, "planted", "planted.py", 0)
    results, report = run(test)
    assert results.failed == 1 and "Expected:\n    3\nGot:\n    2" in report
