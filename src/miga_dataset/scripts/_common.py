"""Shared plumbing of the MiGA console scripts: logging, quiet codecs, clear errors."""

from __future__ import annotations

import errno
import logging
import os
import signal
import sys
from collections.abc import Callable, Sequence
from typing import TypeVar

from miga_cli import parse as parse_flags
from miga_dataset.schema import MigaFormatError

T = TypeVar("T")


def quiet_codecs() -> None:
    """Keep libav / SVT-AV1 / x265 from printing their configuration for every video."""
    os.environ.setdefault("SVT_LOG", "1")
    try:
        import av

        av.logging.set_level(av.logging.ERROR)
        # LeRobot hands logging back to libav's own callback after each video: set its level too
        av.logging.set_libav_level(av.logging.ERROR)
    except Exception:  # pragma: no cover - av is a LeRobot dependency
        pass
    try:  # HF datasets prints a progress bar per saved episode
        from datasets.utils.logging import disable_progress_bar

        disable_progress_bar()
    except Exception:  # pragma: no cover
        pass


def _one_line(err: BaseException) -> str:
    return " ".join(str(err).split())


def _os_error_line(err: OSError) -> str:
    """One line for a file-system error: what could not be done, and to which folder."""
    name = err.filename or ""
    what = err.strerror or _one_line(err)
    if isinstance(err, PermissionError) or err.errno in (errno.EROFS, errno.EACCES, errno.EPERM):
        folder = os.path.dirname(os.path.abspath(name)) if name else "the output folder"
        return f"cannot write {name} ({what}); make {folder} writable or choose another folder"
    if err.errno in (errno.ENOSPC, errno.EDQUOT):
        return f"no space left writing {name or 'the output'} ({what}); free some space and re-run"
    return f"{name}: {what}" if name else what


def _quiet_broken_pipe() -> int:
    """The reader of stdout went away (``miga-info | head``): stop, without a traceback."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # the interpreter's final flush must not fail again
    except (OSError, ValueError):
        pass
    return 128 + signal.SIGPIPE


def run[T](
    config_class: type[T], body: Callable[[T], int | None], argv: Sequence[str] | None, prog: str
) -> int:
    """Parse ``argv`` into ``config_class`` and run ``body``.

    Exit codes: what ``body`` returns (0 ok, 1 problems found), 2 for unusable input with one clear
    line on stderr (a bad flag value, a bad ``MIGA_TAXONOMY_PATH``, a folder that cannot be
    written, an unreadable file), 141 when the reader of stdout closed it early.
    """
    from miga_taxonomy import TaxonomyError, default_taxonomy
    from miga_taxonomy.registry import ENV_VAR

    logging.basicConfig(
        level=os.environ.get("MIGA_LOG_LEVEL", "WARNING"), format="%(levelname)s %(name)s: %(message)s"
    )
    quiet_codecs()
    # one line and exit 2 for a value the config cannot take (the project's CLI convention)
    cfg = parse_flags(config_class, argv, prog=prog, argparse_forms=False)
    try:
        try:
            default_taxonomy()  # a bad MIGA_TAXONOMY_PATH is unusable input for every tool
        except TaxonomyError as err:
            value, line = os.environ.get(ENV_VAR) or "", _one_line(err)
            named = line if line.startswith(f"{ENV_VAR}=") else f"{ENV_VAR}={value}: {line}"
            print(f"{prog}: error: {named}", file=sys.stderr)
            return 2
        code = body(cfg)
        sys.stdout.flush()
    except BrokenPipeError:
        return _quiet_broken_pipe()
    except (MigaFormatError, TaxonomyError) as err:
        logging.getLogger(prog).debug("details", exc_info=True)
        print(f"{prog}: error: {_one_line(err)}", file=sys.stderr)
        return 2
    except OSError as err:
        logging.getLogger(prog).debug("details", exc_info=True)
        print(f"{prog}: error: {_os_error_line(err)}", file=sys.stderr)
        return 2
    except Exception as err:
        if type(err).__module__.startswith("pyarrow"):  # an unreadable parquet file, not named by pyarrow
            logging.getLogger(prog).debug("details", exc_info=True)
            print(f"{prog}: error: unreadable parquet file ({_one_line(err)})", file=sys.stderr)
            return 2
        raise
    return int(code or 0)
