"""``flat`` (singulated) tasks: one object alone, whose geometry decides which contact works.

One module per task, each with the Task class and the expert strategies written for it:

- :mod:`~miga_envs.tasks.flat.flat_case`: a thin DVD case on a low stand; a cup lifts it from above,
  fingers push it over the stand's edge and pinch the overhang from the side.
- :mod:`~miga_envs.tasks.flat.flat_ball`: a felt-covered ball; no cup seals on it, enclosing grippers
  take it.
- :mod:`~miga_envs.tasks.flat.flat_can`: a can lying on its side, free to roll; fingers close across
  its diameter, a cup seals along its top line.
- :mod:`~miga_envs.tasks.flat.flat_sponge`: a porous sponge; fingers close across its width.
- :mod:`~miga_envs.tasks.flat.flat_remote`: a TV remote longer than every aperture.
- :mod:`~miga_envs.tasks.flat.flat_tin`: a biscuit tin wider than a parallel jaw's opening.
- :mod:`~miga_envs.tasks.flat.flat_board`: a cutting board on a stand (as FlatCase, wider).
- :mod:`~miga_envs.tasks.flat.flat_bottle`: an upright bottle that must stay upright.
- :mod:`~miga_envs.tasks.flat.flat_soap`: a wet bar of soap (friction 0.3).

:mod:`~miga_envs.tasks.flat.shared` holds what several of them use. Every task derives from
:class:`~miga_envs.tasks.base.LiftHoldTask`: success is the target lifted by the task's height
above its rest pose, touched by the gripper, for ``hold_steps`` consecutive control steps, with
every part of the task's constraint holding throughout the episode (a constraint part that fails
once stays failed). docs/tasks_flat.md describes all nine with their measured expert success.
"""

from miga_envs._moved import moved_attribute


def __getattr__(name: str):  # the names of the old single-module layout, for one release
    return moved_attribute(__name__, name)
