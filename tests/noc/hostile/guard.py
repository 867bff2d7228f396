"""Run Python in a subprocess under a memory limit and a timeout.

A hostile file may make a parser take all the memory or never return. Run in a child process
whose address space is limited (``resource.setrlimit(RLIMIT_AS)``) and that is killed after a
timeout, a blow-up fails one test, not the machine.
"""

import os
import resource
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]

#: The address space of a guarded child [bytes], and its time [s].
MEMORY = 2 << 30
TIMEOUT = 120.0


def run_guarded(args, memory=MEMORY, timeout=TIMEOUT, env=None):
    """``python args...`` from the top folder, limited to ``memory`` bytes and ``timeout`` s.

    Returns the ``subprocess.CompletedProcess`` (text output), or None if it timed out (the
    child is killed).
    """

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (memory, memory))
        resource.setrlimit(resource.RLIMIT_CORE, (0, 0))

    child_env = dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1",
                     OPENBLAS_NUM_THREADS="1", **(env or {}))
    try:
        return subprocess.run([sys.executable, *map(str, args)], cwd=ROOT, env=child_env,
                              capture_output=True, text=True, timeout=timeout,
                              preexec_fn=limit, check=False)
    except subprocess.TimeoutExpired:
        return None
