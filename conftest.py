"""Settings for the whole test run (tests/ and the notebooks executed by nbmake)."""

import os

# the notebooks must not open a viewer or block under the test suite; kernels inherit this
os.environ.setdefault("PSP3_NOTEBOOK_HEADLESS", "1")
os.environ.setdefault("MPLBACKEND", "Agg")
