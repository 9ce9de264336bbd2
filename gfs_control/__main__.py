"""``python -m gfs_control``: see :mod:`gfs_control.cli`."""

import sys

from .cli import main

sys.exit(main())
