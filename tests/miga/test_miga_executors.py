"""miga-generate on datatrove executors: local workers, a failed shard and its resume, Slurm, Ray."""

from __future__ import annotations

import json
import os
import shutil
import signal
import stat
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import dill
import numpy as np
import pytest
from miga_testlib import IMAGE_SIZE, synthetic_plan

from miga_dataset.executors import ExecutorOptions
from miga_dataset.generate import generate, parts_dir_for
from miga_dataset.metadata import MigaMetadata
from miga_dataset.schema import MigaFormatError
from miga_dataset.scripts.generate import main as generate_main
from miga_dataset.sources import SyntheticSource
from miga_dataset.validate import validate_dataset

TASKS, GRIPPERS = ["SyntheticLift", "SyntheticStack"], ["franka_hand", "ur10_suction_cup"]
OPTIONS = {"image_size": IMAGE_SIZE, "render": True, "depth": False, "episode_length": [5, 8]}
# 4 cells x 3 episodes in parts of 1: 12 parts
PLAN = dict(
    tasks=TASKS,
    platforms=["ur10"],
    grippers=GRIPPERS,
    episodes_per_cell=3,
    episodes_per_part=1,
    seed=3,
    failure_rate=0.2,
    source_options=OPTIONS,
)
CLI = ["--repo_id", "test/exec", "--source", "synthetic", "--tasks", f"[{','.join(TASKS)}]"]
CLI += ["--platforms", "[ur10]", "--grippers", f"[{','.join(GRIPPERS)}]", "--episodes_per_cell", "3"]
CLI += ["--episodes_per_part", "1", "--seed", "3", "--failure_rate", "0.2", "--image_size", str(IMAGE_SIZE)]
CLI += ["--depth", "false"]


def _plan(repo_id: str = "test/exec", **kw):
    return synthetic_plan(repo_id, **{**PLAN, **kw})


def _content(root: Path, repo_id: str = "test/exec") -> dict:
    """Every frame's columns, sampled decoded video frames and the episode records of a dataset."""
    from lerobot.datasets import LeRobotDataset

    ds = LeRobotDataset(repo_id, root=root, video_backend="pyav")
    table = ds.hf_dataset.with_format(None)[:]
    n = len(ds)
    video = {
        i: ds[i]["observation.images.front"].numpy() for i in sorted({0, 1, n // 3, n // 2, n - 2, n - 1})
    }
    episodes = [
        (e.task_name, e.instance, e.seed, e.success, e.failure_mode, e.length)
        for e in MigaMetadata(repo_id, root=root).episodes
    ]
    return {"table": table, "video": video, "episodes": episodes}


def _assert_same(a: dict, b: dict) -> None:
    assert a["episodes"] == b["episodes"]
    assert a["table"].keys() == b["table"].keys()
    for key in a["table"]:
        np.testing.assert_array_equal(np.asarray(a["table"][key]), np.asarray(b["table"][key]), err_msg=key)
    assert a["video"].keys() == b["video"].keys()
    for i in a["video"]:
        np.testing.assert_array_equal(a["video"][i], b["video"][i], err_msg=f"video frame {i}")


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> dict:
    """The plan written in one process, as one shard."""
    root = tmp_path_factory.mktemp("ref") / "ds"
    s = generate(_plan(num_shards=1), root, num_workers=0, progress=False)
    assert s["shards"] == 1 and s["new_episodes"] == 12
    content = _content(root)
    assert len(content["episodes"]) == 12 and sum(not e[3] for e in content["episodes"]) > 0
    # meta/stats.json lists its features in name order, so its bytes do not depend on the
    # process's PYTHONHASHSEED (LeRobot's aggregate_stats gathers them in a set)
    stats = json.loads((root / "meta" / "stats.json").read_text())
    assert len(stats) > 5 and list(stats) == sorted(stats)
    return content


def _completions(parts: Path) -> set[int]:
    folder = parts / "logs" / "generate" / "completions"
    return {int(p.name) for p in folder.iterdir()} if folder.is_dir() else set()


def test_local_two_workers_more_shards_than_workers(tmp_path, reference):
    root = tmp_path / "ds"
    opts = ExecutorOptions(executor="local", num_workers=2)
    s = generate(_plan(num_shards=5), root, executor=opts, progress=False)
    assert (s["status"], s["shards"], s["new_episodes"], s["resumed_episodes"]) == ("generated", 5, 12, 0)
    assert s["generation_cpu_seconds"] > 0  # the workers' own CPU time
    assert validate_dataset(root) == [] and not parts_dir_for(root).exists()
    _assert_same(_content(root), reference)  # every planned episode once, frame for frame


def test_failed_shard_resumes_without_loss_or_duplicates(tmp_path, reference, monkeypatch):
    root = tmp_path / "ds"
    parts = parts_dir_for(root)
    real = SyntheticSource.episode

    def broken(self, spec):  # the last cell's second episode fails: shard 3 of 4 dies mid-shard
        if spec.cell.task == "SyntheticStack" and spec.cell.gripper == "ur10_suction_cup" and spec.index == 1:
            raise RuntimeError("simulator crashed")
        return real(self, spec)

    monkeypatch.setattr(SyntheticSource, "episode", broken)
    with pytest.raises(RuntimeError, match="simulator crashed"):
        generate(_plan(num_shards=4), root, num_workers=0, progress=False, keep_parts=True)
    assert not root.exists()
    assert _completions(parts) == {0, 1, 2}  # datatrove's records: the finished shards
    shards = parts / "shards"
    assert sorted(p.name for p in shards.iterdir()) == ["shard-00000", "shard-00001", "shard-00002"]
    kept = {str(p.relative_to(shards)): p.stat().st_mtime_ns for p in shards.rglob("*") if p.is_file()}

    monkeypatch.setattr(SyntheticSource, "episode", real)
    s = generate(_plan(num_shards=4), root, num_workers=0, progress=False, keep_parts=True)
    assert (s["new_episodes"], s["resumed_episodes"]) == (3, 9)
    for rel, mtime in kept.items():
        assert (shards / rel).stat().st_mtime_ns == mtime, f"{rel} was rewritten"
    _assert_same(_content(root), reference)
    assert validate_dataset(root) == []


def _flag_only_handler(signum, frame) -> None:
    """A SIGINT handler that only records the signal, as LeRobot's ProcessSignalHandler installs."""


@pytest.mark.timeout(600)  # without the worker watch, datatrove's pool would wait for the lost task forever
@pytest.mark.parametrize(
    "sigint_before",
    # a flag-only handler installed in-process; SIGINT ignored, as a job that a non-interactive shell
    # starts in the background (`cmd &`) inherits it: both swallowed the watch's interrupt before
    [_flag_only_handler, signal.SIG_IGN],
    ids=["flag_only_handler", "ignored"],
)
def test_a_worker_killed_mid_shard_is_an_error_then_resumes(tmp_path, reference, monkeypatch, sigint_before):
    """SIGKILL one of two local workers while it writes a shard (as the OOM killer would)."""
    import multiprocess

    root = tmp_path / "ds"
    parts = parts_dir_for(root)
    monkeypatch.setenv("MIGA_GENERATE_TEST_DELAY_S", "0.05")  # a frame every 50 ms: shards take a while
    killed: list[int] = []

    def kill_a_writer():
        deadline = time.time() + 240
        while time.time() < deadline and not killed:
            workers = [p for p in multiprocess.active_children() if "PoolWorker" in p.name]
            if len(_completions(parts)) >= 1 and list((parts / "shards").glob("*.tmp")) and workers:
                os.kill(workers[0].pid, signal.SIGKILL)
                killed.append(workers[0].pid)
            time.sleep(0.05)

    killer = threading.Thread(target=kill_a_writer, daemon=True)
    killer.start()
    previous = signal.signal(signal.SIGINT, sigint_before)
    try:
        with pytest.raises(MigaFormatError, match="a worker process died while writing a shard"):
            generate(_plan(num_shards=6), root, executor=ExecutorOptions(num_workers=2), keep_parts=True)
    finally:
        assert signal.getsignal(signal.SIGINT) is sigint_before  # the run put the caller's back
        signal.signal(signal.SIGINT, previous)
    killer.join()
    assert killed and not root.exists()
    done = _completions(parts)
    assert 1 <= len(done) < 6
    monkeypatch.delenv("MIGA_GENERATE_TEST_DELAY_S")
    s = generate(_plan(num_shards=6), root, num_workers=0, progress=False, validate=False)
    assert s["new_episodes"] + s["resumed_episodes"] == 12 and s["resumed_episodes"] == 2 * len(done)
    _assert_same(_content(root), reference)  # nothing lost, nothing twice


# --- Slurm ------------------------------------------------------------------------------------------
def _fake_slurm(bin_dir: Path, record: Path) -> None:
    """``sbatch`` that records each submission (arguments and script) and ``scontrol`` for hostnames."""
    bin_dir.mkdir()
    record.mkdir()
    sbatch = bin_dir / "sbatch"
    sbatch.write_text(
        "#!/bin/bash\n"
        f'n=$(ls "{record}" | grep -c args || true); id=$((1000 + n))\n'
        f'printf "%s\\n" "$@" > "{record}/$id.args"\n'
        f'cp "${{@: -1}}" "{record}/$id.sh"\n'
        'echo "Submitted batch job $id"\n'
    )
    scontrol = bin_dir / "scontrol"
    scontrol.write_text('#!/bin/bash\n[ "$1 $2" = "show hostnames" ] && echo "$3"\n')
    for f in (sbatch, scontrol):
        f.chmod(f.stat().st_mode | stat.S_IEXEC)


def _run_array_task(pik: Path, index: int, monkeypatch) -> None:
    """What ``srun launch_pickled_pipeline executor.pik`` does in array task ``index``."""
    handler = signal.getsignal(signal.SIGUSR1)
    with monkeypatch.context() as m:
        m.setenv("SLURM_ARRAY_TASK_ID", str(index))
        m.setenv("SLURM_NODELIST", "localhost")
        try:
            with open(pik, "rb") as f:
                dill.load(f).run()
        finally:
            signal.signal(signal.SIGUSR1, handler)


def test_slurm_sbatch_scripts_and_the_jobs_they_run(tmp_path, reference, monkeypatch):
    bin_dir, record = tmp_path / "bin", tmp_path / "submitted"
    _fake_slurm(bin_dir, record)
    monkeypatch.setenv("PATH", f"{bin_dir}{os.pathsep}{os.environ['PATH']}")
    root = tmp_path / "ds"
    parts = parts_dir_for(root)
    opts = ExecutorOptions(
        executor="slurm",
        partition="cpu",
        time="01:30:00",
        cpus_per_task=2,
        mem="6G",
        num_workers=2,
        sbatch_args={"account": "robots", "--constraint": "avx2"},
        qos="low",
    )
    summary = generate(_plan(num_shards=3), root, executor=opts, progress=False)
    assert summary["status"] == "submitted" and summary["shards_to_run"] == 3
    assert not root.exists()  # nothing ran: the jobs are only submitted

    # four submissions: the shard array, its stats merge, the merge job, its stats merge
    ids = sorted(int(p.stem) for p in record.glob("*.args"))
    assert len(ids) == 4 and summary["job_ids"] == {"generate": str(ids[0]), "merge": str(ids[2])}
    gen, merge = (record / f"{ids[0]}.sh").read_text(), (record / f"{ids[2]}.sh").read_text()
    gen_pik = parts / "logs" / "generate" / "executor.pik"
    for line in (
        "#SBATCH --partition=cpu",
        "#SBATCH --cpus-per-task=2",
        "#SBATCH --mem-per-cpu=3G",  # 6G per task over 2 CPUs
        "#SBATCH --time=01:30:00",
        "#SBATCH --array=0-2%2",  # 3 shards, at most 2 at once
        "#SBATCH --account=robots",
        "#SBATCH --constraint=avx2",
        "#SBATCH --qos=low",
        "#SBATCH --requeue",
        f"source {Path(sys.prefix) / 'bin' / 'activate'}",
        f"launch_pickled_pipeline {gen_pik}",
    ):
        assert line in gen.splitlines() or any(line in x for x in gen.splitlines()), (line, gen)
    assert "#SBATCH --array=0-0" in merge and str(parts / "logs" / "aggregate" / "executor.pik") in merge
    assert (record / f"{ids[0]}.args").read_text().splitlines()[0] == "--export=ALL,RUN_OFFSET=0"
    assert f"--dependency=afterok:{ids[0]}" in (record / f"{ids[2]}.args").read_text().splitlines()

    # run what the scheduler would: the array tasks (one twice: a requeued task), then the merge
    for i in (0, 2, 1, 2):
        _run_array_task(gen_pik, i, monkeypatch)
    assert _completions(parts) == {0, 1, 2}
    _run_array_task(parts / "logs" / "aggregate" / "executor.pik", 0, monkeypatch)
    assert validate_dataset(root) == []
    _assert_same(_content(root), reference)
    assert not (parts / "shards").exists() and not (parts / "plan.json").exists()  # only logs are left

    # the same command again: complete, nothing submitted, the work folder removed
    assert generate(_plan(num_shards=3), root, executor=opts)["status"] == "complete"
    assert len(list(record.glob("*.args"))) == 4 and not parts.exists()


def test_slurm_resubmits_only_unfinished_shards(tmp_path, monkeypatch, capsys):
    bin_dir, record = tmp_path / "bin", tmp_path / "submitted"
    _fake_slurm(bin_dir, record)
    monkeypatch.setenv("PATH", f"{bin_dir}{os.pathsep}{os.environ['PATH']}")
    root = tmp_path / "ds"
    parts = parts_dir_for(root)
    args = [*CLI, "--root", str(root), "--executor", "slurm", "--partition", "cpu", "--time", "30"]
    args += [
        "--num_shards",
        "4",
        "--tasks",
        "[SyntheticLift]",
        "--grippers",
        "[franka_hand]",
        "--validate",
        "false",
    ]
    args += ["--episodes_per_cell", "4"]
    assert generate_main(args) == 0
    capsys.readouterr()
    pik = parts / "logs" / "generate" / "executor.pik"
    _run_array_task(pik, 1, monkeypatch)  # one array task ran before the allocation ended
    assert generate_main(args) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["shards_to_run"] == 3 and summary["kept_episodes"] == 1
    ranks = json.loads((parts / "logs" / "generate" / "ranks_to_run.json").read_text())
    assert ranks == [0, 2, 3]
    script = (record / f"{summary['job_ids']['generate']}.sh").read_text()
    assert "#SBATCH --array=0-2" in script and "#SBATCH --qos" not in script


# --- Ray --------------------------------------------------------------------------------------------
_RAY_PROBE = """
import ray
ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False)
assert ray.get(ray.remote(lambda: 41).remote()) + 1 == 42
ray.shutdown()
"""


# the module's plan, written by miga-generate's datatrove path on Ray (2 tasks at once, 3 shards)
_RAY_GENERATE = """
import json, sys
sys.path.insert(0, {here!r})
from miga_testlib import synthetic_plan
from miga_dataset.executors import ExecutorOptions
from miga_dataset.generate import generate
plan = synthetic_plan("test/exec", **{{**json.loads({plan!r}), "num_shards": 3}})
opts = ExecutorOptions(executor="ray", num_workers=2, mem_per_cpu_gb=0.5)
s = generate(plan, {root!r}, executor=opts, progress=False)
print(json.dumps({{k: s[k] for k in ("executor", "shards", "new_episodes")}}))
"""


def _run_group(cmd: list[str], timeout: float, env: dict) -> subprocess.CompletedProcess | None:
    """Run ``cmd`` in its own process group; on timeout kill the whole group (Ray's daemons too)."""
    proc = subprocess.Popen(
        cmd, env=env, start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        return None
    return subprocess.CompletedProcess(cmd, proc.returncode, out, err)


# slow: a local Ray instance on the 2-core CI machine sometimes takes its whole 600 s budget to
# start (seen 2026-12-17 in a clean-clone CI run); the process-pool executor test above checks the
# same dataset equality (local two workers vs one process) in the default run
@pytest.mark.slow
@pytest.mark.timeout(900)
def test_ray_local_instance(tmp_path, reference):
    """``--executor=ray`` on a local Ray instance writes the same dataset as one process.

    Ray runs in a child process group with a short session folder, so a Ray that cannot start on this
    machine (a sandbox without the shared memory or sockets it needs) is a skip with Ray's own words,
    and a hang is killed, daemons included, instead of stalling the test run.
    """
    pytest.importorskip(
        "ray", reason="Ray is not installed (the optional extra: pip install 'lerobot_policy_gvla[ray]')"
    )
    ray_tmp = Path(tempfile.mkdtemp(prefix="ray", dir="/tmp"))  # Ray's socket paths must stay < 108 bytes
    env = {**os.environ, "RAY_TMPDIR": str(ray_tmp), "RAY_USAGE_STATS_ENABLED": "0"}
    env.pop("RAY_ADDRESS", None)
    try:
        probe = _run_group([sys.executable, "-c", _RAY_PROBE], timeout=180, env=env)
        if probe is None or probe.returncode != 0:
            said = "no answer in 180 s" if probe is None else (probe.stderr.strip().splitlines() or ["?"])[-1]
            pytest.skip(f"Ray cannot start a local instance on this machine: {said}")
        root = tmp_path / "ds"
        script = _RAY_GENERATE.format(here=str(Path(__file__).parent), plan=json.dumps(PLAN), root=str(root))
        run = _run_group([sys.executable, "-c", script], timeout=600, env=env)
        assert run is not None, "miga-generate --executor=ray did not finish in 600 s"
        assert run.returncode == 0, run.stderr[-3000:]
        summary = json.loads(run.stdout)
        assert (summary["executor"], summary["shards"], summary["new_episodes"]) == ("ray", 3, 12)
    finally:
        shutil.rmtree(ray_tmp, ignore_errors=True)
    _assert_same(_content(root), reference)


# --- bad options ------------------------------------------------------------------------------------
def _ray_missing() -> bool:
    try:
        import ray  # noqa: F401
    except ImportError:
        return True
    return False


BAD = [
    (["--executor", "kubernetes"], "unknown --executor 'kubernetes'; valid: local, slurm, ray"),
    (["--executor", "slurm"], "--executor=slurm needs --partition"),
    (["--executor", "slurm", "--partition", "cpu"], "--executor=slurm needs --time"),
    (["--executor", "slurm", "--partition", "cpu", "--time", "1h"], "--time '1h' is not a Slurm time limit"),
    (
        ["--executor", "slurm", "--partition", "cpu", "--time", "10", "--mem", "lots"],
        "--mem 'lots' is not a memory size",
    ),
    (
        ["--executor", "slurm", "--partition", "cpu", "--time", "10", "--sbatch_args", "{array: 0-3}"],
        "--sbatch_args sets 'array', which the executor writes itself: use --num_shards",
    ),
    (
        ["--executor", "slurm", "--partition", "cpu", "--time", "10", "--push_to", "me/x"],
        "--push_to cannot follow --executor=slurm",
    ),
    (["--partition", "cpu"], "--partition applies to --executor=slurm only (got --executor=local)"),
    (["--ray_address", "ray://head:10001"], "--ray_address applies to --executor=ray only"),
    (
        [
            "--executor",
            "slurm",
            "--partition",
            "cpu",
            "--time",
            "10",
            "--num_shards",
            "2",
            "--shard_index",
            "0",
        ],
        "--executor=slurm runs every shard itself: drop --shard_index",
    ),
    (["--mp_start_method", "threads"], "unknown --mp_start_method 'threads'"),
    (
        ["--executor", "slurm", "--partition", "cpu", "--time", "10", "--num_workers", "-1"],
        "--num_workers must be 0 (no limit) or positive",
    ),
    (["--cpus_per_task", "0"], "--cpus_per_task must be at least 1"),
]


@pytest.mark.parametrize(("extra", "message"), BAD, ids=[m[:30] for _, m in BAD])
def test_bad_executor_options_are_one_line_before_work(tmp_path, capsys, extra, message):
    root = tmp_path / "ds"
    assert generate_main([*CLI, "--root", str(root), *extra]) == 2
    err = capsys.readouterr().err
    lines = [x for x in err.splitlines() if x.strip()]
    assert len(lines) == 1 and lines[0].startswith("miga-generate: error: ") and message in lines[0], err
    assert not root.exists() and not parts_dir_for(root).exists()


def test_slurm_without_sbatch_and_ray_without_the_extra(tmp_path, capsys, monkeypatch):
    root = tmp_path / "ds"
    monkeypatch.setenv("PATH", str(Path(sys.executable).parent))  # no sbatch here
    slurm = ["--executor", "slurm", "--partition", "cpu", "--time", "10"]
    assert generate_main([*CLI, "--root", str(root), *slurm]) == 2
    assert "needs the sbatch command on PATH" in capsys.readouterr().err
    monkeypatch.setenv("SLURM_ARRAY_TASK_ID", "3")  # inside a job of an array
    assert generate_main([*CLI, "--root", str(root), *slurm]) == 2
    assert "submit from a login node, not from inside a Slurm array task" in capsys.readouterr().err
    monkeypatch.delenv("SLURM_ARRAY_TASK_ID")
    if _ray_missing():
        assert generate_main([*CLI, "--root", str(root), "--executor", "ray"]) == 2
        assert "pip install 'lerobot_policy_gvla[ray]'" in capsys.readouterr().err
    assert not root.exists() and not parts_dir_for(root).exists()
