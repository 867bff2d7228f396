"""``python -m noc``: the ``noc`` command line (:mod:`noc.cli`)."""

import sys

from .cli import main

if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
