"""Objects several tasks of different categories use, as mixins of a :class:`~miga_envs.tasks.base.Task`.

- :class:`FeltBall`: a felt-covered ball (a tennis ball), the ``ball`` of FlatBall, EggCup and
  BallChannel.
"""

from __future__ import annotations

import mujoco
import numpy as np

from miga_envs.tasks.helpers import add_free_geom


def felt_ball_novel(rgba: tuple[float, float, float, float]) -> dict:
    """The ``novel`` variant of a held-out ball: smaller, heavier, less grippy, in ``rgba``."""
    return {
        "RADIUS": (0.0285, 0.031),
        "MASS": (0.08, 0.13),
        "BALL_RGBA": rgba,
        "BALL_FRICTION": (0.8, 0.005, 0.0005),
    }


class FeltBall:
    """A felt-covered ball (the task's free object ``ball``): radius and mass drawn per episode
    from :attr:`RADIUS` / :attr:`MASS`, colour :attr:`BALL_RGBA` (the task's own), friction
    :attr:`BALL_FRICTION` (a ``novel`` variant overrides them), and rolling friction (condim 6) so
    a nudge does not send it rolling away."""

    target = "ball"
    RADIUS = (0.031, 0.034)
    MASS = (0.04, 0.09)
    BALL_FRICTION = (1.0, 0.005, 0.0005)
    BALL_RGBA: tuple[float, float, float, float]

    def add_ball(self, spec: mujoco.MjSpec, radius: float, pos) -> None:
        """Add the ball (its size and mass are set per episode: see :meth:`draw_ball`)."""
        add_free_geom(
            self,
            spec,
            "ball",
            mujoco.mjtGeom.mjGEOM_SPHERE,
            (radius, 0.0, 0.0),
            0.06,
            pos,
            rgba=self.BALL_RGBA,
            friction=self.BALL_FRICTION,
        )

    def resist_rolling(self, model: mujoco.MjModel) -> int:
        """Give the ball rolling friction (condim 6); returns its geom id."""
        g = int(self.objects["ball"].geom_ids[0])
        model.geom_condim[g] = 6
        return g

    def draw_ball(self, rng: np.random.Generator) -> tuple[float, float]:
        """This episode's radius and mass, drawn in that order."""
        return float(rng.uniform(*self.RADIUS)), float(rng.uniform(*self.MASS))
