"""``constrained`` tasks: the space around the object decides how a gripper may reach it.

One module per task, each with the Task class and the expert strategies written for it:

- :mod:`~miga_envs.tasks.constrained.wall_slot`: a long box in a slot between two walls that leave
  no room for open fingers; fingers slide it out of the slot's open end first.
- :mod:`~miga_envs.tasks.constrained.narrow_bin`: a box in a bin tight across one axis; fingers turn
  their closing axis along the bin and reach into the end gaps.
- :mod:`~miga_envs.tasks.constrained.low_shelf`: a box under a low shelf board; every gripper comes
  in from the side and draws it out.
- :mod:`~miga_envs.tasks.constrained.cup_holder`: a can in a tight ring; only its top is exposed.
- :mod:`~miga_envs.tasks.constrained.foam_insert`: a box in a fitted foam pocket.
- :mod:`~miga_envs.tasks.constrained.board_stand`: a thin board upright in a slotted stand.
- :mod:`~miga_envs.tasks.constrained.egg_cup`: a ball on a narrow cup stand; a knocked ball falls.
- :mod:`~miga_envs.tasks.constrained.bottle_rack`: a long bottle in the two cradles of a rack.
- :mod:`~miga_envs.tasks.constrained.ball_channel`: a ball between two rails with no room for a
  finger across the channel.

:mod:`~miga_envs.tasks.constrained.shared` holds what several of them use. Every task uses
:class:`~miga_envs.tasks.base.LiftHoldTask` (the one lift-and-hold success rule, the task's
constraint holding throughout the episode). Fixtures (walls, bins, shelves, holders) are STATIC
geometry (:mod:`miga_envs.collision`); the holders are placed and turned per episode (their pose
is in ``environment_state``). docs/tasks_constrained.md describes all nine.
"""

from miga_envs._moved import moved_attribute


def __getattr__(name: str):  # the names of the old single-module layout, for one release
    return moved_attribute(__name__, name)
