"""``python -m gravitas_smt``: the ``gravitas`` command, as ``python -m gravitas_smt.cli``."""

import sys

from .cli import main

sys.exit(main())
