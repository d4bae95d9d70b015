"""``python -m parallel_robots.cli``: the ``parallel-robots`` command."""

import sys

from . import main

sys.exit(main())
