"""``miga-view``: one episode of a MiGA dataset in rerun.

Logged entities: every RGB camera (``cameras/<name>``), depth as a rerun ``DepthImage`` in metres
(``cameras/<name>_depth``), the 3-D end-effector path (``world/eef_path``, the whole path static,
``world/eef`` the current point), the sub-step timeline (``substep`` as a text log whenever the
label changes and ``timeline/substep_index`` as a scalar), the gripper identity (``gripper``, a
static markdown document with platform / type / instance and the numeric descriptor), the
episode's language instruction, state and action scalars.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from miga_dataset.metadata import MigaMetadata
from miga_dataset.schema import ACTION_KEY, STATE_KEY, SUBSTEP_KEY, MigaFormatError, depth_key, rgb_key
from miga_dataset.writer import VIDEO_BACKEND


def _hwc_uint8(t) -> np.ndarray:
    a = t.numpy()
    if a.ndim == 3 and a.shape[0] in (1, 3):
        a = a.transpose(1, 2, 0)
    if a.dtype != np.uint8:
        a = (np.clip(a, 0, 1) * 255).astype(np.uint8)
    return a


def view_episode(
    repo_id: str,
    root: str | os.PathLike | None,
    episode_index: int = 0,
    *,
    save: str | os.PathLike | None = None,
    spawn: bool = True,
    progress: bool = True,
) -> Path | None:
    """Log an episode to rerun; with ``save`` write an ``.rrd`` file instead of spawning a viewer."""
    import rerun as rr
    from lerobot.datasets import LeRobotDataset
    from tqdm import tqdm

    meta = MigaMetadata(repo_id, root=root)
    n = len(meta.episodes)
    if not 0 <= episode_index < n:
        raise MigaFormatError(
            f"--episode_index {episode_index} is out of range: the dataset has episodes 0..{n - 1}"
        )
    ep = meta.episodes[episode_index]
    ds = LeRobotDataset(
        repo_id, root=meta.root, episodes=[episode_index], video_backend=VIDEO_BACKEND, depth_output_unit="m"
    )
    info = meta.info
    rr.init(f"miga/{repo_id}/episode_{episode_index}", spawn=spawn and save is None)

    desc = info.gripper_instances.get(ep.instance, {}).get("descriptor", [])
    fields = ", ".join(f"{k}={v:g}" for k, v in zip(info.descriptor_fields, desc, strict=False))
    rr.log(
        "gripper",
        rr.TextDocument(
            f"### Gripper\n- platform: **{ep.platform}**\n- type: **{ep.type}**\n- instance: **{ep.instance}**\n"
            f"- descriptor: {fields}\n\n### Episode {episode_index}\n- task: {ep.task_name} ({ep.category})\n"
            f"- instruction: *{ep.task}*\n- strategy: {ep.strategy}\n- success: {ep.success}"
            + (f" (failure: {ep.failure_mode})" if ep.failure_mode else ""),
            media_type=rr.MediaType.MARKDOWN,
        ),
        static=True,
    )
    segments = meta.substep_segments(episode_index)
    rr.log(
        "substeps",
        rr.TextDocument(
            "\n".join(
                f"- frames {a}-{b - 1}: **{name}**: {info.substep_descriptions.get(name, '')}"
                for name, a, b in segments
            ),
            media_type=rr.MediaType.MARKDOWN,
        ),
        static=True,
    )
    states = np.stack([ds[i][STATE_KEY].numpy() for i in range(len(ds))]) if len(ds) else np.zeros((0, 8))
    rr.log("world/eef_path", rr.LineStrips3D([states[:, :3]], colors=[[80, 160, 255]]), static=True)

    last_substep = None
    for i in tqdm(range(len(ds)), desc="rerun", disable=not progress):
        item = ds[i]
        rr.set_time("frame_index", sequence=int(item["frame_index"]))
        rr.set_time("timestamp", duration=float(item["timestamp"]))
        for cam in info.cameras:
            if rgb_key(cam) in item:
                rr.log(f"cameras/{cam}", rr.Image(_hwc_uint8(item[rgb_key(cam)])))
        for cam in info.depth_cameras:
            key = depth_key(cam)
            if key in item:
                d = item[key].numpy().reshape(item[key].shape[-2:])
                rr.log(
                    f"cameras/{cam}_depth",
                    rr.DepthImage(d, meter=1.0, colormap=rr.components.Colormap.Viridis),
                )
        s_idx = int(item[SUBSTEP_KEY])
        name = info.substep_vocabulary[s_idx] if 0 <= s_idx < len(info.substep_vocabulary) else f"#{s_idx}"
        if name != last_substep:
            rr.log("substep", rr.TextLog(f"{name}: {info.substep_descriptions.get(name, '')}"))
            last_substep = name
        rr.log("timeline/substep_index", rr.Scalars(float(s_idx)))
        rr.log("world/eef", rr.Points3D([states[i, :3]], radii=0.01, colors=[[255, 120, 40]]))
        rr.log("state", rr.Scalars(item[STATE_KEY].numpy()))
        rr.log("action", rr.Scalars(item[ACTION_KEY].numpy()))
    if save is not None:
        path = Path(save)
        path.parent.mkdir(parents=True, exist_ok=True)
        rr.save(str(path))
        return path
    return None
