"""Where our wrappers meet LeRobot's private code: read a function's source to check it still calls
what a wrapper relies on, so that a LeRobot upgrade fails loudly instead of leaving a wrapper
silently unused."""

from __future__ import annotations

import inspect
from collections.abc import Callable, Iterable
from typing import Any


def source_of(fn: Callable[..., Any]) -> str:
    """The source text of ``fn``; empty when Python cannot read it (a compiled or frozen module), so
    every check that looks for a call in it reports that call missing."""
    try:
        return inspect.getsource(fn)
    except (OSError, TypeError):
        return ""


def missing_calls(fn: Callable[..., Any], calls: Iterable[str]) -> list[str]:
    """The entries of ``calls`` (source fragments such as ``"self._query_videos("``) that do not
    occur in ``fn``'s source, in the order given."""
    source = source_of(fn)
    return [call for call in calls if call not in source]
