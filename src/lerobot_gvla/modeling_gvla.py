"""``GVLAPolicy``: the gripper-aware VLA (paper section 4) over LeRobot's pi0 / pi0.5.

Layout of the policy's state dict::

    model.*                 the pi0 / pi0.5 backbone, key for key as in LeRobot's PI0Policy / PI05Policy
    gripper_conditioner.*   soft prompts P(r), P(g), P(u) (or a baseline gripper encoder)
    moa.<layer>.*           dual MoA: routers and type-stratified adapter pools
    gripper_head.*          linear gripper-type classifier on the pooled visual representation
"""

from __future__ import annotations

import builtins
import logging
from collections import deque
from pathlib import Path
from typing import Any, TypeVar

import torch
import torch.nn.functional as F
from lerobot.configs import PreTrainedConfig
from lerobot.policies.common.vla_utils import pad_vector
from lerobot.policies.pi05.modeling_pi05 import PI05Policy
from lerobot.policies.pretrained import PreTrainedPolicy
from lerobot.policies.rtc.modeling_rtc import RTCProcessor
from lerobot.utils.constants import ACTION, OBS_LANGUAGE_ATTENTION_MASK, OBS_LANGUAGE_TOKENS, OBS_STATE
from torch import Tensor, nn

from miga_taxonomy import EPISODE_COLUMNS, GRIPPER_KEYS, GRIPPER_LEVELS, OBS_GRIPPER_PREFIX

from .backbones import (
    GRIPPER_MODULES,
    GripperContext,
    TinySpec,
    build_backbone,
    checkpoint_type,
    load_backbone_weights,
    resolve_checkpoint_file,
)
from .configuration_gvla import GVLAConfig, read_checkpoint_config
from .gripper_tokenizer import (
    GripperEncoding,
    GripperIds,
    NoiseGripperEncoder,
    SoftPrompts,
    build_gripper_conditioner,
)
from .layouts import check_layout_fits, record_trained_layout
from .moa import DualMoA, load_balance_loss
from .model_card import gvla_model_card, random_weights_warning, record_trained_dataset
from .speedups import keep_freed_heap_memory, trim_language_padding
from .vocabulary import (
    MIGA_JSON,
    GripperVocabularyError,
    adaptation_sources,
    check_checkpoint_files,
    check_checkpoint_fits,
    check_ids_in_range,
    fixed_gripper_ids,
)

logger = logging.getLogger(__name__)
T = TypeVar("T", bound="GVLAPolicy")


def unrepaired_dataset_warning(dataset_meta: Any) -> str | None:
    """One line when a training dataset has gripper features but lost its MiGA metadata, else None.

    LeRobot's dataset tools (``lerobot-edit-dataset``, ``aggregate_datasets``) keep the
    ``observation.gripper.*`` features but drop ``meta/miga.json`` (and, for delete_episodes / split,
    the ``miga/*`` columns of meta/episodes). Training still works from the frames' ids, so this is a
    warning, not an error: it names the ``miga-repair`` command that puts the metadata back.
    """
    features = getattr(dataset_meta, "features", None)
    root = getattr(dataset_meta, "root", None)
    if not isinstance(features, dict) or root is None:
        return None
    if not any(str(key).startswith(OBS_GRIPPER_PREFIX) for key in features):
        return None  # a plain LeRobot dataset (a robot recording): nothing MiGA to lose
    missing = []
    if not (Path(root) / MIGA_JSON).is_file():
        missing.append(MIGA_JSON)
    episodes = getattr(dataset_meta, "episodes", None)
    columns = set(getattr(episodes, "column_names", None) or [])
    if episodes is not None and EPISODE_COLUMNS["instance"] not in columns:
        missing.append("the miga/* columns of meta/episodes")
    if not missing:
        return None
    repo_id = getattr(dataset_meta, "repo_id", None) or "<repo_id>"
    return (
        f"dataset {repo_id!r} at {root} has gripper features (observation.gripper.*) but no MiGA metadata "
        f"({' and '.join(missing)} missing: a LeRobot tool such as lerobot-edit-dataset drops them), so training "
        "reads the frames' gripper ids alone, without the per-episode gripper checks and descriptions; "
        f"rebuild it with `miga-repair --repo_id={repo_id} --root={root}`"
    )


class GVLAPolicy(PreTrainedPolicy):
    """Multi-gripper tokenizer + dual MoA on a pi0 / pi0.5 backbone."""

    config_class = GVLAConfig
    name = "gvla"
    # FSDP wrap units: modules whose forward() runs. LeRobot's joint attention drives the Gemma
    # decoder layers through their submodules, not their forward(), so they stay in the root unit.
    _fsdp_wrap_modules = ["SiglipEncoderLayer", "AdapterPools"]
    _no_split_modules = _fsdp_wrap_modules  # what accelerate (LeRobot 0.6) reads for FSDP auto-wrap

    def __init__(
        self,
        config: GVLAConfig,
        dataset_stats: dict | None = None,
        dataset_meta=None,
        load_pretrained_weights: bool = True,
        **kwargs,
    ):
        super().__init__(config)
        if dataset_meta is None:
            dataset_meta = getattr(config, "_runtime_dataset_meta", None)
        config.validate_features()
        config.resolve_vocabulary(dataset_meta)
        record_trained_layout(config, dataset_meta)
        record_trained_dataset(config, dataset_meta)
        unrepaired = unrepaired_dataset_warning(dataset_meta)
        if unrepaired is not None:  # lerobot-train builds the policy right after loading its dataset
            logger.warning("GVLA: %s", unrepaired)
        from .dataset_streams import select_streams_for
        from .frame_cache import budget_for

        select_streams_for(config, dataset_meta)  # the dataset decodes only the streams read here
        budget_for(config, dataset_meta)  # ... and each decoded frame once per run
        self.config = config
        self.backbone_config = config.backbone_config()
        self.rtc_processor = RTCProcessor(config.rtc_config) if config.rtc_config is not None else None
        tiny = TinySpec.from_config(config) if config.backbone_size == "tiny" else None
        self.model = build_backbone(
            config.backbone, self.backbone_config, config.backbone_size, tiny, self.rtc_processor
        )
        self.model._gvla_runtime.fused_attention = config.attention_implementation == "sdpa"
        if config.cpu_allocator_tuning and str(config.device or "cpu").startswith("cpu"):
            keep_freed_heap_memory()
        vlm_width, expert_width, depth = (
            self.model.vlm_width,
            self.model.expert_width,
            self.model.expert_depth,
        )
        vocab = config.gripper_vocabulary

        self.gripper_conditioner = build_gripper_conditioner(config, vlm_width)
        self.moa_layers = sorted({i % depth for i in config.moa_layers}) if config.uses_moa else []
        if self.moa_layers:
            self.moa = nn.ModuleDict(
                {
                    str(layer): DualMoA(
                        dim=expert_width,
                        key_dim=vlm_width,
                        num_platforms=len(vocab["platform"]),
                        num_types=len(vocab["type"]),
                        platform_pool_size=config.platform_pool_size,
                        gripper_pool_size=config.gripper_pool_size,
                        top_k=config.moa_top_k,
                        bottleneck=config.resolved_moa_bottleneck,
                        router_hidden_dim=config.resolved_router_hidden_dim,
                        use_platform=config.use_moa_platform,
                        use_gripper=config.use_moa_gripper,
                    )
                    for layer in self.moa_layers
                }
            )
            self.model.install_moa_hooks(self.moa_layers)
        else:
            self.moa = None
        self.gripper_head = nn.Linear(vlm_width, len(vocab["type"])) if config.uses_gripper_head else None

        if config.gradient_checkpointing:
            self.model.gradient_checkpointing_enable()
        if config.compile_model:
            torch.set_float32_matmul_precision("high")
            self.model.sample_actions = torch.compile(self.model.sample_actions, mode=config.compile_mode)
            self.model.forward = torch.compile(self.model.forward, mode=config.compile_mode)
        if load_pretrained_weights:
            warning = random_weights_warning(config)
            if warning is not None:
                logger.warning("GVLA: %s", warning)
            self._load_initial_weights()
            self._init_adapted_instances()
        self._apply_train_mode()
        self._inference_cache: dict = {}
        self.reset()

    # ------------------------------------------------------------------------------------------------
    # Model card, PEFT
    # ------------------------------------------------------------------------------------------------
    def _save_pretrained(self, save_directory: Path, state_dict: dict[str, Tensor] | None = None) -> None:
        """LeRobot's files plus README.md, the gvla model card (see :mod:`lerobot_gvla.model_card`).

        The weights get the umask's mode: safetensors writes them through a 0600 temporary file.
        """
        from miga_dataset.atomic import follow_umask

        super()._save_pretrained(save_directory, state_dict=state_dict)
        follow_umask(Path(save_directory).glob("*.safetensors"))
        try:
            card = gvla_model_card(self, None, self.config.license, self.config.tags)
            card.save(str(Path(save_directory) / "README.md"))
        except Exception as err:  # the card is documentation: it never fails a checkpoint save
            logger.warning("GVLA: no model card written (%s: %s)", type(err).__name__, err)

    def generate_model_card(
        self,
        dataset_repo_id: str,
        model_type: str,
        license: str | None,
        tags: list[str] | None,
        cfg=None,
        dataset_meta=None,
    ):
        """The card ``push_model_to_hub`` uploads: LeRobot's, with the gvla section."""
        card = gvla_model_card(self, dataset_repo_id, license, tags, cfg=cfg, dataset_meta=dataset_meta)
        card.validate()
        return card

    def _get_default_peft_targets(self) -> dict:
        """LoRA targets for ``lerobot-train --peft``: pi0.5's (the action expert's q/v projections
        and the action / state projections) while the gripper components stay fully trainable."""
        common = "state_proj|action_in_proj|action_out_proj|action_time_mlp_in|action_time_mlp_out"
        return {
            "target_modules": rf"(.*\.gemma_expert\..*\.self_attn\.(q|v)_proj|model\.({common}))",
            "modules_to_save": self._gripper_module_names(),
        }

    def _gripper_module_names(self) -> list[str]:
        """The gripper components as PEFT ``modules_to_save`` names (MoA: one per adapted layer)."""
        names = [m for m in GRIPPER_MODULES if m != "moa" and getattr(self, m, None) is not None]
        return names + ([f"moa.{layer}" for layer in self.moa] if self.moa is not None else [])

    # ------------------------------------------------------------------------------------------------
    # Weights
    # ------------------------------------------------------------------------------------------------
    def _load_initial_weights(self) -> None:
        cfg = self.config
        if cfg.init_from:
            self._load_gvla_checkpoint(cfg.init_from)
        elif cfg.pretrained_backbone:
            kind = checkpoint_type(cfg.pretrained_backbone)
            if kind == "gvla":
                raise ValueError(
                    f"pretrained_backbone={cfg.pretrained_backbone!r} is a GVLA checkpoint; start from it with "
                    "--policy.init_from (new run) or --policy.path (same run / evaluation)"
                )
            if kind is not None and kind != cfg.backbone:
                raise ValueError(
                    f"pretrained_backbone={cfg.pretrained_backbone!r} is a {kind!r} checkpoint but "
                    f"backbone={cfg.backbone!r}"
                )
            load_backbone_weights(self, cfg.pretrained_backbone, cfg.backbone)

    def _load_gvla_checkpoint(self, source: str) -> None:
        """Weights of a GVLA checkpoint; rows of instances it does not know keep their fresh values."""
        from safetensors.torch import load_file

        from .checkpoints import check_pretrained_folder

        if Path(source).is_dir():
            check_pretrained_folder(Path(source), "--policy.init_from")
        state = load_file(str(resolve_checkpoint_file(source)))
        # which instance rows saw data: adapted instances start from those only (the config's own
        # trained_grippers already holds this run's dataset too, the adapted gripper included)
        self._source_trained_grippers = read_checkpoint_config(source).get("trained_grippers")
        key = "gripper_conditioner.instance_prompts"
        self._known_instances = None
        if isinstance(self.gripper_conditioner, SoftPrompts) and key in state:
            old = state.pop(key)
            self._known_instances = old.shape[0]
            table = self.state_dict()[key].clone()
            table[: old.shape[0]] = old
            state[key] = table
        result = self.load_state_dict(state, strict=False)
        if result.missing_keys or result.unexpected_keys:
            raise ValueError(
                f"init_from={source!r} does not match this architecture: missing {result.missing_keys[:5]}, "
                f"unexpected {result.unexpected_keys[:5]}"
            )

    @torch.no_grad()
    def _init_adapted_instances(self) -> None:
        """``adapt_instances``: each one's P(u) row starts as the mean of its type's trained instances.

        Applies whether the instance is new or already in the vocabulary (e.g. a held-out gripper of
        the taxonomy that the checkpoint never trained on); the source rows are the checkpoint's
        rows of the instances its ``trained_grippers`` name (:func:`adaptation_sources`, which logs
        the rows it picks).
        """
        if not self.config.adapt_instances or not isinstance(self.gripper_conditioner, SoftPrompts):
            return
        table = self.gripper_conditioner.instance_prompts
        if table is None:  # the without-P(u) ablation has no instance prompts to initialise
            return
        known = getattr(self, "_known_instances", None)
        sources = adaptation_sources(
            self.config,
            known,
            trained_grippers=getattr(self, "_source_trained_grippers", None),
            source=self.config.init_from,
        )
        names = self.config.gripper_vocabulary["instance"]
        original = table.detach().clone()
        for row, rows in sources.items():
            table[row] = original[rows].mean(dim=0)
        new = [names[row] for row in sorted(sources) if known is not None and row >= known]
        if new:
            logger.info("GVLA: new gripper instance(s) %s start from their type's tokens", new)

    @classmethod
    def from_pretrained(
        cls: builtins.type[T],
        pretrained_name_or_path: str | Path,
        *,
        config: PreTrainedConfig | None = None,
        strict: bool = True,
        **kwargs,
    ) -> T:
        """Load a GVLA checkpoint (local folder or hub id) saved by ``save_pretrained``."""
        if config is None:
            config = PreTrainedConfig.from_pretrained(pretrained_name_or_path, **kwargs)
        dataset_meta = kwargs.get("dataset_meta")
        if Path(pretrained_name_or_path).is_dir():
            from .checkpoints import check_pretrained_folder
            from .cli_hooks import policy_path_flag

            check_pretrained_folder(
                Path(pretrained_name_or_path), policy_path_flag(str(pretrained_name_or_path))
            )
            check_checkpoint_files(config, Path(pretrained_name_or_path))
        check_checkpoint_fits(config, dataset_meta)
        check_layout_fits(config, dataset_meta)
        stats = kwargs.get("dataset_stats")
        if stats is not None:
            from .processor_gvla import sanitize_stats

            # lerobot-train hands these same stats to the checkpoint's normalizer: make them safe.
            sanitize_stats(
                stats, keys=set(config.input_features or {}) | set(config.output_features or {}), inplace=True
            )
        kwargs["load_pretrained_weights"] = False
        return super().from_pretrained(pretrained_name_or_path, config=config, strict=strict, **kwargs)

    def _apply_train_mode(self) -> None:
        if self.config.train_mode != "gripper":
            return
        for p in self.parameters():
            p.requires_grad_(False)
        trainable = self.gripper_parameters()
        if not trainable:
            raise ValueError(
                f"train_mode='gripper' with gripper_tokenizer={self.config.gripper_tokenizer!r}: "
                "nothing gripper-specific to train"
            )
        for p in trainable:
            p.requires_grad_(True)

    def gripper_parameters(self) -> list[nn.Parameter]:
        params = []
        for name in GRIPPER_MODULES:
            module = getattr(self, name, None)
            if module is not None:
                params += list(module.parameters())
        return params

    def num_added_parameters(self) -> int:
        return sum(p.numel() for p in self.gripper_parameters())

    def get_optim_params(self):
        return [p for p in self.parameters() if p.requires_grad]

    # ------------------------------------------------------------------------------------------------
    # Inputs
    # ------------------------------------------------------------------------------------------------
    def reset(self):
        self._action_queue = deque(maxlen=self.config.n_action_steps)

    def _preprocess_images(self, batch):
        # LeRobot's pi0 / pi0.5 image preprocessing (resize with pad, [-1, 1], empty cameras).
        return PI05Policy._preprocess_images(self, batch)

    def _gripper_ids(self, batch) -> GripperIds | None:
        if not self.config.uses_gripper_identity:
            return None
        vocab = self.config.gripper_vocabulary
        device = self.model.action_in_proj.weight.device
        missing = [GRIPPER_KEYS[lv] for lv in GRIPPER_LEVELS if GRIPPER_KEYS[lv] not in batch]
        if len(missing) == len(GRIPPER_LEVELS) and self.config.fixed_gripper is not None:
            # no gripper in the batch (a real robot): the fixed gripper of the config
            bsize = batch[OBS_STATE].shape[0]
            fixed = fixed_gripper_ids(self.config.fixed_gripper, vocab, self.config.gripper_instance_types)
            return GripperIds(**{lv: torch.full((bsize,), fixed[lv], device=device) for lv in GRIPPER_LEVELS})
        if missing:
            raise GripperVocabularyError(
                f"GVLA needs the gripper identity in the batch, missing {missing}: run the batch through the "
                "policy's preprocessor (its gvla_gripper_processor step carries observation.gripper.*), or "
                "set --policy.fixed_gripper='{platform: ..., type: ..., instance: ...}' for a robot whose "
                "observations carry none"
            )
        out = {}
        for level in GRIPPER_LEVELS:
            value = batch[GRIPPER_KEYS[level]]
            idx = value.long().reshape(value.shape[0], -1)[:, 0]
            check_ids_in_range(GRIPPER_KEYS[level], idx, vocab[level], "checkpoint's")
            out[level] = idx if idx.device == device else idx.to(device)
        return GripperIds(**out)

    def _gripper_context(self, ids: GripperIds | None, capture: str | None):
        """Encode the gripper, route the MoA, and build the backbone context."""
        if ids is None:
            return None, [], GripperEncoding()
        key = self._inference_cache_key(ids)
        if key is not None and key in self._inference_cache:
            tokens, deltas = self._inference_cache[key]
            return GripperContext(prompt_tokens=tokens, layer_deltas=dict(deltas)), [], GripperEncoding()
        enc = self.gripper_conditioner(ids) if self.gripper_conditioner is not None else GripperEncoding()
        ctx = GripperContext(prompt_tokens=enc.tokens, capture=capture)
        routes = []
        if self.moa is not None:
            platform_key, gripper_key = self._router_keys(enc, ids)
            for layer, moa in self.moa.items():
                r = moa.route(platform_key, gripper_key, ids.platform, ids.type)
                routes.append(r)
                ctx.layer_deltas[int(layer)] = moa.prepare(r)
        if key is not None:
            self._inference_cache.clear()  # one entry: a deployment keeps its gripper
            self._inference_cache[key] = (enc.tokens, dict(ctx.layer_deltas))
        return ctx, routes, enc

    def _router_keys(self, enc: GripperEncoding, ids: GripperIds) -> tuple[Tensor, Tensor]:
        """The MoA routers' inputs: GVLA's prompt means; for a baseline with ``baseline_moa`` the mean
        of its gripper tokens for both routers, zeros where it has no tokens (``language``)."""
        if enc.platform_key is not None and enc.gripper_key is not None:
            return enc.platform_key, enc.gripper_key
        if enc.tokens is not None:
            key = enc.tokens.mean(dim=1)
        else:
            width = self.model.vlm_width
            key = torch.zeros(ids.platform.shape[0], width, device=ids.platform.device)
        return key, key

    def _inference_cache_key(self, ids: GripperIds):
        """At inference the gripper's tokens and fused adapters depend on the ids and the weights
        only: reuse them while neither changes (parameter versions count in-place updates)."""
        if torch.is_grad_enabled() or isinstance(self.gripper_conditioner, NoiseGripperEncoder):
            return None
        versions = tuple((p.data_ptr(), p.dtype, p._version) for p in self.gripper_parameters())
        return (
            tuple(ids.platform.tolist()),
            tuple(ids.type.tolist()),
            tuple(ids.instance.tolist()),
            ids.instance.device,
            versions,
        )

    def _pooled_visual(self, ctx: GripperContext) -> Tensor:
        out = ctx.prefix_features
        start, end = ctx.prompt_len, out.shape[1] - ctx.lang_len
        mask = ctx.prefix_pad_masks[:, start:end].to(out.dtype)[..., None]
        return ((out[:, start:end] * mask).sum(dim=1) / mask.sum(dim=1).clamp_min(1.0)).float()

    def _backbone_inputs(self, batch):
        images, img_masks = self._preprocess_images(batch)
        tokens, masks = batch[OBS_LANGUAGE_TOKENS], batch[OBS_LANGUAGE_ATTENTION_MASK]
        if self.config.trim_language_padding:
            tokens, masks = trim_language_padding(tokens, masks)
        state = (
            pad_vector(batch[OBS_STATE], self.config.max_state_dim) if self.config.backbone == "pi0" else None
        )
        return images, img_masks, tokens, masks, state

    # ------------------------------------------------------------------------------------------------
    # Training
    # ------------------------------------------------------------------------------------------------
    def forward(self, batch: dict[str, Tensor], reduction: str = "mean") -> tuple[Tensor, dict]:
        cfg = self.config
        images, img_masks, tokens, masks, state = self._backbone_inputs(batch)
        actions = pad_vector(batch[ACTION], cfg.max_action_dim)
        noise = self.model.sample_noise(actions.shape, actions.device)
        time = self.model.sample_time(actions.shape[0], actions.device)

        ids = self._gripper_ids(batch)
        capture = self.config.gripper_head_input if self.gripper_head is not None else None
        ctx, routes, enc = self._gripper_context(ids, capture=capture)
        with self.model.gripper_context(ctx):
            if cfg.backbone == "pi05":
                losses = self.model.forward(images, img_masks, tokens, masks, actions, noise, time)
            else:
                losses = self.model.forward(images, img_masks, tokens, masks, state, actions, noise, time)

        action_dim = cfg.output_features[ACTION].shape[0]
        losses = losses[:, :, :action_dim]
        pad = batch.get("action_is_pad") if cfg.mask_action_padding else None
        if pad is not None and pad.any():
            valid = (~pad.bool()).to(losses.dtype)
            per_sample_action = (losses.mean(dim=2) * valid).sum(dim=1) / valid.sum(dim=1).clamp_min(1.0)
            action_loss = (losses.mean(dim=2) * valid).sum() / valid.sum().clamp_min(1.0)
        else:
            per_sample_action = losses.mean(dim=(1, 2))
            action_loss = losses.mean()

        loss_dict = {"loss_per_dim": losses.mean(dim=[0, 1]).detach().cpu().numpy().tolist()}
        total, per_sample = action_loss, per_sample_action
        if self.gripper_head is not None:
            logits = self.gripper_head(self._pooled_visual(ctx))
            ce = F.cross_entropy(logits, ids.type, reduction="none")
            total = total + cfg.lambda_gripper * ce.mean()
            per_sample = per_sample + cfg.lambda_gripper * ce
            loss_dict["loss_gripper"] = ce.mean().item()
            loss_dict["gripper_acc"] = (logits.argmax(dim=-1) == ids.type).float().mean().item()
        if routes:
            pools = {
                "platform": len(cfg.gripper_vocabulary["platform"]),
                "gripper": len(cfg.gripper_vocabulary["type"]),
            }
            lb = load_balance_loss(routes, pools).to(total.device)
            total = total + cfg.lambda_lb * lb
            per_sample = per_sample + cfg.lambda_lb * lb
            loss_dict["loss_lb"] = lb.item()
        for name, value in enc.losses.items():
            total = total + cfg.lambda_vq * value
            per_sample = per_sample + cfg.lambda_vq * value
            loss_dict[name] = value.item()
        loss_dict["loss_action"] = action_loss.item()
        if reduction == "none":
            loss_dict["loss"] = per_sample.mean().item()
            return per_sample, loss_dict
        loss_dict["loss"] = total.item()
        return total, loss_dict

    # ------------------------------------------------------------------------------------------------
    # Inference
    # ------------------------------------------------------------------------------------------------
    @torch.no_grad()
    def predict_action_chunk(self, batch: dict[str, Tensor], noise: Tensor | None = None, **kwargs) -> Tensor:
        self.eval()
        images, img_masks, tokens, masks, state = self._backbone_inputs(batch)
        ids = self._gripper_ids(batch)
        ctx, _, _ = self._gripper_context(ids, capture=None)
        with self.model.gripper_context(ctx):
            if self.config.backbone == "pi05":
                actions = self.model.sample_actions(images, img_masks, tokens, masks, noise=noise, **kwargs)
            else:
                actions = self.model.sample_actions(
                    images, img_masks, tokens, masks, state, noise=noise, **kwargs
                )
        return actions[:, :, : self.config.output_features[ACTION].shape[0]]

    @torch.no_grad()
    def select_action(self, batch: dict[str, Tensor], **kwargs) -> Tensor:
        self.eval()
        if len(self._action_queue) == 0:
            actions = self.predict_action_chunk(batch, **kwargs)[:, : self.config.n_action_steps]
            self._action_queue.extend(actions.transpose(0, 1))
        return self._action_queue.popleft()

    def supports_rtc(self) -> bool:
        return True
