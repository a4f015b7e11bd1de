"""Contact sheet of every gripper on every arm (front and wrist views), plus a build table.

    miga-gallery --out=docs/gallery.png       # or: python -m miga_envs.gallery --out docs/gallery.png
    miga-gallery --platforms=franka_panda,ur5 --grippers=franka_hand --out=/tmp/sheet.png

The table (stdout) gives each combination's model size, gripper mass, build and reset times and
the tcp's distance from its home pose.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from miga_cli import Names, parse
from miga_envs.robots import arm_names
from miga_taxonomy import TaxonomyError, default_taxonomy

LABEL_H = 16
GAP = 4


def _font(size: int):
    from PIL import ImageFont

    for name in ("DejaVuSans.ttf", "DejaVuSans-Bold.ttf", "LiberationSans-Regular.ttf"):
        try:
            return ImageFont.truetype(name, size)
        except OSError:
            continue
    return ImageFont.load_default()


def build_one(
    platform: str, gripper: str, size: int, task: str = "Minimal"
) -> tuple[dict, np.ndarray | None]:
    """Build, reset and render one combination; returns (table row, front|wrist image or None)."""
    from miga_envs.env import MigaEnv

    row = {"platform": platform, "gripper": gripper, "type": default_taxonomy().type_of(gripper)}
    t0 = time.perf_counter()
    try:
        env = MigaEnv(task=task, platform=platform, gripper=gripper, image_size=size, obs_type="rgb")
    except TaxonomyError as err:
        if "no gripper model" in str(err):
            row["status"] = "no model"
            return row, None
        raise
    t_make = time.perf_counter() - t0
    try:
        t1 = time.perf_counter()
        obs, _ = env.reset(seed=0)
        t_reset = time.perf_counter() - t1
        tcp, _ = env.tcp_pose()
        stats = env.scene.stats
        row.update(
            status="ok",
            bodies=stats["bodies"],
            geoms=stats["geoms"],
            actuators=stats["actuators"],
            arm_dof=stats["arm_dof"],
            gripper_dof=env.gripper.dof,
            gripper_kg=float(env.model.body_mass[env.scene.gripper_body_ids].sum()),
            compile_s=env.scene.build_seconds,
            make_s=t_make,
            reset_s=t_reset,
            home_err_mm=float(np.linalg.norm(tcp - env.home_tcp_pos) * 1000),
        )
        image = np.concatenate([obs["pixels"]["front"], obs["pixels"]["wrist"]], axis=1)
    finally:
        env.close()
    return row, image


def contact_sheet(cells: dict[tuple[str, str], np.ndarray | None], platforms, grippers, size: int):
    from PIL import Image, ImageDraw

    cell_w, cell_h = 2 * size, size + LABEL_H
    font, small = _font(14), _font(11)
    tax = default_taxonomy()
    # the label column is as wide as the longest gripper name (plus a margin), so that no name
    # runs into the first picture
    probe = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    widths = [probe.textlength(g, font=font) for g in grippers]
    widths += [probe.textlength(tax.type_of(g), font=small) for g in grippers]
    head_w, head_h = max(130, int(max(widths, default=0)) + 12), 22
    W = head_w + len(platforms) * (cell_w + GAP)
    H = head_h + len(grippers) * (cell_h + GAP)
    sheet = Image.new("RGB", (W, H), (30, 30, 34))
    draw = ImageDraw.Draw(sheet)
    for j, p in enumerate(platforms):
        draw.text((head_w + j * (cell_w + GAP) + 4, 3), p, fill=(240, 240, 240), font=font)
    for i, g in enumerate(grippers):
        y0 = head_h + i * (cell_h + GAP)
        draw.text((4, y0 + size // 2 - 14), g, fill=(240, 240, 240), font=font)
        draw.text((4, y0 + size // 2 + 4), tax.type_of(g), fill=(170, 170, 180), font=small)
        for j, p in enumerate(platforms):
            x0 = head_w + j * (cell_w + GAP)
            img = cells.get((p, g))
            if img is None:
                draw.rectangle([x0, y0, x0 + cell_w - 1, y0 + size - 1], fill=(60, 60, 66))
                draw.text(  # centred in the empty cell, whatever the font
                    (x0 + cell_w // 2, y0 + size // 2),
                    "no model",
                    fill=(200, 120, 120),
                    font=font,
                    anchor="mm",
                )
            else:
                sheet.paste(Image.fromarray(img), (x0, y0))
            draw.text((x0 + 3, y0 + size + 1), "front", fill=(200, 200, 205), font=small)
            draw.text((x0 + size + 3, y0 + size + 1), "wrist", fill=(200, 200, 205), font=small)
    return sheet


def format_table(rows: list[dict]) -> str:
    cols = [
        ("platform", "{}"),
        ("gripper", "{}"),
        ("type", "{}"),
        ("status", "{}"),
        ("bodies", "{}"),
        ("geoms", "{}"),
        ("actuators", "{}"),
        ("arm_dof", "{}"),
        ("gripper_dof", "{}"),
        ("gripper_kg", "{:.2f}"),
        ("compile_s", "{:.3f}"),
        ("make_s", "{:.3f}"),
        ("reset_s", "{:.3f}"),
        ("home_err_mm", "{:.2f}"),
    ]
    cells = [[c for c, _ in cols]]
    for r in rows:
        cells.append([fmt.format(r[c]) if c in r else "-" for c, fmt in cols])
    widths = [max(len(row[k]) for row in cells) for k in range(len(cols))]
    lines = ["  ".join(v.ljust(w) for v, w in zip(row, widths, strict=True)) for row in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


@dataclass
class GalleryConfig:
    """The flags of miga-gallery."""

    # PNG file to write
    out: str = "docs/gallery.png"
    # pixels per camera view (each cell is two views side by side)
    size: int = 160
    # platforms to show, e.g. franka_panda,ur5; None: every arm with a model
    platforms: Names | None = None
    # gripper instances to show, e.g. franka_hand,robotiq_2f85; None: every instance
    grippers: Names | None = None

    def __post_init__(self) -> None:
        if self.size < 1:
            raise ValueError(f"--size={self.size}: give a positive number of pixels per camera view")


def parse_args(argv: Sequence[str] | None = None) -> GalleryConfig:
    """The command line of miga-gallery as its config (exit code 2 with one line for a bad value)."""
    return parse(GalleryConfig, argv, prog="miga-gallery", description=__doc__)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    tax = default_taxonomy()
    platforms = args.platforms or list(arm_names())
    grippers = args.grippers or list(tax.instance_names)
    try:  # an unknown name is a bad flag value: one line, not a traceback
        for p in platforms:
            tax.platform(p)
        for g in grippers:
            tax.instance(g)
    except TaxonomyError as err:
        print(f"miga-gallery: error: {' '.join(str(err).split())}", file=sys.stderr)
        return 2
    rows, cells = [], {}
    for g in grippers:
        for p in platforms:
            row, img = build_one(p, g, args.size)
            rows.append(row)
            cells[(p, g)] = img
            print(f"built {p:13s} + {g:17s} {row['status']}", file=sys.stderr, flush=True)
    sheet = contact_sheet(cells, platforms, grippers, args.size)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    sheet.save(out)
    print(format_table(rows))
    missing = sorted({r["gripper"] for r in rows if r["status"] != "ok"})
    print(
        f"\nwrote {out} ({sheet.width}x{sheet.height}); {sum(r['status'] == 'ok' for r in rows)}/{len(rows)} built"
        + (f"; no model yet for: {', '.join(missing)}" if missing else "")
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
