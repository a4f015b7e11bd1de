"""LeRobot policies other than gvla through lerobot-eval --env.type=miga, and the sharded sweep.

ACT: a tiny untrained LeRobot ACT checkpoint. pi0.5: LeRobot's PI05 model at the tiny size through
``--policy.type=gvla --policy.gripper_tokenizer=none`` (every gripper component off: the pi0.5
backbone alone); LeRobot's own ``--policy.type=pi05`` has no tiny size and its processor loads the
Hub tokenizer ``google/paligemma-3b-pt-224``, which an offline machine does not have.
"""

from __future__ import annotations

import json

from cli_testlib import TINY_GVLA_ARGS
from conftest import ENV_ARGS, run_tool

# LeRobot's PI05 model with every gripper component off (the stock --policy.type=pi05 has no tiny
# size and loads its tokenizer from the Hub)
TINY_PI05 = [*TINY_GVLA_ARGS, "--policy.backbone=pi05", "--policy.gripper_tokenizer=none"]
CELLS = ["Minimal__franka_panda__franka_hand", "Minimal__franka_panda__cobot_pump"]


def _per_cell(path) -> dict[str, dict]:
    info = json.loads(path.read_text())
    return {t["task_group"]: t["metrics"] for t in info["per_task"]}


def test_act_sweep_over_two_local_tasks_equals_unsharded_lerobot_eval(act_checkpoint, tmp_path):
    common = [f"--policy.path={act_checkpoint}", "--policy.device=cpu", *ENV_ARGS]
    common += ["--eval.n_episodes=2", "--eval.batch_size=1"]
    run_tool("lerobot-eval", *common, f"--output_dir={tmp_path / 'plain'}")
    run_tool("miga-benchmark", *common, f"--output_dir={tmp_path / 'one'}")
    out = run_tool(
        "miga-benchmark",
        *common,
        f"--output_dir={tmp_path / 'sharded'}",
        "--sweep.executor=local",
        "--sweep.tasks=2",
        "--sweep.workers=2",
    )
    assert "0/4 episodes succeeded" in out
    plain, one, sharded = (_per_cell(tmp_path / d / "eval_info.json") for d in ("plain", "one", "sharded"))
    assert list(plain) == list(one) == list(sharded) == CELLS
    for cell in CELLS:
        for key in ("successes", "sum_rewards", "max_rewards"):
            assert plain[cell][key] == one[cell][key] == sharded[cell][key]
        # the same protocol seeds and, episode for episode, the same state trajectories
        assert one[cell]["seeds"] == sharded[cell]["seeds"]
        assert None not in one[cell]["episode_digests"]
        assert one[cell]["episode_digests"] == sharded[cell]["episode_digests"]
        # a trace per episode of what the policy did (8 steps, the untrained ACT lifts nothing)
        traces = one[cell]["episode_traces"]
        assert traces == sharded[cell]["episode_traces"] and len(traces) == 2
        assert all(t["steps"] == 8 and t["strategy"] is None and t["max_lift"] < 0.05 for t in traces)
    assert one[CELLS[0]]["episode_digests"] != one[CELLS[1]]["episode_digests"]
    for rank in (0, 1):  # one shard per executor task; datatrove recorded both as complete
        assert (tmp_path / "sharded" / "shards" / f"shard-{rank:05d}.json").is_file()
    assert len(list((tmp_path / "sharded" / "shards" / "logs" / "completions").iterdir())) == 2
    roll = json.loads((tmp_path / "sharded" / "benchmark.json").read_text())
    assert roll["overall"]["n"] == 4 and (tmp_path / "sharded" / "benchmark.png").is_file()
    # a plain lerobot-eval run rolls up the same way
    run_tool("miga-benchmark", f"--rollup={tmp_path / 'plain' / 'eval_info.json'}")
    assert json.loads((tmp_path / "plain" / "benchmark.json").read_text())["cell"] == roll["cell"]


def test_tiny_pi05_through_lerobot_eval(tmp_path):
    run_tool(
        "lerobot-eval",
        *TINY_PI05,
        *ENV_ARGS,
        "--eval.n_episodes=1",
        "--eval.batch_size=1",
        f"--output_dir={tmp_path}",
    )
    per_cell = _per_cell(tmp_path / "eval_info.json")
    assert list(per_cell) == CELLS and all(len(m["successes"]) == 1 for m in per_cell.values())
