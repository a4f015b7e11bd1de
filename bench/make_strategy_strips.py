"""Frame strips: the expert strategies of a task, one row per gripper, a column per sub-step.

Each row is one seeded expert episode; a column is the last frame of one sub-step, labelled
with the step index and the sub-step.

Default: two grippers' strategies on one task per category, written to
``docs/strategies_<category>.png`` (320 x 240 tiles)::

    MUJOCO_GL=egl .venv/bin/python bench/make_strategy_strips.py            # flat and stacked
    MUJOCO_GL=egl .venv/bin/python bench/make_strategy_strips.py --only flat --seed 3

``--tasks`` (task names and / or categories, as ``bench_expert_success.py --tasks``) writes one
small strip per task, ``docs/strips/<Task>.png``: a row per gripper type the task supports (its
first gripper instance with a model, running the type's default strategy on ``--platform``,
``--seed``; default franka_panda, seed 0), small tiles labelled with the sub-step, each row
titled with the gripper, its type, the strategy and the outcome::

    MUJOCO_GL=egl .venv/bin/python bench/make_strategy_strips.py --tasks flat,stacked,constrained,semantic
    MUJOCO_GL=egl .venv/bin/python bench/make_strategy_strips.py --tasks WallSlot --out_dir /tmp/strips
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np
from PIL import Image, ImageDraw, ImageFont

from miga_cli import Names, parse
from miga_envs.env import MigaEnv
from miga_envs.rollout import run_expert_episode

ROOT = Path(__file__).resolve().parents[1]
#: category -> (task, target object, [(platform, gripper), (platform, gripper)], camera azimuth)
STRIPS = {
    "flat": (
        "FlatCase",
        "case",
        [("franka_panda", "ur10_suction_cup"), ("franka_panda", "franka_hand")],
        200.0,
    ),
    "stacked": ("CoveredBox", "box", [("ur10", "cobot_pump"), ("ur10", "robotiq_3f")], 200.0),
}
W, H = 320, 240
MAX_COLS = 9
#: per-task strips (``--tasks``): tile size (pixels), most columns, palette colours of the PNG
TILE_W, TILE_H = 128, 96
TASK_MAX_COLS = 10
PALETTE_COLORS = 128
#: camera distance (m) of the per-task strips (closer than the default strips' 0.8 m)
TASK_CAMERA_DISTANCE = 0.6


class FreeCamera:
    """A free camera looking at a point of the scene (``render_fn`` of :func:`run_expert_episode`)."""

    def __init__(
        self, env: MigaEnv, lookat: np.ndarray, width: int, height: int, azimuth: float, distance: float = 0.8
    ) -> None:
        self.renderer = mujoco.Renderer(env.model, height, width)
        self.cam = mujoco.MjvCamera()
        self.cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.cam.lookat[:] = lookat
        self.cam.distance, self.cam.elevation, self.cam.azimuth = distance, -22.0, azimuth

    def __call__(self, env: MigaEnv) -> np.ndarray:
        self.renderer.update_scene(env.data, self.cam)
        return self.renderer.render().copy()

    def close(self) -> None:
        self.renderer.close()


def episode_frames(
    task: str,
    obj: str,
    platform: str,
    gripper: str,
    seed: int,
    azimuth: float,
    size: tuple[int, int] = (W, H),
    max_cols: int = MAX_COLS,
    distance: float = 0.8,
):
    """One seeded expert episode: ``[(label, step, last frame)]`` per sub-step (``("start", 0,
    frame)`` first), the strategy and whether the episode succeeded."""
    env = MigaEnv(task=task, platform=platform, gripper=gripper, obs_type="state", image_size=size[0])
    camera: FreeCamera | None = None

    def shoot(u: MigaEnv) -> np.ndarray:
        nonlocal camera
        if camera is None:  # aimed at the object where the reset put it
            lookat = u.object_pose(obj)[0] + [0.0, 0.0, 0.06]
            camera = FreeCamera(u, lookat, size[0], size[1], azimuth, distance)
        return camera(u)

    try:
        ep = run_expert_episode(env, seed, render_fn=shoot)
    finally:
        if camera is not None:
            camera.close()
        env.close()
    assert ep.frames is not None
    segments = [("start", 0, ep.frames[0])] + [(lab, k, ep.frames[k]) for lab, k in ep.segment_ends()]
    if len(segments) > max_cols:  # keep the first, the last and evenly spread sub-steps
        idx = np.unique(np.linspace(0, len(segments) - 1, max_cols).round().astype(int))
        segments = [segments[i] for i in idx]
    return segments, ep.strategy, ep.success


def _font(size: int) -> ImageFont.FreeTypeFont | ImageFont.ImageFont:
    """A scalable font of ``size`` pixels (Pillow's bundled one), legible at the strips' sizes."""
    return ImageFont.load_default(size)


def strip(category: str, seed: int) -> Path:
    task, obj, rows, azimuth = STRIPS[category]
    results = [(p, g, *episode_frames(task, obj, p, g, seed, azimuth)) for p, g in rows]
    cols = max(len(r[2]) for r in results)
    # type sized for 320 px tiles: the strips are read scaled down to a page's width
    head, band = 34, 24
    title_font, label_font = _font(20), _font(16)
    img = Image.new("RGB", (cols * W, len(results) * (H + head)), (255, 255, 255))
    draw = ImageDraw.Draw(img)
    for r, (platform, gripper, segments, strategy, success) in enumerate(results):
        y0 = r * (H + head)
        title = (
            f"{task} | {gripper} on {platform} | strategy: {strategy} | {'success' if success else 'FAILED'}"
            " | tiles: last frame of each sub-step (control step: sub-step)"
        )
        draw.text((6, y0 + 6), title, fill=(0, 0, 0) if success else (200, 0, 0), font=title_font)
        for c, (label, k, frame) in enumerate(segments):
            tile = Image.fromarray(frame)
            d = ImageDraw.Draw(tile)
            d.rectangle((0, 0, W, band - 1), fill=(0, 0, 0))
            d.text((4, 3), _fit(d, f"{k}: {label}", W - 8, label_font), fill=(255, 255, 0), font=label_font)
            img.paste(tile, (c * W, y0 + head))
    out = ROOT / "docs" / f"strategies_{category}.png"
    out.parent.mkdir(parents=True, exist_ok=True)
    img.save(out)
    print(out, [(g, s, ok) for _, g, _, s, ok in results])
    return out


def representative_instances(task: str, platform: str) -> list[tuple[str, str]]:
    """``(gripper type, instance)`` per type the task supports: the type's first taxonomy instance
    with a model that ``platform`` carries."""
    import miga_envs
    from miga_envs.grippers import GRIPPERS
    from miga_envs.robots import gripper_fits
    from miga_taxonomy import default_taxonomy

    tax = default_taxonomy()
    out = []
    task_cls = miga_envs.get_task_class(task)
    for gtype in task_cls.supported_gripper_types():
        inst = [
            n
            for n in tax.instance_names
            if tax.type_of(n) == gtype
            and n in GRIPPERS
            and gripper_fits(platform, n)
            and task_cls.cell_support(n, platform) is None
        ]
        if inst:
            out.append((gtype, inst[0]))
    return out


def target_object(task: str) -> str:
    """The object the task's success rule is about (a lift-and-hold task's ``target``, else the
    task's first object)."""
    import miga_envs
    from miga_envs.tasks.base import LiftHoldTask

    cls = miga_envs.get_task_class(task)
    if issubclass(cls, LiftHoldTask):
        return cls.target
    return next(iter(cls().objects))


def _fit(draw: ImageDraw.ImageDraw, text: str, width: int, font=None) -> str:
    """``text`` cut (with "..") to fit ``width`` pixels in ``font`` (default: Pillow's default)."""
    if draw.textlength(text, font=font) <= width:
        return text
    while text and draw.textlength(text + "..", font=font) > width:
        text = text[:-1]
    return text + ".."


def task_strip(task: str, platform: str, seed: int, out_dir: Path, azimuth: float = 200.0) -> Path:
    """``out_dir/<task>.png``: one row per supported gripper type (see the module docstring)."""
    obj = target_object(task)
    rows = []
    for gtype, gripper in representative_instances(task, platform):
        segments, strategy, success = episode_frames(
            task,
            obj,
            platform,
            gripper,
            seed,
            azimuth,
            size=(TILE_W, TILE_H),
            max_cols=TASK_MAX_COLS,
            distance=TASK_CAMERA_DISTANCE,
        )
        rows.append((gtype, gripper, segments, strategy, success))
    if not rows:
        raise SystemExit(f"{task}: no gripper model of a supported type fits {platform}")
    cols = max(len(r[2]) for r in rows)
    head, bar, top = 16, 14, 18
    title_font, label_font = _font(12), _font(11)
    img = Image.new("RGB", (cols * TILE_W, top + len(rows) * (head + TILE_H)), (255, 255, 255))
    draw = ImageDraw.Draw(img)
    header = f"{task} on {platform}, seed {seed}: last frame of each sub-step (tiles: control step: sub-step)"
    draw.text((4, 2), _fit(draw, header, img.width - 8, title_font), fill=(0, 0, 0), font=title_font)
    for r, (gtype, gripper, segments, strategy, success) in enumerate(rows):
        y0 = top + r * (head + TILE_H)
        outcome = "success" if success else "FAILED"
        title = f"{gripper} ({gtype}) | strategy: {strategy} | {outcome} in {segments[-1][1]} steps"
        draw.text(
            (4, y0 + 1),
            _fit(draw, title, img.width - 8, title_font),
            fill=(0, 0, 0) if success else (200, 0, 0),
            font=title_font,
        )
        for c, (label, k, frame) in enumerate(segments):
            tile = Image.fromarray(frame)
            d = ImageDraw.Draw(tile)
            d.rectangle((0, 0, TILE_W, bar - 1), fill=(0, 0, 0))
            d.text(
                (2, 1), _fit(d, f"{k}: {label}", TILE_W - 4, label_font), fill=(255, 255, 0), font=label_font
            )
            img.paste(tile, (c * TILE_W, y0 + head))
    out_dir.mkdir(parents=True, exist_ok=True)
    out = out_dir / f"{task}.png"
    img.quantize(colors=PALETTE_COLORS).save(out, optimize=True)
    print(out, f"{out.stat().st_size // 1024} KB", [(g, s, ok) for _, g, _, s, ok in rows], flush=True)
    return out


@dataclass
class StripsConfig:
    """The flags of make_strategy_strips.py."""

    # one category only of the default strips: flat or stacked; None: both
    only: str | None = None
    # task names and / or categories, e.g. flat,WallSlot: one strip per task in --out_dir
    tasks: Names | None = None
    # arm of the --tasks strips
    platform: str = "franka_panda"
    # folder of the --tasks strips (also: --out-dir)
    out_dir: str = str(ROOT / "docs" / "strips")
    # episode seed; None: 1 for the default strips, 0 with --tasks
    seed: int | None = None

    def __post_init__(self) -> None:
        if self.only is not None and self.only not in STRIPS:
            raise ValueError(f"--only={self.only!r}: valid: {', '.join(sorted(STRIPS))}")
        if self.only and self.tasks:
            raise ValueError("--only picks a default strip; it does not combine with --tasks")


def parse_args(argv: Sequence[str] | None = None) -> StripsConfig:
    return parse(StripsConfig, argv, prog="bench/make_strategy_strips.py", description=__doc__)


def main(argv: list[str] | None = None) -> None:
    a = parse_args(argv)
    if a.tasks:
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        from bench_expert_success import csv, select_tasks

        for t in select_tasks(csv(a.tasks)):
            task_strip(t["name"], a.platform, 0 if a.seed is None else a.seed, Path(a.out_dir))
        return
    for cat in [a.only] if a.only else sorted(STRIPS):
        strip(cat, 1 if a.seed is None else a.seed)


if __name__ == "__main__":
    main()
