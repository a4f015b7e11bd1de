"""The gripper registry: gripper classes are discovered, not listed.

Every :class:`~miga_envs.grippers.base.Gripper` subclass that sets its own ``name`` in its class
body registers itself when the class is defined (``Gripper.__init_subclass__``): the built-in
models when :mod:`miga_envs.grippers` is imported, a user's when their module is. A subclass that
does not set ``name`` (an intermediate base such as ``SuctionCup`` or ``ServoGripper``, or a variant
of a registered gripper) does not register; two classes under one name are an error naming both.

A user's gripper module is imported by naming it in :data:`MODULES_ENV_VAR`
(``MIGA_GRIPPER_MODULES=mypkg.my_gripper``, several separated by commas), which every lookup
(:data:`GRIPPERS`, :func:`make_gripper`) re-reads, or by importing it before the lookup. Its
instance name must also be in the taxonomy (a ``[gripper_instance.<name>]`` entry in a file named
by ``MIGA_TAXONOMY_PATH``). See docs/grippers.md, "Add your own gripper".
"""

from __future__ import annotations

import importlib
import os
from collections.abc import Iterator, Mapping
from typing import TYPE_CHECKING

from miga_taxonomy import TaxonomyError, default_taxonomy

if TYPE_CHECKING:  # pragma: no cover
    from miga_envs.grippers.base import Gripper

#: the environment variable naming the user's gripper modules (comma separated)
MODULES_ENV_VAR = "MIGA_GRIPPER_MODULES"

#: instance name -> class, in registration order (written only by ``Gripper.__init_subclass__``)
_CLASSES: dict[str, type[Gripper]] = {}


def class_path(cls: type) -> str:
    """``module.QualName`` of a class, how the registry's errors name it."""
    return f"{cls.__module__}.{cls.__qualname__}"


def add(cls: type[Gripper], name: str) -> None:
    """Register ``cls`` under ``name``; another class under that name is a ``GripperError``.

    The same class defined again (its module re-imported or reloaded: the same ``module.QualName``)
    replaces the old definition.
    """
    known = _CLASSES.get(name)
    if known is not None and class_path(known) != class_path(cls):
        from miga_envs.grippers.base import GripperError

        raise GripperError(
            f"gripper name {name!r} is registered twice: by {class_path(known)} and by "
            f"{class_path(cls)}; every gripper class needs its own name (and its own "
            f"[gripper_instance.<name>] taxonomy entry)"
        )
    _CLASSES[name] = cls


def import_gripper_modules() -> None:
    """Import the modules :data:`MODULES_ENV_VAR` names (read on every call; imported once).

    A module that cannot be imported is a one-line :class:`TaxonomyError` naming the variable as
    it was set, like a bad ``MIGA_TAXONOMY_PATH``.
    """
    value = os.environ.get(MODULES_ENV_VAR, "")
    for module in (m.strip() for m in value.split(",")):
        if not module:
            continue
        try:
            importlib.import_module(module)
        except Exception as err:  # the user's module may fail in any way: name it and the variable
            raise TaxonomyError(
                f"{MODULES_ENV_VAR}={value}: cannot import gripper module {module!r} "
                f"({type(err).__name__}: {err}); valid: importable module names separated by commas, "
                f"each defining Gripper subclasses, e.g. {MODULES_ENV_VAR}=mypkg.my_gripper"
            ) from err


def _names() -> list[str]:
    """Registered names: taxonomy order first, then names the taxonomy lacks (registration order)."""
    order = {n: i for i, n in enumerate(default_taxonomy().instance_names)}
    return sorted(_CLASSES, key=lambda n: order.get(n, len(order)))  # stable: extras keep their order


class GripperRegistry(Mapping):
    """Read-only view ``instance name -> Gripper class`` of every registered gripper.

    Each lookup first imports the modules :data:`MODULES_ENV_VAR` names; iteration follows the
    taxonomy's instance order.
    """

    def __getitem__(self, name: str) -> type[Gripper]:
        import_gripper_modules()
        return _CLASSES[name]

    def __contains__(self, name: object) -> bool:
        import_gripper_modules()
        return name in _CLASSES

    def __iter__(self) -> Iterator[str]:
        import_gripper_modules()
        return iter(_names())

    def __len__(self) -> int:
        import_gripper_modules()
        return len(_CLASSES)

    def __repr__(self) -> str:
        return f"GRIPPERS({{{', '.join(f'{n!r}: {self[n].__name__}' for n in self)}}})"


#: instance name -> class of every registered gripper (read-only; see :class:`GripperRegistry`)
GRIPPERS: Mapping[str, type[Gripper]] = GripperRegistry()


def make_gripper(name: str) -> Gripper:
    """A fresh gripper for taxonomy instance ``name``; an unknown name lists the valid ones."""
    import_gripper_modules()
    tax = default_taxonomy()
    if name not in _CLASSES:
        known = set(_CLASSES)
        if name in tax.instance_names:
            raise TaxonomyError(
                f"gripper instance {name!r} is in the taxonomy but has no gripper model; "
                f"gripper instances with a model: {', '.join(sorted(known))} (a model is a Gripper "
                f"subclass with name = {name!r}, in a module named by {MODULES_ENV_VAR} or imported "
                f"first; docs/grippers.md, 'Add your own gripper')"
            )
        raise TaxonomyError(
            f"unknown gripper instance {name!r}; known gripper instances: {', '.join(sorted(known))}"
        )
    cls = _CLASSES[name]
    if name not in tax.instance_names:
        raise TaxonomyError(
            f"gripper class {class_path(cls)} has name {name!r}, which is not a gripper instance of the "
            f"taxonomy; add a [gripper_instance.{name}] table to a TOML file and point "
            f"MIGA_TAXONOMY_PATH at it (docs/grippers.md, 'Add your own gripper')"
        )
    return cls()
