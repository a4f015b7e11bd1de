"""The README's "Use from Python" snippet, run as a user runs it: a fresh interpreter, nothing imported
beforehand, a gvla checkpoint folder saved the way ``lerobot-train`` saves one (weights, config, model
card, pre / post processors)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from gvla_helpers import make_config, make_dataset

from lerobot_gvla.modeling_gvla import GVLAPolicy
from lerobot_gvla.processor_gvla import make_gvla_pre_post_processors

README = Path(__file__).resolve().parents[2] / "README.md"
MARKER = "<!-- readme-python-snippet -->"
README_CHECKPOINT = "outputs/gvla_tiny/checkpoints/last/pretrained_model"
#: appended to the snippet: what it leaves behind must be one finite action of the env's layout
CHECK = """
assert tuple(action.shape) == (1, 7), action.shape
assert torch.isfinite(action).all(), action
print("README-SNIPPET-ACTION", action.tolist())
"""


def readme_snippet() -> str:
    """The fenced Python block right after the marker comment in README.md."""
    text = README.read_text(encoding="utf-8")
    assert MARKER in text, f"README.md lost the {MARKER} marker before its Python snippet"
    match = re.match(r"\s*```python\n(.*?)\n```", text.split(MARKER, 1)[1], flags=re.S)
    assert match, "the README's marker is not followed by a ```python block"
    return match.group(1)


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory) -> Path:
    """A tiny gvla trained one step on a small MiGA-like dataset and saved like a lerobot-train checkpoint."""
    tmp_path = tmp_path_factory.mktemp("readme")
    ds = make_dataset(tmp_path / "ds", episodes=3, frames=6)
    torch.manual_seed(0)
    policy = GVLAPolicy(make_config(), dataset_meta=ds.meta)
    pre, post = make_gvla_pre_post_processors(
        policy.config, dataset_stats=ds.meta.stats, dataset_meta=ds.meta
    )
    item = ds[0]
    batch = {k: (v[None] if isinstance(v, torch.Tensor) else [v]) for k, v in item.items()}
    batch["action"] = batch["action"][:, None].repeat(1, policy.config.chunk_size, 1)
    optimizer = torch.optim.AdamW(policy.get_optim_params(), lr=1e-3)
    loss, _ = policy.forward(pre(batch))
    loss.backward()
    optimizer.step()
    out = tmp_path / "pretrained_model"
    policy.save_pretrained(out)
    pre.save_pretrained(out)
    post.save_pretrained(out)
    return out


def _python(code: str, cwd: Path) -> subprocess.CompletedProcess:
    """``code`` in a fresh interpreter (offline, headless rendering), as a user's script runs."""
    env = dict(os.environ, HF_HUB_OFFLINE="1", MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=cwd, timeout=300
    )


def test_readme_snippet_loads_a_checkpoint_and_acts_in_a_miga_env(checkpoint, tmp_path):
    snippet = readme_snippet()
    assert f'ckpt = "{README_CHECKPOINT}"' in snippet, (
        "the snippet's checkpoint line changed; update the test"
    )
    proc = _python(snippet.replace(README_CHECKPOINT, str(checkpoint)) + CHECK, tmp_path)
    assert proc.returncode == 0, (proc.stdout + proc.stderr)[-4000:]
    assert "README-SNIPPET-ACTION" in proc.stdout


#: what the README says happens without the plugin import, then with it, in one interpreter
WITHOUT_THEN_WITH = """
from lerobot.configs.policies import PreTrainedConfig
from lerobot.processor import PolicyProcessorPipeline
for load in (
    lambda: PreTrainedConfig.from_pretrained(CKPT),
    lambda: PolicyProcessorPipeline.from_pretrained(CKPT, "policy_preprocessor.json"),
):
    try:
        load()
        print("LOADED-WITHOUT-PLUGIN")
    except Exception as err:
        print("REFUSED:", str(err).splitlines()[0])
import lerobot_policy_gvla
assert PreTrainedConfig.from_pretrained(CKPT).type == "gvla"
PolicyProcessorPipeline.from_pretrained(CKPT, "policy_preprocessor.json")
print("LOADED-WITH-PLUGIN")
"""


# slow: documents LeRobot's own refusal (the reason the README imports the plugin); the snippet test
# above covers loading with the import
@pytest.mark.slow
def test_without_the_plugin_import_lerobot_cannot_load_the_checkpoint(checkpoint, tmp_path):
    """The README's reason for ``import lerobot_policy_gvla``: LeRobot's loaders need it."""
    assert "import lerobot_policy_gvla" in readme_snippet()
    proc = _python(f"CKPT = {str(checkpoint)!r}\n" + WITHOUT_THEN_WITH, tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    refused = [line for line in proc.stdout.splitlines() if line.startswith("REFUSED:")]
    assert "LOADED-WITHOUT-PLUGIN" not in proc.stdout and len(refused) == 2, proc.stdout
    assert "Policy type 'gvla'" in refused[0] and "is not registered" in refused[0]
    assert "not found in registry" in refused[1] and "'gvla_" in refused[1]  # a gvla step of the pipeline
    assert proc.stdout.rstrip().endswith("LOADED-WITH-PLUGIN")
