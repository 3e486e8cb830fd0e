"""``python -m spintether_fmu``: the ``spintether`` command line."""

import sys

from spintether_fmu.app.cli import main

sys.exit(main())
