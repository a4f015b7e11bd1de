"""The errors of :mod:`miga_envs`, inside gymnasium's error hierarchy.

Every misuse the package detects raises a :class:`MigaEnvError` (a ``gymnasium.error.Error``).
The specific classes also derive from gymnasium's class for the same misuse and from the
builtin a caller would expect, so ``except gymnasium.error.ResetNeeded``, ``except ValueError``
and ``except MigaEnvError`` all catch them.
"""

from __future__ import annotations

from gymnasium import error as _gym_error

__all__ = ["InvalidActionError", "InvalidEnvArgumentError", "MigaEnvError", "ResetNeededError"]


class MigaEnvError(_gym_error.Error):
    """Base class of every error :mod:`miga_envs` raises for a misuse it detects."""


class ResetNeededError(MigaEnvError, _gym_error.ResetNeeded, RuntimeError):
    """``step()`` was called on an env that has not been reset yet (nothing was stepped)."""


class InvalidActionError(MigaEnvError, _gym_error.InvalidAction, ValueError):
    """An action that is not 7 finite real numbers (the simulation is left untouched)."""


class InvalidEnvArgumentError(MigaEnvError, ValueError):
    """A constructor argument of the env outside its valid range (refused before anything is built)."""
