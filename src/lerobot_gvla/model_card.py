"""The model card (README.md) of a gvla checkpoint.

LeRobot's own model card (its template, the training and dataset sections) with what a gvla user
needs on top: the base model (the backbone checkpoint the run started from), the gripper
vocabulary and the grippers the checkpoint was trained on, the gripper it assumes when an
observation carries none, the cameras the policy actually reads (depth streams of a MiGA dataset
stay out), the action / state layout it was trained on (``trained_layout``: layout name, dimension,
the feature names when they are few), the rollout command and the fine-tune habit
(``--policy.path=<this checkpoint>`` on data of that layout, ``--policy.init_from`` on another); and
a warning when a ``backbone_size=full`` model started from random weights. Both the card that
``save_pretrained`` writes next to the weights and the one a hub push uploads say how to install and
import the plugin, and name the training datasets (``trained_datasets`` of the config) in their
``datasets`` metadata.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path
from typing import Any

logger = logging.getLogger(__name__)

RANDOM_WEIGHTS_WARNING = (
    "backbone_size='full' with no pretrained_backbone, no init_from and no pretrained_path: the "
    "backbone starts from random weights, which needs far more data and steps than fine-tuning; set "
    "--policy.pretrained_backbone=lerobot/pi05_base (or lerobot/pi0_base for backbone=pi0), "
    "--policy.init_from=<gvla checkpoint> or --policy.path=<gvla checkpoint>"
)

DEFAULT_BACKBONE_CHECKPOINTS = {"pi05": "lerobot/pi05_base", "pi0": "lerobot/pi0_base"}

#: the distribution a user installs (pyproject's name) and the module that registers gvla with LeRobot
DISTRIBUTION = "lerobot_policy_gvla"
INSTALL_LINE = f"pip install {DISTRIBUTION}"
IMPORT_LINE = f"import {DISTRIBUTION}"

#: LeRobot robot types of the taxonomy's platforms that LeRobot drives over a serial port; the rollout
#: example of a joint-position checkpoint trained on one of these arms names it
LEROBOT_ROBOT_TYPES = {"so100": "so100_follower", "so101": "so101_follower", "koch": "koch_follower"}


def record_trained_dataset(config: Any, dataset_meta: Any | None) -> None:
    """Training (a policy built with its dataset): add the dataset's repo id to ``trained_datasets``."""
    repo_id = getattr(dataset_meta, "repo_id", None)
    if not repo_id:
        return
    known = list(getattr(config, "trained_datasets", None) or [])
    if repo_id not in known:
        config.trained_datasets = [*known, str(repo_id)]


def card_datasets(config: Any, dataset_repo_id: str | None = None) -> list[str]:
    """The datasets a card names: those the checkpoint recorded, then ``dataset_repo_id`` (a push's)."""
    out = [str(d) for d in (getattr(config, "trained_datasets", None) or [])]
    if dataset_repo_id and dataset_repo_id not in out:
        out.append(str(dataset_repo_id))
    return out


def random_weights_warning(config: Any) -> str | None:
    """The warning text when ``config`` trains a full-size backbone from random weights, else None."""
    if getattr(config, "backbone_size", None) != "full":
        return None
    if config.pretrained_backbone or config.init_from or config.pretrained_path:
        return None
    return RANDOM_WEIGHTS_WARNING


def _is_hub_id(name: str | os.PathLike | None) -> bool:
    if not name:
        return False
    s = str(name)
    return s.count("/") == 1 and not s.startswith((".", "/", "~")) and not Path(s).exists()


def base_model(config: Any) -> str | None:
    """Where the weights came from: ``init_from``, ``pretrained_backbone`` or ``pretrained_path``."""
    for name in (config.init_from, config.pretrained_backbone, config.pretrained_path):
        if name:
            return str(name)
    return None


def base_model_flags(config: Any) -> str | None:
    """The ``lerobot-train`` flags of a new gvla run from the card's base model (None: ``--policy.path``)."""
    if config.init_from:
        return f"--policy.type=gvla --policy.init_from={config.init_from}"
    if config.pretrained_backbone:
        return f"--policy.type=gvla --policy.pretrained_backbone={config.pretrained_backbone}"
    return None  # the base model is the gvla checkpoint itself (pretrained_path): --policy.path is right


def used_cameras(config: Any) -> list[str]:
    """The camera features the policy reads (RGB; no depth, no padding ``empty_camera_*``)."""
    return [k for k in (config.image_features or {}) if ".empty_camera_" not in k]


def dropped_streams(config: Any, dataset_meta: Any | None) -> list[str]:
    """Visual streams of the dataset that the policy does not read (a MiGA dataset's depth maps)."""
    if dataset_meta is None:
        return []
    used = set(config.image_features or {})
    return [k for k in getattr(dataset_meta, "camera_keys", []) if k not in used]


def _camera_spec(cameras: list[str]) -> str:
    """``--robot.cameras`` entries (OpenCV, 640x480 at 30 fps) for the policy's camera names."""
    names = [c.split(".")[-1] for c in cameras] or ["front"]
    return ", ".join(
        f"{n}: {{type: opencv, index_or_path: {i}, width: 640, height: 480, fps: 30}}"
        for i, n in enumerate(names)
    )


#: a layout's feature names are listed on the card up to this many
MAX_LISTED_NAMES = 12


def layout_phrase(entry: dict[str, Any] | None) -> str:
    """``joint_pos``, 6-D: `shoulder_pan.pos`, ... for one ``trained_layout`` entry (names when few)."""
    if not entry:
        return "not recorded"
    layout, dim, names = entry.get("layout") or "?", entry.get("dim"), entry.get("names")
    text = f"`{layout}`" + (f", {dim}-D" if dim is not None else "")
    if names and len(names) <= MAX_LISTED_NAMES:
        text += ": " + ", ".join(f"`{n}`" for n in names)
    elif names:
        text += f" ({len(names)} names, see `trained_layout` in config.json)"
    return text


def _layout_lines(trained: dict[str, Any] | None) -> list[str]:
    if not trained:
        return [
            "Not recorded (a checkpoint from before layouts were recorded): the data it meets is not "
            "checked against the training layout."
        ]
    state, action = trained.get("state") or {}, trained.get("action") or {}
    return [
        f"- **state** (`observation.state`): {layout_phrase(state)}",
        f"- **action**: {layout_phrase(action)}",
        "",
        "`--policy.path=<this checkpoint>` runs and fine-tunes on this layout only: `lerobot-train` on a "
        "dataset of another layout, `lerobot-eval` on an environment with another action dimension and "
        "`lerobot-rollout` on a robot whose state has another dimension are refused before a step or an action. "
        "Data of another layout is a new run: `--policy.type=gvla --policy.init_from=<this checkpoint>`.",
    ]


def _trained_platforms(config: Any) -> list[str]:
    fixed = getattr(config, "fixed_gripper", None) or {}
    found = [g["platform"] for g in (getattr(config, "trained_grippers", None) or []) if g.get("platform")]
    if fixed.get("platform"):
        found.insert(0, fixed["platform"])
    return list(dict.fromkeys(found))


def rollout_robot_type(config: Any) -> str | None:
    """The LeRobot ``--robot.type`` this checkpoint runs on, when it is certain, else None.

    Only a joint-position checkpoint trained on one arm that LeRobot drives (``so101`` ->
    ``so101_follower``, ...) names one: an eef-delta checkpoint's state is the simulator's end-effector
    pose, which no LeRobot arm reports, and a native layout is whatever robot recorded it.
    """
    state = (getattr(config, "trained_layout", None) or {}).get("state") or {}
    platforms = _trained_platforms(config)
    if state.get("layout") != "joint_pos" or len(platforms) != 1:
        return None
    return LEROBOT_ROBOT_TYPES.get(platforms[0])


def _env_selection(config: Any) -> str:
    """``--env.grippers=... --env.platforms=...`` of the trained grippers (placeholders when unknown)."""
    grippers = getattr(config, "trained_grippers", None) or []
    instances = list(dict.fromkeys(g["instance"] for g in grippers if g.get("instance")))
    platforms = _trained_platforms(config)
    return (
        f"--env.grippers='[{','.join(instances) or '<gripper>'}]' "
        f"--env.platforms='[{','.join(platforms) or '<arm>'}]'"
    )


def _install_lines(ckpt: str) -> list[str]:
    """How to install the plugin and load the checkpoint from Python."""
    return [
        "### Install and load",
        "",
        f"The `gvla` policy type comes from the LeRobot plugin `{DISTRIBUTION}`; install it next to LeRobot:",
        "",
        "```bash",
        INSTALL_LINE,
        "```",
        "",
        "LeRobot's commands (`lerobot-train`, `lerobot-eval`, `lerobot-rollout`) import installed plugins "
        "themselves. From Python, import it before loading the checkpoint (otherwise LeRobot answers "
        "`Policy type 'gvla' ... is not registered`):",
        "",
        "```python",
        f"{IMPORT_LINE}  # registers the gvla policy, its processors and the miga env with LeRobot",
        "from lerobot.policies.factory import make_pre_post_processors",
        "from lerobot_gvla.modeling_gvla import GVLAPolicy",
        "",
        f'policy = GVLAPolicy.from_pretrained("{ckpt}")',
        f'preprocessor, postprocessor = make_pre_post_processors(policy.config, pretrained_path="{ckpt}")',
        "```",
    ]


def _grippers_table(grippers: list[dict[str, str]]) -> str:
    rows = ["| platform | type | instance |", "|---|---|---|"]
    rows += [f"| {g['platform']} | {g['type']} | {g['instance']} |" for g in grippers]
    return "\n".join(rows)


def gvla_card_section(
    config: Any,
    dataset_repo_id: str | None = None,
    dataset_meta: Any | None = None,
    checkpoint: str | None = None,
) -> str:
    """The gvla part of the card as Markdown (``checkpoint``: the name users pass as ``--policy.path``)."""
    ckpt = checkpoint or getattr(config, "repo_id", None) or "<this checkpoint>"
    recorded = card_datasets(config, dataset_repo_id)
    data = dataset_repo_id or (recorded[-1] if recorded else "<your MiGA dataset>")
    parts = ["## GVLA", ""]
    warning = random_weights_warning(config)
    if warning is not None:
        parts += [f"> **Warning:** {warning}.", ""]
    source = base_model(config)
    parts.append(
        f"- **Backbone:** {config.backbone} ({config.backbone_size}); "
        + (f"**base model:** `{source}`" if source else "**base model:** none (random initial weights)")
    )
    parts.append(f"- **Gripper tokenizer:** `{config.gripper_tokenizer}`; train mode `{config.train_mode}`")
    cams = used_cameras(config)
    dropped = dropped_streams(config, dataset_meta)
    parts.append(
        "- **Cameras used:** "
        + (", ".join(f"`{c}`" for c in cams) or "none")
        + (f" (not read: {', '.join(f'`{d}`' for d in dropped)})" if dropped else "")
    )
    parts += ["", *_install_lines(ckpt)]
    vocab = config.gripper_vocabulary or {}
    if vocab:
        parts += ["", "### Gripper vocabulary", ""]
        types = config.gripper_instance_types or {}
        parts.append(f"- platforms: {', '.join(vocab.get('platform', []))}")
        parts.append(f"- types: {', '.join(vocab.get('type', []))}")
        parts.append(
            "- instances: " + ", ".join(f"{n} ({types.get(n, '?')})" for n in vocab.get("instance", []))
        )
    parts += ["", "### Action / state layout", ""]
    parts += _layout_lines(getattr(config, "trained_layout", None))
    parts += ["", "### Trained grippers", ""]
    if config.trained_grippers:
        parts.append(_grippers_table(config.trained_grippers))
    else:
        parts.append("Not recorded.")
    fixed = config.fixed_gripper
    parts += ["", "### Running it", ""]
    if fixed:
        parts.append(
            f"Observations without `observation.gripper.*` (a real robot) run as the gripper "
            f"`{fixed['platform']}` / `{fixed['type']}` / `{fixed['instance']}` (`fixed_gripper`); "
            "no extra flag is needed."
        )
    else:
        parts.append(
            "Observations without `observation.gripper.*` (a real robot) need the gripper: add "
            "`--policy.fixed_gripper='{platform: ..., type: ..., instance: ...}'`."
        )
    state = (getattr(config, "trained_layout", None) or {}).get("state") or {}
    robot = rollout_robot_type(config)
    if state.get("layout") not in (None, "joint_pos") and state.get("dim") is not None:
        simulated = str(state["layout"]).startswith("miga_eef")
        refused = (
            " LeRobot's arms report joint positions (an SO-101 follower's state is its 6 `<joint>.pos` values) "
            "and are refused at the first observation; on such an arm, record data in its layout and start a "
            "new run from these weights (`--policy.init_from`, below)."
            if simulated
            else ""
        )
        parts += [
            "",
            f"Its state layout is `{state['layout']}` ({state['dim']}-D): the robot's `observation.state` must "
            f"have these {state['dim']} values.{refused} `lerobot-eval --policy.path={ckpt} --env.type=miga` "
            "runs it in the MiGA simulator:",
            "",
            "```bash",
            f"lerobot-eval --policy.path={ckpt} --env.type=miga --env.task=<task or category, e.g. flat> \\",
            f"  {_env_selection(config)} --eval.n_episodes=10",
            "```",
            "",
            f"and `lerobot-rollout` on a robot that reports that {state['dim']}-D state:",
        ]
    port = "/dev/ttyACM0" if robot else "<your robot port>"
    parts += [
        "",
        "```bash",
        "lerobot-rollout --strategy.type=base \\",
        f"  --policy.path={ckpt} \\",
        f"  --robot.type={robot or '<your robot type>'} --robot.port={port} \\",
        f'  --robot.cameras="{{ {_camera_spec(cams)} }}" \\',
        '  --task="<the task>" --duration=60',
        "```",
        "",
        "The camera names of `--robot.cameras` must be the ones above (without `observation.images.`).",
        "",
        "### Fine-tuning it",
        "",
        "```bash",
        f"lerobot-train --policy.path={ckpt} --dataset.repo_id={data} --steps=20000",
        "# a gripper it does not know yet, or data of another action / state layout:",
        "# a new run that starts from these weights",
        f"lerobot-train --policy.type=gvla --policy.init_from={ckpt} \\",
        "  --policy.adapt_instances='[my_gripper:parallel_jaw]' --dataset.repo_id=<its dataset>",
        "```",
    ]
    return "\n".join(parts) + "\n"


def gvla_model_card(
    policy: Any,
    dataset_repo_id: str | None,
    license: str | None = None,
    tags: list[str] | None = None,
    cfg: Any | None = None,
    dataset_meta: Any | None = None,
    checkpoint: str | None = None,
):
    """LeRobot's model card for ``policy`` with the gvla section; a ``huggingface_hub.ModelCard``."""
    from importlib.resources import files

    from huggingface_hub import ModelCard, ModelCardData
    from lerobot.policies.pretrained import _build_card_context

    config = policy.config
    source = base_model(config)
    hub_source = source if _is_hub_id(source) else None
    card_data = ModelCardData(
        license=license or "apache-2.0",
        library_name="lerobot",
        pipeline_tag="robotics",
        tags=sorted(set(tags or []) | {"robotics", "lerobot", "gvla", "multi-gripper"}),
        model_name="gvla",
        datasets=card_datasets(config, dataset_repo_id) or None,
        base_model=hub_source,
    )
    context = _build_card_context(cfg, dataset_meta, config.input_features, config.output_features)
    context["cameras"] = [k.split(".")[-1] for k in used_cameras(config)]
    context["policy_repo_id"] = checkpoint or getattr(config, "repo_id", None)
    context["base_model"] = hub_source
    template = (
        files("lerobot.templates").joinpath("lerobot_modelcard_template.md").read_text(encoding="utf-8")
    )
    card = ModelCard.from_template(card_data, template_str=template, **context)
    text = card.text
    if hub_source and base_model_flags(config) is not None:
        # LeRobot's "Train your own policy" fine-tunes with --policy.path=<base model>, which would
        # train the base model's own policy type; a gvla run starts from it with these flags instead
        text = text.replace(f"--policy.path={hub_source} ", f"{base_model_flags(config)} ")
    card.text = (
        _with_install_note(text).rstrip()
        + "\n\n"
        + gvla_card_section(config, dataset_repo_id, dataset_meta, checkpoint)
    )
    return card


#: under the card's title: LeRobot's "How to Get Started" comes first and knows nothing of the plugin
INSTALL_NOTE = (
    f"> This is a LeRobot plugin policy: `{INSTALL_LINE}` first, and in Python `{IMPORT_LINE}` before "
    "loading it (LeRobot's commands import the plugin themselves). See [Install and load](#install-and-load)."
)


def _with_install_note(text: str) -> str:
    """``text`` with :data:`INSTALL_NOTE` after its first ``# `` title (at the top when it has none)."""
    lines = text.split("\n")
    for i, line in enumerate(lines):
        if line.startswith("# "):
            return "\n".join([*lines[: i + 1], "", INSTALL_NOTE, *lines[i + 1 :]])
    return INSTALL_NOTE + "\n\n" + text
