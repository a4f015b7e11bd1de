"""``lerobot-eval`` with a bad ``MIGA_TAXONOMY_PATH`` ends in one line naming the variable, not a traceback.

The real console script (LeRobot's plugin discovery imports the plugin); an entry with missing
fields used to end in a 14-23 frame traceback. The other bad values, the discovery path in this
process and ``lerobot-train`` (the same discovery) are checked in ``tests/taxonomy``.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

from miga_taxonomy.registry import ENV_VAR

BIN = Path(sys.executable).parent


def test_lerobot_eval_with_an_incomplete_entry_is_one_line(tmp_path):
    bad = tmp_path / "my_grippers.toml"
    bad.write_text('[gripper_instance.my_jaw]\ntype = "parallel_jaw"\n')
    env = dict(os.environ, HF_HUB_OFFLINE="1", WANDB_MODE="disabled", **{ENV_VAR: str(bad)})
    env.pop("GVLA_TRACEBACK", None)
    exe = shutil.which("lerobot-eval", path=str(BIN)) or "lerobot-eval"
    args = [exe, "--env.type=miga", "--env.task=Minimal", "--policy.path=outputs/nope", "--policy.device=cpu"]
    proc = subprocess.run(args, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode == 1, proc.stderr[-3000:]
    assert "Traceback" not in proc.stderr, proc.stderr[-3000:]
    assert lines[-1].startswith(
        f"error: {ENV_VAR}={bad}: [gripper_instance.my_jaw] is missing field(s) ['contact', 'dof', "
    ), proc.stderr[-3000:]
    assert "required fields: [" in lines[-1]
    # the taxonomy is read when the plugin is imported: before the arguments (here a bad
    # --policy.path) are parsed, and before any env
    assert "--policy.path" not in proc.stderr
    assert len(lines) <= 6, proc.stderr  # start-up notices (a warning or two) and the reason
