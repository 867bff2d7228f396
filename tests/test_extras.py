"""tests/extras.py: a test file that needs an absent optional extra skips with the command that
installs it, and fails instead where the extra is required (CI, PSP3_REQUIRE_EXTRAS)."""

from pathlib import Path

import extras
import pytest

TESTS = Path(__file__).parent


@pytest.fixture
def without(monkeypatch):
    """Make the given modules look absent; CI and PSP3_REQUIRE_EXTRAS unset."""
    monkeypatch.delenv("CI", raising=False)
    monkeypatch.delenv("PSP3_REQUIRE_EXTRAS", raising=False)

    def make(*modules):
        monkeypatch.setattr(extras, "absent", lambda m: m in modules)

    return make


def test_nothing_absent_nothing_skipped(without):
    without()
    for path in sorted(TESTS.rglob("test_*.py")):
        assert extras.missing(path) is None, path


def test_the_docs_site_tests_skip_without_the_docs_extra(without, monkeypatch):
    without("sphinx")
    site = TESTS / "docs" / "test_docs_site.py"
    reason, fail = extras.missing(site)
    assert not fail
    assert reason == ('tests/docs/test_docs_site.py needs sphinx (the docs extra): '
                      'pip install -e ".[docs]"')
    # the other docs tests need no docs extra; CI alone does not require it
    assert extras.missing(TESTS / "docs" / "test_docs_equations.py") is None
    monkeypatch.setenv("CI", "true")
    assert extras.missing(site)[1] is False
    # where .ci/run runs them after installing it, its absence is a failure
    monkeypatch.setenv("PSP3_REQUIRE_EXTRAS", "docs")
    reason, fail = extras.missing(site)
    assert fail and "required here: docs, test" in reason


def test_a_module_of_the_test_extra_skips_locally_and_fails_on_ci(without, monkeypatch):
    without("mujoco")
    five = TESTS / "robots" / "test_fivebar.py"
    reason, fail = extras.missing(five)
    assert not fail and 'needs mujoco (the test extra): pip install -e ".[test]"' in reason
    monkeypatch.setenv("CI", "1")
    assert extras.missing(five)[1] is True
    monkeypatch.setenv("CI", "false")
    assert extras.missing(five)[1] is False


def test_modules_imported_by_a_helper_or_by_the_code_under_test_count(without):
    assert "mujoco" in extras.imported(TESTS / "robots" / "robot_checks.py")
    without("pyarrow")
    for path in sorted((TESTS / "psp3_pin" / "sweep").glob("test_*.py")):
        assert "pyarrow" in extras.missing(path)[0], path
    without("umsgpack")  # by pytest.importorskip
    assert "(the viz extra)" in extras.missing(TESTS / "noc" / "test_noc_viewer.py")[0]
