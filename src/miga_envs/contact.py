"""Contact queries: which geoms touch, and how hard (one implementation for tasks and scenes).

A contact counts only while it is active (``data.contact.exclude == 0``): the margin contacts a
suction lip keeps inside its gap do not touch anything.

- :func:`touching`: whether any active contact joins a geom of one set and a geom of another;
- :func:`body_touches`: whether a body touches one of a set of geoms;
- :func:`normal_force`: the summed normal force (N) of those contacts;
- :class:`GripperContacts`: both, with the gripper's geoms as the first set (what a task asks:
  "does the gripper touch this body / these geoms", "how hard does it squeeze").
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np


def geom_mask(model: mujoco.MjModel, geom_ids: np.ndarray | Sequence[int]) -> np.ndarray:
    """Boolean mask over ``model``'s geoms, True at ``geom_ids``."""
    mask = np.zeros(model.ngeom, dtype=bool)
    mask[np.asarray(geom_ids, dtype=int)] = True
    return mask


def body_geom_mask(model: mujoco.MjModel, body_id: int) -> np.ndarray:
    """Boolean mask over ``model``'s geoms, True at the geoms of body ``body_id``."""
    return model.geom_bodyid == body_id


def touching(data: mujoco.MjData, mask_a: np.ndarray, mask_b: np.ndarray) -> bool:
    """Whether an active contact joins a geom of ``mask_a`` and a geom of ``mask_b`` (geom masks,
    see :func:`geom_mask` / :func:`body_geom_mask`)."""
    n = data.ncon
    if n == 0:
        return False
    con = data.contact
    g1, g2 = con.geom1[:n], con.geom2[:n]
    hit = (mask_a[g1] & mask_b[g2]) | (mask_a[g2] & mask_b[g1])
    return bool(np.any(hit & (con.exclude[:n] == 0)))


def normal_force(model: mujoco.MjModel, data: mujoco.MjData, mask_a: np.ndarray, mask_b: np.ndarray) -> float:
    """Sum of the normal forces (N) of the active contacts between ``mask_a`` and ``mask_b`` geoms."""
    total = 0.0
    f6 = np.zeros(6)
    for i in range(data.ncon):
        c = data.contact[i]
        if c.exclude != 0 or c.efc_address < 0:
            continue
        g1, g2 = int(c.geom1), int(c.geom2)
        if (mask_a[g1] and mask_b[g2]) or (mask_a[g2] and mask_b[g1]):
            mujoco.mj_contactForce(model, data, i, f6)
            total += abs(float(f6[0]))
    return total


def body_touches(
    model: mujoco.MjModel, data: mujoco.MjData, body_id: int, geom_ids: np.ndarray | Sequence[int]
) -> bool:
    """Whether body ``body_id`` has an active contact with one of ``geom_ids``."""
    return touching(data, body_geom_mask(model, body_id), geom_mask(model, geom_ids))


class GripperContacts:
    """Contact queries about one gripper in a compiled scene (its geoms: ``gripper_geom_ids``)."""

    def __init__(self, model: mujoco.MjModel, gripper_geom_ids: np.ndarray | Sequence[int]) -> None:
        self.model = model
        self.mask = geom_mask(model, gripper_geom_ids)

    def touches_body(self, data: mujoco.MjData, body_id: int) -> bool:
        """Whether any gripper geom is in active contact with body ``body_id``."""
        return touching(data, self.mask, body_geom_mask(self.model, body_id))

    def touches_geoms(self, data: mujoco.MjData, geom_ids: np.ndarray | Sequence[int]) -> bool:
        """Whether any gripper geom is in active contact with one of ``geom_ids``."""
        return touching(data, self.mask, geom_mask(self.model, geom_ids))

    def normal_force(self, data: mujoco.MjData, body_id: int) -> float:
        """Summed normal force (N) of the active contacts between the gripper and body ``body_id``."""
        return normal_force(self.model, data, self.mask, body_geom_mask(self.model, body_id))
