"""The kernel's build is optional: without a usable C++ compiler CMake warns once and
configures the pure-Python package (no target), so that ``pip install .`` still installs.

Only CMake's configure step runs here (seconds; no compiler is invoked when there is none);
skipped where CMake is not on PATH (pip fetches its own for builds).
"""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CMAKE = shutil.which("cmake")
pytestmark = pytest.mark.skipif(CMAKE is None, reason="cmake is not on PATH")


def configure(tmp_path, *defines, env=None):
    run = subprocess.run([CMAKE, "-S", str(ROOT), "-B", str(tmp_path / "build"), *defines],
                         capture_output=True, text=True, timeout=120,
                         env={**os.environ, **(env or {})})
    return run.returncode, run.stdout + run.stderr


@pytest.mark.parametrize("how,defines,env,cause", [
    ("off", ["-DNOC_BUILD_KERNEL=OFF"], None, "NOC_BUILD_KERNEL=OFF"),
    ("missing compiler", ["-DCMAKE_CXX_COMPILER=/nonexistent/c++"], None,
     "CMAKE_CXX_COMPILER=/nonexistent/c++\n  does not exist"),
    ("CXX", [], {"CXX": "/nonexistent/c++"}, "no working C++ compiler was found"),
])
def test_without_a_compiler_the_pure_python_package_configures(tmp_path, how, defines, env,
                                                               cause):
    code, out = configure(tmp_path, *defines, env=env)
    assert code == 0, out
    assert out.count("CMake Warning at CMakeLists.txt") == 1, out
    assert " ".join(cause.split()) in " ".join(out.split()), out
    assert "pure-Python package installs" in " ".join(out.split())
    # nothing to build: no kernel target, and no compiler was looked at (without the guard,
    # CMake would stop with an error on the missing compiler: code != 0 above)
    assert not (tmp_path / "build" / "CMakeFiles" / "_kernel.dir").exists()
    assert "The CXX compiler identification" not in out
