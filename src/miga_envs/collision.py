"""Collision bit conventions shared by every MJCF piece of a MiGA scene.

MuJoCo lets two geoms collide when ``(contype1 & conaffinity2) or (contype2 & conaffinity1)``.
We use three bits:

- ``STATIC``  table, walls, bins, shelves: collide with objects and grippers, never each other;
- ``DYNAMIC`` free objects and gripper links: collide with everything except suction pads' rules;
- ``PAD``     suction pads: collide with objects only, so an ``adhesion`` actuator on a pad can
  never stick to the table (its contacts with static geometry do not exist).

Arm links are visual only (contype = conaffinity = 0); the gripper is what touches the world.
"""

STATIC_CONTYPE, STATIC_CONAFFINITY = 1, 0
DYNAMIC_CONTYPE, DYNAMIC_CONAFFINITY = 2, 3
PAD_CONTYPE, PAD_CONAFFINITY = 4, 2
VISUAL_CONTYPE, VISUAL_CONAFFINITY = 0, 0

#: a porous object (a felt-covered ball, a sponge): it touches the table, fixtures, other objects
#: and gripper links like any free object, but never a suction pad (``PAD`` bits), so an
#: ``adhesion`` cup finds nothing to hold: the vacuum leaks through the felt (STATIC's contype bit
#: instead of DYNAMIC's)
POROUS_CONTYPE, POROUS_CONAFFINITY = STATIC_CONTYPE, DYNAMIC_CONAFFINITY
