"""``semantic`` tasks: what the object is for decides where and how hard it may be held.

One module per task, each with the Task class and the expert strategies written for it:

- :mod:`~miga_envs.tasks.semantic.upright_cup`: a filled cup lifted by its body, never its rim,
  staying upright.
- :mod:`~miga_envs.tasks.semantic.tool_handle`: a hammer-like tool lifted by its handle, never
  touching its head.
- :mod:`~miga_envs.tasks.semantic.fragile_box`: a box crushed by more than its crush force.
- :mod:`~miga_envs.tasks.semantic.hot_pan`: a saucepan lifted by its handle, never its hot body.
- :mod:`~miga_envs.tasks.semantic.ripe_fruit`: a tomato bruised by more than its bruise force.
- :mod:`~miga_envs.tasks.semantic.wet_paint_box`: a box lifted without touching its painted top.
- :mod:`~miga_envs.tasks.semantic.loose_lid_jar`: a jar lifted by the jar, not its loose lid.
- :mod:`~miga_envs.tasks.semantic.paint_bucket`: a bucket lifted by its bail handle.
- :mod:`~miga_envs.tasks.semantic.kitchen_knife`: a knife lifted by its handle, never its blade.

:mod:`~miga_envs.tasks.semantic.shared` holds what several of them use (the force-limited closes,
the gentle lift). The rules track their constraint over the whole episode (from the end of the
settling steps): ``info`` reports the running record (``max_tilt_deg``, ``rim_contact``,
``head_contact``, ``max_grip_force``) next to the current values; see
:class:`~miga_envs.tasks.base.LiftHoldTask` for the shared lift-and-hold part of the rule.
docs/tasks_semantic.md describes all nine.
"""

from miga_envs._moved import moved_attribute


def __getattr__(name: str):  # the names of the old single-module layout, for one release
    return moved_attribute(__name__, name)
