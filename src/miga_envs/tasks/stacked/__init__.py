"""``stacked`` tasks: the target sits on, or under, other objects that must stay as they are.

One module per task, each with the Task class and the expert strategies written for it:

- :mod:`~miga_envs.tasks.stacked.stack_top`: the top box of a pyramid of three.
- :mod:`~miga_envs.tasks.stacked.stacked_books`: a thin, wide book on two others; fingers slide
  it to an overhang and pinch that from the side.
- :mod:`~miga_envs.tasks.stacked.covered_box`: a box hidden under a board that comes off first.
- :mod:`~miga_envs.tasks.stacked.stacked_cans`: one drink can standing on another.
- :mod:`~miga_envs.tasks.stacked.ball_on_glass`: a ball in the mouth of a glass.
- :mod:`~miga_envs.tasks.stacked.pizza_box_on_box`: a pizza box on a smaller carton.
- :mod:`~miga_envs.tasks.stacked.rod_across_blocks`: a rod bridging two blocks.
- :mod:`~miga_envs.tasks.stacked.pot_lid`: a lid on a pot, taken by its knob.
- :mod:`~miga_envs.tasks.stacked.stacked_plates`: the top plate of a stack.

:mod:`~miga_envs.tasks.stacked.shared` holds what several of them use (the "the rest stays put"
constraint). Success rules follow :class:`~miga_envs.tasks.base.LiftHoldTask` (lifted by the
task's height, held, for ``hold_steps`` steps, the constraint holding throughout).
docs/tasks_stacked.md describes all nine.
"""

from miga_envs._moved import moved_attribute


def __getattr__(name: str):  # the names of the old single-module layout, for one release
    return moved_attribute(__name__, name)
