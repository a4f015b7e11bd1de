"""Deprecated import path of the MiGA dataset format, which is now the top-level package
:mod:`miga_dataset`. Kept for one release: ``import lerobot_gvla.miga.schema`` (any submodule)
gives the very module object ``miga_dataset.schema`` (so classes and exceptions compare equal
across the two paths) and warns once with a :class:`DeprecationWarning`.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import warnings

import miga_dataset

_OLD = __name__  # "lerobot_gvla.miga"
_NEW = "miga_dataset"

warnings.warn(
    f"{_OLD} has moved to {_NEW}: import {_NEW} instead (the old path goes in the next release)",
    DeprecationWarning,
    stacklevel=2,
)


class _MovedModules(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Resolves ``lerobot_gvla.miga.<sub>`` to the already-importable ``miga_dataset.<sub>``."""

    def find_spec(self, fullname, path=None, target=None):
        if not fullname.startswith(f"{_OLD}."):
            return None
        new = _NEW + fullname[len(_OLD) :]
        if importlib.util.find_spec(new) is None:
            return None
        return importlib.util.spec_from_loader(fullname, self, is_package=False)

    def create_module(self, spec):
        # the new module itself, not a second copy loaded under the old name
        return importlib.import_module(_NEW + spec.name[len(_OLD) :])

    def exec_module(self, module) -> None:  # already executed under its new name
        return None


if not any(isinstance(finder, _MovedModules) for finder in sys.meta_path):
    sys.meta_path.insert(0, _MovedModules())

# the old package's attributes are the new package's
__all__ = list(getattr(miga_dataset, "__all__", ()))


def __getattr__(name: str):
    return getattr(miga_dataset, name)
