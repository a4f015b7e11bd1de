"""Named groups of the built-in gripper types, the one home of the type tuples that tasks and
strategies declare (``Task.gripper_types``, :func:`miga_envs.experts.register_strategy`).

A task or strategy that accepts a group not named here spells its own tuple: these are the groups
that recur. The types themselves are the taxonomy's (``miga_taxonomy``, ``[gripper_type.*]``);
this module only names sets of them, in the order the task docs list them. It imports nothing, so
every module of the simulator can use it.
"""

from __future__ import annotations

#: every built-in gripper type, in the docs' column order
ALL_TYPES = ("parallel_jaw", "three_finger", "soft", "suction", "dexterous")
#: the types that grasp with fingers (everything but the vacuum cup)
FINGERED_TYPES = ("parallel_jaw", "three_finger", "soft", "dexterous")

__all__ = ["ALL_TYPES", "FINGERED_TYPES"]
