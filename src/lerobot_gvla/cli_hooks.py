"""The plugin's only changes to how LeRobot's console scripts report problems.

Installed when LeRobot imports the plugin (``lerobot-train`` / ``lerobot-eval`` do, before they parse
their arguments), by :func:`install`:

* **Config errors say why.** draccus turns any ``ValueError`` / ``TypeError`` raised while a config
  dataclass is built (``GVLAConfig.__post_init__``, ``MigaEnvConfig.__post_init__``) into
  ``ParsingError("Couldn't instantiate class X using the given arguments.")`` and drops the
  reason from the message LeRobot prints. :func:`install` makes such an error's text end with its
  cause (``...: Invalid backbone 'pi07'; valid: pi05, pi0``), so the reason is the last line shown.
* **Our own checks end in one line.** An uncaught error of the project's classes (a gripper
  vocabulary, taxonomy, MiGA format, MiGA env or config-parsing error) is printed as
  ``error: <reason>`` (the root of its ``raise ... from`` chain) instead of a traceback, exit status
  1. Any other exception keeps Python's traceback, and ``GVLA_TRACEBACK=1`` restores it for ours.
* **torchcodec's start-up noise is one line.** When FFmpeg's shared libraries are missing,
  LeRobot's ``lerobot.utils.import_utils`` logger prints torchcodec's ~90-line loading traceback
  before falling back to pyav; a filter on that logger keeps one line saying so.

:func:`check_hooks` raises if a LeRobot or draccus change left a hook without effect.
"""

from __future__ import annotations

import logging
import os
import sys
from types import TracebackType

#: draccus' wording when a dataclass cannot be built from the parsed values
DRACCUS_INSTANTIATE_PREFIX = "Couldn't instantiate class"
#: the LeRobot logger that reports an unloadable torchcodec, and the phrase it uses
TORCHCODEC_LOGGER = "lerobot.utils.import_utils"
TORCHCODEC_MARKER = "'torchcodec' is installed but cannot be loaded"
TORCHCODEC_ONE_LINE = (
    "torchcodec cannot be loaded (FFmpeg's shared libraries, versions 4 to 8, were not found); "
    "LeRobot decodes videos with pyav instead"
)
#: set to 1 to see full tracebacks for the project's own errors too
TRACEBACK_ENV = "GVLA_TRACEBACK"

_installed = False


def _parsing_error_str(self: BaseException) -> str:
    text = Exception.__str__(self)
    cause = self.__cause__
    if cause is not None and text.startswith(DRACCUS_INSTANTIATE_PREFIX):
        return f"{text.rstrip('.')}: {root_reason(cause)}"
    return text


def root_reason(exc: BaseException) -> str:
    """The message of the last exception in ``exc``'s ``raise ... from`` chain (one line)."""
    while exc.__cause__ is not None:
        exc = exc.__cause__
    text = str(exc) or type(exc).__name__
    return " ".join(line.strip() for line in text.splitlines() if line.strip())


def own_error_types() -> tuple[type[BaseException], ...]:
    """The error classes whose uncaught instances are printed as one line."""
    from draccus.utils import ParsingError

    from lerobot_gvla.env_config import MigaEnvConfigError
    from lerobot_gvla.miga.schema import MigaFormatError
    from miga_envs.errors import MigaEnvError
    from miga_taxonomy import TaxonomyError

    return (TaxonomyError, MigaFormatError, MigaEnvError, MigaEnvConfigError, ParsingError)


class TorchcodecNoiseFilter(logging.Filter):
    """Shorten LeRobot's "torchcodec cannot be loaded" warning to one line."""

    def __init__(self) -> None:
        super().__init__()
        self.reported = False

    def filter(self, record: logging.LogRecord) -> bool:
        if TORCHCODEC_MARKER in record.getMessage():
            if self.reported:  # LeRobot asks more than once per run: say it once
                return False
            self.reported = True
            record.msg, record.args = TORCHCODEC_ONE_LINE, ()
            record.exc_info = record.exc_text = None
        return True


def _excepthook(
    previous, exc_type: type[BaseException], exc: BaseException, tb: TracebackType | None
) -> None:
    if os.environ.get(TRACEBACK_ENV, "") not in ("", "0") or not _is_own(exc):
        previous(exc_type, exc, tb)
        return
    if _close_progress_bars():  # else they redraw after the message, at interpreter exit
        print(file=sys.stderr)  # the cursor may stand after a bar's remains
    sys.stderr.flush()
    print(f"error: {root_reason(exc)}", file=sys.stderr)


def _close_progress_bars() -> bool:
    """Close every open tqdm bar; whether there was one."""
    tqdm = sys.modules.get("tqdm")
    bars = list(getattr(getattr(tqdm, "tqdm", None), "_instances", None) or [])
    for bar in bars:
        try:
            bar.leave = False
            bar.close()
        except Exception:  # a bar that cannot close must not hide the error
            pass
    return bool(bars)


def _is_own(exc: BaseException) -> bool:
    try:
        types = own_error_types()
    except Exception:  # a half-installed environment: never hide the original error
        return False
    return isinstance(exc, types)


def install() -> None:
    """Install the three hooks (idempotent)."""
    global _installed
    if _installed:
        return
    from draccus.utils import ParsingError

    ParsingError.__str__ = _parsing_error_str
    logger = logging.getLogger(TORCHCODEC_LOGGER)
    if not any(isinstance(f, TorchcodecNoiseFilter) for f in logger.filters):
        logger.addFilter(TorchcodecNoiseFilter())
    previous = sys.excepthook

    def hook(exc_type, exc, tb):
        _excepthook(previous, exc_type, exc, tb)

    hook.gvla_hook = True  # type: ignore[attr-defined]
    sys.excepthook = hook
    _installed = True


def check_hooks() -> None:
    """Raise ``RuntimeError`` if LeRobot or draccus changed so that a hook no longer applies."""
    import inspect

    from draccus.parsers import decoding
    from lerobot.utils import import_utils

    problems = []
    if DRACCUS_INSTANTIATE_PREFIX not in inspect.getsource(decoding.decode_dataclass):
        problems.append(
            "draccus.parsers.decoding.decode_dataclass no longer says " + DRACCUS_INSTANTIATE_PREFIX
        )
    source = inspect.getsource(import_utils.get_safe_default_video_backend)
    if TORCHCODEC_MARKER not in source or import_utils.__name__ != TORCHCODEC_LOGGER:
        problems.append(f"{TORCHCODEC_LOGGER}.get_safe_default_video_backend changed its torchcodec warning")
    if problems:
        raise RuntimeError(
            "lerobot_gvla.cli_hooks no longer matches its dependencies: " + "; ".join(problems)
        )
