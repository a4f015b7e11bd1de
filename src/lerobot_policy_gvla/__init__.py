"""LeRobot plugin discovery shim.

LeRobot imports every installed distribution whose name starts with ``lerobot_policy_`` (see
``lerobot.utils.import_utils.register_third_party_plugins``). Importing this module registers the
``gvla`` policy config, its processors and the ``miga`` env config with LeRobot's registries.

The taxonomy (``miga_taxonomy`` plus the files ``MIGA_TAXONOMY_PATH`` names) is loaded first. LeRobot's
discovery catches any ``Exception`` a plugin raises, logs its traceback and goes on without the
plugin, so a bad ``MIGA_TAXONOMY_PATH`` would end later in a long traceback (or in "unknown choice
miga"). Imported by that discovery (``lerobot-train``, ``lerobot-eval``, ...), a
:class:`~miga_taxonomy.TaxonomyError` therefore ends the command here, before any argument is parsed,
with one line: ``error: MIGA_TAXONOMY_PATH=<value>: <what is wrong>; valid: ...`` (exit status 1;
``GVLA_TRACEBACK=1`` keeps the traceback). Imported any other way (``import lerobot_policy_gvla`` in
Python), the ``TaxonomyError`` is raised as usual.
"""

from __future__ import annotations

import os
import sys

from lerobot_gvla.cli_hooks import TRACEBACK_ENV
from miga_taxonomy import TaxonomyError, default_taxonomy

#: the LeRobot module whose plugin discovery imports this shim (and swallows its exceptions)
DISCOVERY_MODULE = "lerobot.utils.import_utils"


def imported_by_lerobot_discovery() -> bool:
    """Whether this import runs inside LeRobot's plugin discovery (a frame of its module is on the stack)."""
    frame = sys._getframe(1)
    while frame is not None:
        if frame.f_globals.get("__name__") == DISCOVERY_MODULE:
            return True
        frame = frame.f_back
    return False


try:
    default_taxonomy()  # cached: every later use in this process reads the same taxonomy
except TaxonomyError as err:
    if imported_by_lerobot_discovery() and os.environ.get(TRACEBACK_ENV, "") in ("", "0"):
        # SystemExit is no Exception: LeRobot's discovery lets it through, Python prints it and exits 1
        raise SystemExit(f"error: {err}") from None
    raise

from lerobot_gvla import register  # noqa: E402, F401  (import side effect: registration)
