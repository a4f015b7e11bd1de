"""MiGA dataset benchmark: generation throughput and loader throughput.

Generation, for one cell (task x platform x gripper), with rendering (RGB + depth of two cameras)
and without (state only), in one process:

* ``step``: the episode source alone (simulator stepping, rendering, expert), frames kept in memory;
  like ``miga-generate`` it builds the environment twice (layout, then the part) inside the timing;
* ``lerobot``: those frames written by plain ``LeRobotDataset.create / add_frame / save_episode``
  with LeRobot's default encoders and no MiGA feature (what any LeRobot recording pays);
* ``miga``: the same frames through :class:`MigaDatasetWriter` with its defaults (LeRobot's writer
  plus the identity and sub-step columns, the ``miga/`` episode columns and ``meta/miga.json``);
* ``writer:<variant>`` (rendering only): the same frames through :class:`MigaDatasetWriter` with
  each encoding configuration of :data:`WRITER_VARIANTS` (LeRobot's default non-streaming path,
  LeRobot's and MiGA's streaming encoders, AV1 and h264), with the size of the videos;
* ``generate``: ``miga-generate`` end to end with its defaults (stepping and writing interleaved,
  as in production); its writing overhead is ``generate / step - 1`` (goal: <= 25 %);
  ``generate_before``: the same with the previous defaults (non-streaming, AV1);
* ``pool``: ``miga-generate`` with ``--num_workers`` processes (wall clock, worker start-up included).

Times are wall clock and CPU time of this process (all threads, the encoder threads included: CPU
time is more robust on a shared machine); the median of ``--repeats`` interleaved runs is kept.

Loader: ``LeRobotDataset.__getitem__`` (video decoding included) and the parquet rows alone, on a
MiGA dataset and on the same data with every MiGA addition removed (identity and sub-step columns,
their statistics, the ``miga/`` episode columns, ``meta/miga.json``). Goal: ratio >= 0.95.

Run: ``python bench/bench_dataset.py`` (``--source=synthetic`` without the simulator;
``--variants='[]'`` skips the per-configuration writer runs).
"""

from __future__ import annotations

import json
import os
import shutil
import statistics
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

os.environ.setdefault("HF_HUB_OFFLINE", "1")
os.environ.setdefault("SVT_LOG", "1")
os.environ.setdefault("MUJOCO_GL", "egl")


#: MigaDatasetWriter encoding configurations (keyword arguments), measured against stepping
WRITER_VARIANTS: dict[str, dict] = {
    # LeRobot's default path: PNG / TIFF staging of every frame, encoding in save_episode
    "staged_av1": {"streaming_encoding": False, "vcodec": "libsvtav1"},
    "staged_h264": {"streaming_encoding": False, "vcodec": "h264"},
    # LeRobot's StreamingVideoEncoder (one thread per camera, per-frame running statistics)
    "lerobot_streaming_av1": {"streaming_encoder": "lerobot", "vcodec": "libsvtav1"},
    "lerobot_streaming_h264": {"streaming_encoder": "lerobot", "vcodec": "h264"},
    # MiGA's streaming encoder (same videos, exact histogram statistics): h264 is the default
    "streaming_av1": {"vcodec": "libsvtav1"},
    "streaming_h264": {"vcodec": "h264"},
}
#: the writer's configuration before streaming encoding became the default
BEFORE = WRITER_VARIANTS["staged_av1"]


@dataclass
class BenchConfig:
    # expert (miga_envs experts) or synthetic (no simulator)
    source: str = "expert"
    task: str = "FlatCase"
    platform: str = "franka_panda"
    gripper: str = "robotiq_2f85"
    episodes: int = 4
    image_size: int = 128
    # frames per episode: None lets episodes end as in production (success or time limit); a number
    # runs every episode to that length (the env does not stop at success)
    episode_length: int | None = None
    # RGB codec of the MiGA runs: None (the writer's default, h264), h264 or libsvtav1
    vcodec: str | None = None
    # writer configurations measured on the rendered frames (names of WRITER_VARIANTS)
    variants: list[str] = field(default_factory=lambda: list(WRITER_VARIANTS))
    # worker processes for the pooled generation run (0 skips it)
    num_workers: int = 2
    repeats: int = 3
    # frames read per loader measurement (random order, fixed seed)
    loader_frames: int = 300
    workdir: str | None = None
    out: str | None = None


class Timer:
    def __enter__(self):
        self.w, self.c = time.perf_counter(), time.process_time()
        return self

    def __exit__(self, *exc):
        self.wall, self.cpu = time.perf_counter() - self.w, time.process_time() - self.c


def _median(runs: list[dict]) -> dict:
    return {
        k: statistics.median(r[k] for r in runs) if isinstance(runs[0][k], float) else runs[0][k]
        for k in runs[0]
    }


def _plan(cfg: BenchConfig, render: bool, repo_id: str, workers: int = 1, writer: dict | None = None):
    from miga_dataset.generate import GenerationPlan

    if cfg.source == "synthetic":
        length = cfg.episode_length or 100
        options = {
            "image_size": cfg.image_size,
            "render": render,
            "depth": render,
            "episode_length": [length, length],
        }
        task = "SyntheticLift" if cfg.task in ("Minimal", "FlatCase") else cfg.task
    else:
        options = {"image_size": cfg.image_size, "render": render, "depth": render}
        if cfg.episode_length:
            options.update(
                max_steps=cfg.episode_length,
                steps_after_success=cfg.episode_length,
                env_kwargs={"terminate_on_success": False},
            )
        task = cfg.task
    return GenerationPlan(
        repo_id=repo_id,
        tasks=[task],
        platforms=[cfg.platform],
        grippers=[cfg.gripper],
        episodes_per_cell=cfg.episodes,
        episodes_per_part=max(1, -(-cfg.episodes // max(workers, 1))),
        failure_rate=0.0,
        seed=1,
        source=cfg.source,
        source_options=options,
        max_retries=0,
        **{**({"vcodec": cfg.vcodec} if cfg.vcodec else {}), **(writer or {})},
    )


def step_episodes(cfg: BenchConfig, render: bool):
    """The source alone; returns its episodes (header, frames) and the timing."""
    from miga_dataset.generate import resolve_cells
    from miga_dataset.sources import EpisodeSpec, episode_seed, make_source

    plan = _plan(cfg, render, "bench/step")
    warm = make_source(plan.source, **plan.source_options)
    cell = resolve_cells(plan, warm)[0]
    warm.open(cell)
    next(iter(warm.episode(EpisodeSpec(cell, 0, 0, False)).frames()))  # one-off: EGL context, first render
    warm.close()
    episodes = []
    with Timer() as t:
        # what miga-generate does besides writing: build the env for the layout, then for the part
        source = make_source(plan.source, **plan.source_options)
        layout = source.layout(cell)
        source.close()
        source.open(cell)
        for k in range(cfg.episodes):
            ep = source.episode(EpisodeSpec(cell, k, episode_seed(plan.seed, cell, k), False))
            episodes.append((ep.header, list(ep.frames()), ep.success))
    source.close()
    frames = sum(len(f) for _, f, _ in episodes)
    return episodes, layout, cell, {"wall": t.wall, "cpu": t.cpu, "frames": frames}


def write_lerobot(episodes, layout, root: Path) -> dict:
    """Plain LeRobot recording of the same frames (LeRobot's default encoders, no MiGA feature)."""
    from lerobot.datasets import LeRobotDataset

    from miga_dataset.schema import (
        ACTION_KEY,
        ENV_STATE_KEY,
        STATE_KEY,
        depth_key,
        miga_features,
        rgb_key,
    )

    feats = miga_features(layout.image_size, layout.cameras, layout.depth_cameras, layout.env_state_dim)
    feats = {
        k: v for k, v in feats.items() if not k.startswith("observation.gripper") and k != "substep_index"
    }
    with Timer() as t:
        ds = LeRobotDataset.create(
            "bench/lerobot", fps=layout.fps, features=feats, root=root, video_backend="pyav"
        )
        for header, frames, _ in episodes:
            for fr in frames:
                f = {"task": header.instruction, STATE_KEY: fr.state, ACTION_KEY: fr.action}
                if layout.env_state_dim:
                    f[ENV_STATE_KEY] = fr.environment_state
                f.update({rgb_key(c): fr.images[c] for c in layout.cameras})
                f.update({depth_key(c): fr.depth[c][..., None] for c in layout.depth_cameras})
                ds.add_frame(f)
            ds.save_episode(parallel_encoding=False)
        ds.finalize()
    return {"wall": t.wall, "cpu": t.cpu}


def write_miga(episodes, layout, cell, root: Path, **writer) -> dict:
    """The frames through :class:`MigaDatasetWriter` (``writer``: its encoding options)."""
    from miga_dataset.writer import MigaDatasetWriter

    with Timer() as t:
        w = MigaDatasetWriter(
            "bench/miga",
            root,
            fps=layout.fps,
            image_size=layout.image_size,
            cameras=layout.cameras,
            depth_cameras=layout.depth_cameras,
            env_state_dim=layout.env_state_dim,
            **writer,
        )
        for header, frames, success in episodes:
            w.begin_episode(
                platform=cell.platform,
                instance=cell.gripper,
                task=header.instruction,
                task_name=header.task_name,
                category=header.category,
                strategy=header.strategy,
            )
            for fr in frames:
                w.add_frame(
                    state=fr.state,
                    action=fr.action,
                    substep=fr.substep,
                    images=fr.images,
                    depth=fr.depth,
                    environment_state=fr.environment_state,
                )
            w.end_episode(success=success)
        w.commit()
    return {"wall": t.wall, "cpu": t.cpu, "video_mb": _video_mb(root)}


def _video_mb(root: Path) -> float:
    return sum(p.stat().st_size for p in root.glob("videos/**/*.mp4")) / 1e6


def run_generate(
    cfg: BenchConfig, render: bool, root: Path, num_workers: int, writer: dict | None = None
) -> dict:
    from miga_dataset.generate import generate

    plan = _plan(cfg, render, "bench/gen", workers=num_workers, writer=writer)
    s = generate(plan, root, num_workers=num_workers, progress=False)
    return {
        "wall": s["generation_seconds"],
        "cpu": s["generation_cpu_seconds"],
        "merge": s["total_seconds"] - s["generation_seconds"],
        "frames": float(s["new_frames"]),
    }


def strip_miga(src: Path, dst: Path) -> Path:
    """The same LeRobot dataset without anything MiGA adds."""
    import pyarrow.parquet as pq

    from miga_dataset.schema import index_keys

    drop = set(index_keys())
    shutil.copytree(src, dst)
    (dst / "meta" / "miga.json").unlink()
    info = json.loads((dst / "meta" / "info.json").read_text())
    info["features"] = {k: v for k, v in info["features"].items() if k not in drop}
    (dst / "meta" / "info.json").write_text(json.dumps(info, indent=4))
    stats = json.loads((dst / "meta" / "stats.json").read_text())
    (dst / "meta" / "stats.json").write_text(json.dumps({k: v for k, v in stats.items() if k not in drop}))
    for p in dst.glob("data/*/*.parquet"):
        t = pq.read_table(p)
        pq.write_table(t.drop_columns([c for c in t.column_names if c in drop]), p)
    for p in dst.glob("meta/episodes/*/*.parquet"):
        t = pq.read_table(p)
        cols = [
            c
            for c in t.column_names
            if c.startswith("miga/") or (c.startswith("stats/") and c.split("/")[1] in drop)
        ]
        pq.write_table(t.drop_columns(cols), p)
    return dst


def bench_loader(roots: dict[str, Path], cfg: BenchConfig) -> dict:
    from lerobot.datasets import LeRobotDataset

    dsets = {k: LeRobotDataset(f"bench/{k}", root=r, video_backend="pyav") for k, r in roots.items()}
    n = len(next(iter(dsets.values())))
    idx = np.random.default_rng(0).permutation(n)[: min(cfg.loader_frames, n)]
    best = {k: {"getitem": float("inf"), "getitem_cpu": float("inf"), "rows": float("inf")} for k in dsets}
    for _ in range(max(cfg.repeats, 2) + 1):  # interleaved, so both see the same machine load
        for k, ds in dsets.items():
            with Timer() as t:
                for i in idx:
                    ds[int(i)]
            best[k]["getitem"] = min(best[k]["getitem"], t.wall)
            best[k]["getitem_cpu"] = min(best[k]["getitem_cpu"], t.cpu)
            hf = ds.hf_dataset
            with Timer() as t:
                for i in idx:
                    hf[int(i)]
            best[k]["rows"] = min(best[k]["rows"], t.cpu)
    out = {k: {m: len(idx) / v for m, v in b.items()} for k, b in best.items()}  # frames / s
    out["ratio_getitem"] = out["miga"]["getitem"] / out["plain"]["getitem"]
    out["ratio_getitem_cpu"] = out["miga"]["getitem_cpu"] / out["plain"]["getitem_cpu"]
    out["ratio_rows"] = out["miga"]["rows"] / out["plain"]["rows"]
    out["frames"] = len(idx)
    return out


def main(argv: list[str] | None = None) -> dict:
    import draccus

    from miga_dataset.scripts._common import quiet_codecs

    quiet_codecs()
    cfg = draccus.parse(BenchConfig, args=sys.argv[1:] if argv is None else argv)
    # one-off imports (LeRobot's stats module pulls in transformers: seconds) stay out of the timings
    import lerobot.datasets.aggregate
    import lerobot.datasets.compute_stats
    import lerobot.datasets.lerobot_dataset  # noqa: F401

    work = Path(cfg.workdir or tempfile.mkdtemp(prefix="miga-bench-"))
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    results: dict = {"config": asdict(cfg), "cpus": os.cpu_count(), "load_avg": os.getloadavg()}
    gen = {}
    n = 0
    for render in (True, False):
        tag = "render" if render else "state"
        runs: dict[str, list[dict]] = {"step": [], "lerobot": [], "miga": [], "generate": []}
        variants = {v: WRITER_VARIANTS[v] for v in cfg.variants} if render else {}
        for v in variants:
            runs[f"writer:{v}"] = []
        if render:
            runs["generate_before"] = []
        for _ in range(cfg.repeats):  # interleaved repeats
            n += 1
            episodes, layout, cell, st = step_episodes(cfg, render)
            runs["step"].append({k: float(v) for k, v in st.items()})
            runs["lerobot"].append(write_lerobot(episodes, layout, work / f"lr_{n}"))
            runs["miga"].append(write_miga(episodes, layout, cell, work / f"miga_{n}", vcodec=cfg.vcodec))
            for v, kw in variants.items():
                root = work / f"w_{v}_{n}"
                runs[f"writer:{v}"].append(
                    write_miga(episodes, layout, cell, root, **{"vcodec": cfg.vcodec, **kw})
                )
                shutil.rmtree(root, ignore_errors=True)
            del episodes
            runs["generate"].append(run_generate(cfg, render, work / f"gen_{tag}_{n}", num_workers=0))
            if render:
                root = work / f"genb_{tag}_{n}"
                runs["generate_before"].append(run_generate(cfg, render, root, num_workers=0, writer=BEFORE))
        b = {k: _median(v) for k, v in runs.items()}
        frames = b["step"]["frames"]
        g = {"frames": int(frames), **{f"{k}_{m}_s": b[k][m] for k in b for m in ("wall", "cpu")}}
        g["step_frames_per_s"] = frames / b["step"]["wall"]
        g["generate_frames_per_s"] = frames / b["generate"]["wall"]
        g["generate_episodes_per_min"] = 60 * cfg.episodes / b["generate"]["wall"]
        g["step_episodes_per_min"] = 60 * cfg.episodes / b["step"]["wall"]
        for m in ("wall", "cpu"):
            g[f"writing_overhead_{m}"] = b["generate"][m] / b["step"][m] - 1.0
            if "generate_before" in b:
                g[f"writing_overhead_before_{m}"] = b["generate_before"][m] / b["step"][m] - 1.0
            g[f"lerobot_write_ms_per_frame_{m}"] = 1000 * b["lerobot"][m] / frames
            g[f"miga_write_ms_per_frame_{m}"] = 1000 * b["miga"][m] / frames
            g[f"step_ms_per_frame_{m}"] = 1000 * b["step"][m] / frames
        g["writers"] = {
            v: {
                "wall_ms_per_frame": 1000 * b[f"writer:{v}"]["wall"] / frames,
                "cpu_ms_per_frame": 1000 * b[f"writer:{v}"]["cpu"] / frames,
                "over_step_wall": b[f"writer:{v}"]["wall"] / b["step"]["wall"],
                "over_step_cpu": b[f"writer:{v}"]["cpu"] / b["step"]["cpu"],
                "video_mb": b[f"writer:{v}"]["video_mb"],
                "runs_wall_ms_per_frame": [1000 * r["wall"] / frames for r in runs[f"writer:{v}"]],
            }
            for v in variants
        }
        g["merge_s"] = b["generate"]["merge"]
        if cfg.num_workers > 0:
            p = run_generate(cfg, render, work / f"pool_{tag}", num_workers=cfg.num_workers)
            g["pool_workers"] = cfg.num_workers
            g["pool_frames_per_s"] = p["frames"] / p["wall"]
            g["pool_episodes_per_min"] = 60 * cfg.episodes / p["wall"]
        g["runs"] = {k: v for k, v in runs.items() if not k.startswith("writer:")}
        gen[tag] = g
    results["generation"] = gen
    last_gen = work / f"gen_render_{cfg.repeats}"
    results["loader"] = bench_loader({"miga": last_gen, "plain": strip_miga(last_gen, work / "plain")}, cfg)
    results["load_avg_end"] = os.getloadavg()

    print(
        f"\nMiGA dataset benchmark: {cfg.source} {cfg.task}, {cfg.platform} + {cfg.gripper}, "
        f"{cfg.image_size}x{cfg.image_size}, {cfg.episodes} episodes ({gen['render']['frames']} frames), "
        f"{os.cpu_count()} CPUs, load {results['load_avg'][0]:.1f}"
    )
    for tag, g in gen.items():
        print(
            f"  [{tag}] per frame (wall / cpu ms): step {g['step_ms_per_frame_wall']:.1f} / "
            f"{g['step_ms_per_frame_cpu']:.1f}; LeRobot writer {g['lerobot_write_ms_per_frame_wall']:.1f} / "
            f"{g['lerobot_write_ms_per_frame_cpu']:.1f}; MiGA writer {g['miga_write_ms_per_frame_wall']:.1f} / "
            f"{g['miga_write_ms_per_frame_cpu']:.1f}"
        )
        line = (
            f"  [{tag}] stepping {g['step_frames_per_s']:.1f} frames/s ({g['step_episodes_per_min']:.1f} ep/min); "
            f"miga-generate {g['generate_frames_per_s']:.1f} frames/s ({g['generate_episodes_per_min']:.1f} ep/min); "
            f"writing overhead {100 * g['writing_overhead_wall']:+.0f} % wall, "
            f"{100 * g['writing_overhead_cpu']:+.0f} % cpu; merge {g['merge_s']:.1f} s"
        )
        if "pool_frames_per_s" in g:
            line += (
                f"; {g['pool_workers']} workers {g['pool_frames_per_s']:.1f} frames/s "
                f"({g['pool_episodes_per_min']:.1f} ep/min, start-up included)"
            )
        print(line)
        if "writing_overhead_before_wall" in g:
            print(
                f"  [{tag}] miga-generate with the previous defaults (staged, AV1): writing overhead "
                f"{100 * g['writing_overhead_before_wall']:+.0f} % wall, "
                f"{100 * g['writing_overhead_before_cpu']:+.0f} % cpu"
            )
        if g["writers"]:
            print(f"  [{tag}] writer configurations, medians of {cfg.repeats} (ms per frame; x stepping):")
            print(
                f"    {'variant':24s} {'wall':>7s} {'cpu':>7s} {'wall/step':>10s} {'cpu/step':>9s} {'videos MB':>10s}"
            )
            for v, w in g["writers"].items():
                print(
                    f"    {v:24s} {w['wall_ms_per_frame']:7.2f} {w['cpu_ms_per_frame']:7.2f} "
                    f"{w['over_step_wall']:10.2f} {w['over_step_cpu']:9.2f} {w['video_mb']:10.2f}"
                )
    lo = results["loader"]
    print(
        f"  loader getitem: MiGA {lo['miga']['getitem']:.1f} frames/s, plain {lo['plain']['getitem']:.1f} "
        f"frames/s, ratio {lo['ratio_getitem']:.3f} (cpu {lo['ratio_getitem_cpu']:.3f}); parquet rows "
        f"ratio {lo['ratio_rows']:.3f}"
    )
    if cfg.out:
        Path(cfg.out).write_text(json.dumps(results, indent=2))
    if cfg.workdir is None:
        shutil.rmtree(work, ignore_errors=True)
    return results


if __name__ == "__main__":
    main()
