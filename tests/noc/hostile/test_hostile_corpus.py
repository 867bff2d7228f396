"""The hostile corpus (corpus.py) in one guarded subprocess, and the guard itself.

Each property is a Hypothesis test of the loaders on mutated robot files; they run together
in one child process under a memory limit and a timeout, and each property is reported here
as a test of its own.
"""

import re
import sys
from pathlib import Path

import pytest
from guard import run_guarded

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from corpus import PROPERTIES  # noqa: E402


@pytest.fixture(scope="module")
def corpus_run():
    result = run_guarded([HERE / "corpus.py"])
    assert result is not None, "the hostile corpus timed out"
    return result


@pytest.mark.parametrize("name", list(PROPERTIES))
def test_hostile_property_holds(corpus_run, name):
    passed = dict(re.findall(r"^ok (\w+) ([\d.]+)$", corpus_run.stdout, re.M))
    assert name in passed, (f"property {name} failed or did not run (exit "
                            f"{corpus_run.returncode}):\n{corpus_run.stderr[-6000:]}")


def test_the_corpus_passes_as_a_whole(corpus_run):
    assert corpus_run.returncode == 0, corpus_run.stderr[-6000:]


def test_the_guard_stops_a_memory_blow_up_and_a_hang():
    blow = run_guarded(["-c", "x = bytearray(8 << 30)"], memory=1 << 30)
    assert blow is not None and blow.returncode != 0 and "MemoryError" in blow.stderr
    assert run_guarded(["-c", "import time; time.sleep(30)"], timeout=1.0) is None


def planted(tmp_path, fault, prop):
    """Run one property with a fault planted in the loaders (a line of Python)."""
    script = tmp_path / "planted.py"
    script.write_text(f"import sys\nsys.path.insert(0, {str(HERE)!r})\n{fault}\n"
                      f"import corpus\nsys.exit(corpus.main([{prop!r}]))\n")
    result = run_guarded([script], env={"NOC_HOSTILE_SCALE": "0.5"})
    assert result is not None
    return result


def test_a_planted_fault_fails_a_property(tmp_path):
    # the inertia check removed from the shared validation: MJCF files with impossible
    # inertias load, which the property (numpy's eigenvalues, and MuJoCo) refuses
    result = planted(tmp_path, "import noc.loaders._mjcf_checks as m\n"
                     "m.check_inertia = lambda *args: None", "mjcf_inertias")
    assert result.returncode == 1 and "AssertionError" in result.stderr, result.stderr[-3000:]


def test_without_the_reference_check_pinocchio_reads_another_mechanism_or_crashes(tmp_path):
    # the reference check removed: a file MuJoCo refuses loads (the property fails), or
    # Pinocchio's parser, which joins a missing site to the world, corrupts its memory and
    # the process crashes on a later load; either way the guarded child fails, not pytest
    result = planted(tmp_path, "import noc.loaders._mjcf_checks as m\n"
                     "m.check_mjcf_references = lambda *args: None", "mjcf_missing_names")
    assert result.returncode != 0
    assert result.returncode < 0 or "AssertionError" in result.stderr, result.stderr[-3000:]
