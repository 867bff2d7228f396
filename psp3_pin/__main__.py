"""``python -m psp3_pin`` runs the ``psp3`` command line."""

import sys

from .cli import main

sys.exit(main())
