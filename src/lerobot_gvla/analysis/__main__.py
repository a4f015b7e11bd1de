"""``python -m lerobot_gvla.analysis``: the same as ``gvla-analyze``."""

import sys

from .cli import main

sys.exit(main())
