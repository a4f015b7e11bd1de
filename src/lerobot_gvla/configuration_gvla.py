"""Configuration of the ``gvla`` policy (paper section 4).

``GVLAConfig`` is registered with LeRobot's ``PreTrainedConfig`` registry as ``gvla``; LeRobot finds
``GVLAPolicy`` in the sibling ``modeling_gvla`` module and ``make_gvla_pre_post_processors`` in
``processor_gvla`` by naming convention.

The gripper vocabulary (platform / gripper type / gripper instance names, each instance's type,
numeric descriptor and description) is stored *by name* in this config, so a checkpoint is
self-describing: indices coming from a dataset or an environment are mapped through names, never
used raw across an artifact boundary.
"""

from __future__ import annotations

import json
import logging
import math
from dataclasses import MISSING, dataclass, field, fields
from pathlib import Path
from typing import Any

from lerobot.configs import FeatureType, NormalizationMode, PolicyFeature, PreTrainedConfig
from lerobot.optim import AdamWConfig, CosineDecayWithWarmupSchedulerConfig
from lerobot.optim.optimizers import OptimizerConfig
from lerobot.policies.rtc.configuration_rtc import RTCConfig
from lerobot.utils.constants import ACTION, OBS_IMAGES, OBS_STATE

from miga_taxonomy import OBS_GRIPPER_PREFIX, default_taxonomy

from .vocabulary import (
    GripperVocabularyError,  # noqa: F401  (re-exported: its historical home)
    check_fixed_gripper_keys,
    check_fixed_gripper_type,
    resolve_vocabulary,
)

logger = logging.getLogger(__name__)

BACKBONES = ("pi05", "pi0")
BACKBONE_SIZES = ("full", "tiny")
GRIPPER_TOKENIZERS = ("gvla", "none", "mlp", "vqvae", "language", "noise", "padding")
# the joint attention of the VLM + action expert (lerobot_gvla.speedups)
ATTENTION_IMPLEMENTATIONS = ("sdpa", "eager")
TRAIN_MODES = ("full", "gripper")

# The shipped offline tokenizer (src/lerobot_gvla/assets/tiny_tokenizer).
TINY_TOKENIZER = "gvla-tiny"
PALIGEMMA_TOKENIZER = "google/paligemma-3b-pt-224"

# Ablations of the paper's table, as one switch each (`--policy.ablation=no_moa`).
ABLATIONS = {
    "no_platform_prompt": {"use_platform_prompt": False},
    "no_type_prompt": {"use_type_prompt": False},
    "no_instance_prompt": {"use_instance_prompt": False},
    "no_moa": {"use_moa_platform": False, "use_moa_gripper": False},
    "no_moa_gripper": {"use_moa_gripper": False},
    "no_moa_platform": {"use_moa_platform": False},
}

# Field metadata key of the fields that define the network's shape (see `architecture`).
ARCHITECTURE = "architecture"


def architecture(default: Any = MISSING, *, default_factory: Any = MISSING) -> Any:
    """A ``GVLAConfig`` field that defines the network's shape: ``init_from`` copies it from the
    source checkpoint (``ARCHITECTURE_FIELDS``, derived from this mark)."""
    return field(default=default, default_factory=default_factory, metadata={ARCHITECTURE: True})


def read_checkpoint_config(source: str) -> dict[str, Any]:
    """The saved ``config.json`` of the ``init_from`` checkpoint ``source`` (local folder or hub id).

    Read again where the source's own records matter after its architecture was copied (which
    rows it trained, its layout), rather than kept in fields that would be saved with this run.
    """
    cfg_file = Path(source) / "config.json"
    if not cfg_file.is_file():
        try:
            from huggingface_hub import hf_hub_download

            cfg_file = Path(hf_hub_download(repo_id=source, filename="config.json"))
        except Exception as err:
            raise FileNotFoundError(
                f"init_from={source!r}: no config.json in that folder and it could not be fetched "
                f"from the Hub ({err})"
            ) from None
    return json.loads(cfg_file.read_text())


@OptimizerConfig.register_subclass("gvla_adamw")
@dataclass
class GVLAAdamWConfig(AdamWConfig):
    """LeRobot's AdamW (same hyper-parameters) with torch's fused kernel selectable."""

    # true: torch's fused AdamW kernel (CPU and CUDA); None: torch's default (a per-tensor loop on CPU)
    fused: bool | None = None


@PreTrainedConfig.register_subclass("gvla")
@dataclass
class GVLAConfig(PreTrainedConfig):
    # --- backbone --------------------------------------------------------------------------------
    backbone: str = architecture("pi05")  # "pi05" (paper) or "pi0"
    backbone_size: str = architecture("full")  # "full": LeRobot's published architecture; "tiny": CPU-sized
    # Hub id or local folder of a LeRobot pi0 / pi0.5 checkpoint (e.g. lerobot/pi05_base), loaded
    # into the backbone of a fresh GVLA.
    pretrained_backbone: str | None = None
    # A GVLA checkpoint (hub id or local folder) whose weights initialise a *new* run: its
    # architecture fields and vocabulary are copied into this config, processors are rebuilt for the
    # new dataset. Use it to adapt to a new gripper (with `adapt_instances`) or a new dataset.
    init_from: str | None = None
    init_from_applied: bool = False  # set once `init_from`'s architecture was copied (saved)
    # With `init_from`: false (default) keeps the source checkpoint's normalizer statistics (those
    # of its saved policy_preprocessor / policy_postprocessor) for every feature it has, so that
    # the weights, a frozen backbone above all, see inputs and targets on the scale they were
    # trained on; features it lacks (or has in another layout) take this dataset's. True
    # recomputes them all from this run's dataset, as a fresh run does. No effect without
    # `init_from`.
    renormalize: bool = False
    paligemma_variant: str = architecture("gemma_2b")
    action_expert_variant: str = architecture("gemma_300m")
    dtype: str = "float32"  # "bfloat16" or "float32"

    # Tiny backbone (backbone_size="tiny"): 8 query heads everywhere (LeRobot's joint attention
    # assumes 8), head_dim = tiny_width / 8.
    tiny_width: int = architecture(128)
    tiny_depth: int = architecture(4)
    tiny_mlp_dim: int = architecture(512)
    tiny_expert_width: int = architecture(64)
    tiny_expert_mlp_dim: int = architecture(256)
    tiny_vision_width: int = architecture(64)
    tiny_vision_depth: int = architecture(2)
    tiny_vision_heads: int = architecture(4)
    tiny_vision_mlp_dim: int = architecture(256)
    tiny_patch_size: int = architecture(8)
    tiny_vocab_size: int = architecture(1024)

    # Text tokenizer: None picks the size's default ("gvla-tiny", shipped with the package, for
    # tiny; PaliGemma's for full). Any hub id or local tokenizer folder works too.
    tokenizer_name: str | None = architecture(None)
    # None: pi0.5 200, pi0 48 (tiny: 64 / 32), +48 for the language baseline (but pi0.5 full)
    tokenizer_max_length: int | None = architecture(None)

    # --- pi0 / pi0.5 settings (same meaning as LeRobot's PI05Config / PI0Config) -----------------
    n_obs_steps: int = 1
    chunk_size: int = architecture(50)
    n_action_steps: int = 50
    max_state_dim: int = architecture(32)
    max_action_dim: int = architecture(32)
    num_inference_steps: int = 10
    time_sampling_beta_alpha: float = 1.5
    time_sampling_beta_beta: float = 1.0
    time_sampling_scale: float = 0.999
    time_sampling_offset: float = 0.001
    min_period: float = 4e-3
    max_period: float = 4.0
    use_relative_actions: bool = False
    relative_exclude_joints: list[str] = field(default_factory=lambda: ["gripper"])
    action_feature_names: list[str] | None = None
    rtc_config: RTCConfig | None = None
    image_resolution: tuple[int, int] | None = architecture(None)  # None: 224x224 (full) / 64x64 (tiny)
    empty_cameras: int = architecture(0)
    # None: the backbone's (pi0.5: quantiles; pi0: mean/std). Gripper ids are never normalized.
    normalization_mapping: dict[str, NormalizationMode] | None = None
    gradient_checkpointing: bool = False
    compile_model: bool = False
    compile_mode: str = "max-autotune"
    freeze_vision_encoder: bool = False
    train_expert_only: bool = False
    # Mask padded time steps of the action chunk (past an episode's end) out of the action loss.
    mask_action_padding: bool = True
    # Training: the dataset decodes only the video streams the policy reads (no depth, no camera
    # outside its inputs); true decodes every stream (lerobot_gvla.dataset_streams).
    decode_unused_streams: bool = False
    # Training: keep decoded video frames (per loader worker, up to this many MiB) so a frame is
    # decoded once per run instead of once per visit; the frames are the decoded ones bit for bit
    # (lerobot_gvla.frame_cache). 0: decode at every visit, as LeRobot does.
    decoded_frame_cache_mb: int = 1024
    # Speed, same computation up to float rounding (lerobot_gvla.speedups; docs/policy.md has what
    # each one buys). A batch keeps its language columns up to its longest prompt (the rest is
    # padding, masked out of attention anyway).
    trim_language_padding: bool = True
    # The joint VLM + action-expert attention: "sdpa" (torch's fused scaled_dot_product_attention)
    # or "eager" (LeRobot's explicit softmax(QK^T)V, as pi0 / pi0.5 compute it).
    attention_implementation: str = "sdpa"
    # AdamW's fused kernel (one kernel for every parameter instead of a loop of small ones)
    optimizer_fused: bool = True
    # On CPU, keep freed heap memory in the process (glibc's trim / mmap thresholds): no page-fault
    # storm at every step. Process-wide; no effect on CUDA or outside glibc.
    cpu_allocator_tuning: bool = True

    optimizer_lr: float = 2.5e-5
    optimizer_betas: tuple[float, float] = (0.9, 0.95)
    optimizer_eps: float = 1e-8
    optimizer_weight_decay: float = 0.01
    optimizer_grad_clip_norm: float = 1.0
    scheduler_warmup_steps: int = 1_000
    scheduler_decay_steps: int = 30_000
    scheduler_decay_lr: float = 2.5e-6

    # --- multi-gripper tokenizer (paper eq. 1-2) --------------------------------------------------
    gripper_tokenizer: str = architecture("gvla")  # gvla | none | mlp | vqvae | language | noise | padding
    # Prompt lengths p_r, p_g, p_u; None: 4 each at full size, 1 each at tiny size (where every
    # prefix token costs about half a percent of a training step).
    platform_prompt_len: int | None = architecture(None)
    type_prompt_len: int | None = architecture(None)
    instance_prompt_len: int | None = architecture(None)
    prompt_init_std: float = 0.02
    use_platform_prompt: bool = architecture(True)  # ablation "without P(r)": tokens not prepended
    use_type_prompt: bool = architecture(True)
    use_instance_prompt: bool = architecture(True)
    ablation: str | None = None  # one of ABLATIONS, sets the switches above / below

    # --- dual mixture of adapters ------------------------------------------------------------------
    use_moa_platform: bool = architecture(True)
    use_moa_gripper: bool = architecture(True)
    moa_layers: list[int] = architecture(default_factory=lambda: [-1])  # action-expert layers (-1: last)
    moa_bottleneck: int | None = architecture(None)  # d_b; None: 64 (full) / 16 (tiny)
    platform_pool_size: int = architecture(4)  # adapters per platform pool
    gripper_pool_size: int = architecture(4)  # adapters per gripper-type pool
    moa_top_k: int = architecture(2)
    router_hidden_dim: int | None = architecture(None)  # None: 256 (full) / 64 (tiny)

    # --- baselines ----------------------------------------------------------------------------------
    baseline_num_tokens: int | None = architecture(None)  # None: p_r + p_g + p_u
    baseline_hidden_dim: int = architecture(256)
    # Give a baseline tokenizer (mlp / vqvae / language / noise / padding) GVLA's dual MoA too, so
    # that a tokenizer comparison can hold the adapters fixed. Its routers read the mean of the
    # baseline's gripper tokens (zeros for `language`, which has none: the pool is still chosen by
    # the sample's platform / type id, the choice inside it is then a learned constant per pool).
    baseline_moa: bool = architecture(False)
    vq_codebook_size: int = architecture(32)
    vq_code_dim: int = architecture(32)
    vq_commitment: float = 0.25
    lambda_vq: float = 1.0
    noise_token_std: float = 1.0

    # --- loss ------------------------------------------------------------------------------------------
    lambda_gripper: float = 0.1
    lambda_lb: float = 0.01
    # The gripper-type classification head on the image features (GVLA's L_gripper). None: on for
    # gvla, off for the control tokenizers (a control trained to classify the gripper from its
    # images is no longer a gripper-agnostic control); true / false: on / off for any tokenizer.
    use_gripper_head: bool | None = architecture(None)
    # Which prefix states the gripper head pools at the image tokens: "last_layer_input", the states
    # entering the last VLM layer (the deepest prefix states the action expert attends to; no extra
    # backward pass), or "final_output", the VLM's final-norm output (costs the last VLM layer's
    # prefix backward, which the action loss alone never needs).
    gripper_head_input: str = architecture("last_layer_input")

    # --- gripper vocabulary (by name; filled from the taxonomy and the dataset when None) ------------
    gripper_vocabulary: dict[str, list[str]] | None = architecture(None)
    gripper_instance_types: dict[str, str] | None = architecture(None)
    gripper_descriptors: dict[str, list[float]] | None = architecture(None)
    gripper_descriptions: dict[str, str] | None = architecture(None)
    # Vocabulary of the training dataset's frame ids (read from its features' names); None: the
    # dataset has no gripper ids. Never assumed: batches without a declared vocabulary are refused.
    dataset_gripper_vocabulary: dict[str, list[str]] | None = None
    # Gripper used when a batch carries none (a real robot): {"platform", "type", "instance"} names.
    fixed_gripper: dict[str, str] | None = None
    # True when `fixed_gripper` was filled from a single-gripper training dataset (the user gave
    # none): a later run on a dataset of another gripper replaces it instead of keeping it.
    fixed_gripper_from_dataset: bool = False
    # The grippers this checkpoint was trained on: the {"platform", "type", "instance"} names of the
    # training datasets' frames (those of an `init_from` source included), recorded at training
    # time. Evaluation warns about any other gripper. None: not recorded (an older checkpoint).
    trained_grippers: list[dict[str, str]] | None = None
    # The training dataset's action / state layout: {"state": {...}, "action": {...}}, each with the
    # layout name (miga_eef8 / miga_eef_delta7, joint_pos, native), the feature names and the
    # dimension, recorded at training time (lerobot_gvla.layouts). A checkpoint runs only on data and
    # robots of this layout. None: not recorded (an older checkpoint).
    trained_layout: dict[str, dict[str, Any]] | None = None
    # The repo ids of the datasets this checkpoint was trained on (those of an `init_from` source
    # first), recorded at training time so that the checkpoint's own model card names its data.
    trained_datasets: list[str] | None = None
    # Whether the training data was recorded in the blind-gripper mode (its meta/miga.json's
    # hide_gripper): such a checkpoint is evaluated with --env.hide_gripper=true only, a sighted one
    # without it. None: not recorded (an older checkpoint, or data without meta/miga.json).
    trained_hide_gripper: bool | None = None

    # --- adaptation -------------------------------------------------------------------------------------
    # Gripper instances to adapt to ("name", its type from the taxonomy or the dataset, or
    # "name:type"): added to the vocabulary when new, and in every case their instance prompt starts
    # from the mean of their type's other instances that the `init_from` checkpoint trained on (its
    # `trained_grippers`; untrained rows are random and left out). Needs `init_from` to start from
    # a trained checkpoint.
    adapt_instances: list[str] = field(default_factory=list)
    train_mode: str = "full"  # "full" | "gripper" (only prompts, routers, adapters, gripper head)

    def __post_init__(self):
        super().__post_init__()
        if self.init_from and not self.init_from_applied:
            self._copy_architecture_from(self.init_from)
        if self.ablation is not None:
            if self.ablation not in ABLATIONS:
                raise ValueError(
                    f"Unknown ablation {self.ablation!r}; valid: {', '.join(ABLATIONS)} (or leave unset)"
                )
            for name, value in ABLATIONS[self.ablation].items():
                setattr(self, name, value)
        self._check_choice("backbone", BACKBONES)
        self._check_choice("backbone_size", BACKBONE_SIZES)
        self._check_choice("gripper_tokenizer", GRIPPER_TOKENIZERS)
        self._check_choice("train_mode", TRAIN_MODES)
        self._check_choice("attention_implementation", ATTENTION_IMPLEMENTATIONS)
        if self.baseline_moa and self.gripper_tokenizer in ("gvla", "none"):
            raise ValueError(
                f"baseline_moa applies to the baseline tokenizers (mlp, vqvae, language, noise, padding), "
                f"not gripper_tokenizer={self.gripper_tokenizer!r}: gvla builds its MoA already "
                "(use_moa_platform / use_moa_gripper), none is gripper-agnostic"
            )
        if not (math.isfinite(self.optimizer_lr) and self.optimizer_lr >= 0):
            raise ValueError(
                f"optimizer_lr={self.optimizer_lr}: must be a finite number >= 0 (0: a run that changes no "
                "weight, e.g. an adaptation's 0-step reference)"
            )
        if self.decoded_frame_cache_mb < 0:
            raise ValueError(
                f"decoded_frame_cache_mb={self.decoded_frame_cache_mb}: give 0 (decode every visit) or a "
                "positive number of MiB per loader worker"
            )
        if self.dtype not in ("bfloat16", "float32"):
            raise ValueError(f"Invalid dtype {self.dtype!r}; valid: bfloat16, float32")
        if self.n_action_steps > self.chunk_size:
            raise ValueError(
                f"n_action_steps ({self.n_action_steps}) cannot be greater than chunk_size ({self.chunk_size})"
            )
        if self.tiny_width % 8 or self.tiny_vision_width % self.tiny_vision_heads:
            raise ValueError(
                "tiny_width must be a multiple of 8 (LeRobot's attention uses 8 query heads) and "
                "tiny_vision_width a multiple of tiny_vision_heads"
            )
        for name in ("moa_top_k",):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1")
        if self.moa_top_k > min(self.platform_pool_size, self.gripper_pool_size):
            raise ValueError(
                f"moa_top_k ({self.moa_top_k}) cannot exceed the pool sizes "
                f"(platform {self.platform_pool_size}, gripper {self.gripper_pool_size})"
            )
        if self.gripper_head_input not in ("last_layer_input", "final_output"):
            raise ValueError(
                f"Invalid gripper_head_input {self.gripper_head_input!r}; valid: last_layer_input, final_output"
            )
        default_len = 4 if self.backbone_size == "full" else 1
        for name in ("platform_prompt_len", "type_prompt_len", "instance_prompt_len"):
            if getattr(self, name) is None:
                setattr(self, name, default_len)
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1 (switch a level off with its use_*_prompt flag)")
        if self.image_resolution is None:
            self.image_resolution = (224, 224) if self.backbone_size == "full" else (64, 64)
        self.image_resolution = tuple(self.image_resolution)
        if self.image_resolution[0] != self.image_resolution[1]:
            raise ValueError(f"PaliGemma expects square images, got image_resolution={self.image_resolution}")
        if self.normalization_mapping is None:
            quantiles = self.backbone == "pi05"
            mode = NormalizationMode.QUANTILES if quantiles else NormalizationMode.MEAN_STD
            self.normalization_mapping = {
                "VISUAL": NormalizationMode.IDENTITY,
                "STATE": mode,
                "ACTION": mode,
            }
        if self.fixed_gripper is not None:
            check_fixed_gripper_keys(self.fixed_gripper)
            types = self.gripper_instance_types
            if types is None and self.fixed_gripper["instance"] in default_taxonomy().gripper_instances:
                types = {
                    self.fixed_gripper["instance"]: default_taxonomy().type_of(self.fixed_gripper["instance"])
                }
            check_fixed_gripper_type(self.fixed_gripper, types)

    def _check_choice(self, name: str, valid: tuple[str, ...]) -> None:
        if getattr(self, name) not in valid:
            raise ValueError(f"Invalid {name} {getattr(self, name)!r}; valid: {', '.join(valid)}")

    def _copy_architecture_from(self, source: str) -> None:
        from lerobot_gvla.cli_hooks import check_checkpoint_path

        check_checkpoint_path("--policy.init_from", source)  # a mistyped local folder is not a hub id
        if Path(source).is_dir():  # a truncated or overwritten file, named before anything is built
            from lerobot_gvla.checkpoints import check_pretrained_folder

            check_pretrained_folder(Path(source), "--policy.init_from")
        saved = read_checkpoint_config(source)
        if saved.get("type") != "gvla":
            raise ValueError(
                f"init_from={source!r} is a {saved.get('type')!r} checkpoint, not a gvla one; "
                "use --policy.pretrained_backbone for a pi0 / pi0.5 checkpoint"
            )
        for name in ARCHITECTURE_FIELDS:
            if name in saved:
                value = saved[name]
                if name == "image_resolution" and value is not None:
                    value = tuple(value)
                setattr(self, name, value)
        if saved.get("trained_grippers") is not None:  # what the source was trained on stays "seen"
            self.trained_grippers = [dict(g) for g in saved["trained_grippers"]]
        if saved.get("trained_datasets"):  # and so was its data
            self.trained_datasets = list(saved["trained_datasets"])
        if saved.get("trained_hide_gripper") is not None:  # the new data must be of the same mode
            self.trained_hide_gripper = bool(saved["trained_hide_gripper"])
        if self.n_action_steps > self.chunk_size:
            self.n_action_steps = min(saved.get("n_action_steps", self.chunk_size), self.chunk_size)
        self.init_from_applied = True

    # --- derived sizes -----------------------------------------------------------------------------
    @property
    def resolved_tokenizer_name(self) -> str:
        if self.tokenizer_name:
            return self.tokenizer_name
        return TINY_TOKENIZER if self.backbone_size == "tiny" else PALIGEMMA_TOKENIZER

    @property
    def resolved_tokenizer_max_length(self) -> int:
        if self.tokenizer_max_length:
            return self.tokenizer_max_length
        full = {"pi05": 200, "pi0": 48}[self.backbone]
        length = full if self.backbone_size == "full" else {"pi05": 64, "pi0": 32}[self.backbone]
        if self.gripper_tokenizer == "language" and not (
            self.backbone == "pi05" and self.backbone_size == "full"
        ):
            length += 48  # room for the gripper's description in the prompt
        return length

    @property
    def resolved_moa_bottleneck(self) -> int:
        return self.moa_bottleneck or (64 if self.backbone_size == "full" else 16)

    @property
    def resolved_router_hidden_dim(self) -> int:
        return self.router_hidden_dim or (256 if self.backbone_size == "full" else 64)

    @property
    def resolved_baseline_num_tokens(self) -> int:
        return self.baseline_num_tokens or (
            self.platform_prompt_len + self.type_prompt_len + self.instance_prompt_len
        )

    @property
    def uses_moa(self) -> bool:
        """GVLA's dual MoA is built: always for gvla (unless ablated), for a baseline tokenizer
        only with ``baseline_moa``."""
        has_moa = self.gripper_tokenizer == "gvla" or self.baseline_moa
        return has_moa and (self.use_moa_platform or self.use_moa_gripper)

    @property
    def uses_gripper_head(self) -> bool:
        wanted = self.gripper_tokenizer == "gvla" if self.use_gripper_head is None else self.use_gripper_head
        return self.gripper_tokenizer != "none" and wanted and self.lambda_gripper > 0

    @property
    def uses_gripper_identity(self) -> bool:
        """Whether the model reads the gripper ids of a batch at all."""
        return self.gripper_tokenizer not in ("none", "language") or self.uses_gripper_head or self.uses_moa

    # --- vocabulary ----------------------------------------------------------------------------------
    def resolve_vocabulary(self, dataset_meta: Any | None = None) -> None:
        """Fill the gripper vocabulary (model side) and the dataset vocabulary (input side).

        See :func:`lerobot_gvla.vocabulary.resolve_vocabulary`: the package taxonomy, extended with any
        names the dataset's features add, then ``adapt_instances``; a dataset with gripper ids but no
        readable vocabulary is refused.
        """
        resolve_vocabulary(self, dataset_meta)

    # --- LeRobot contract ------------------------------------------------------------------------------
    def validate_features(self) -> None:
        # The gripper identity is an index, not a signal: keep it out of the features that LeRobot's
        # normalizer sees (dataset_to_policy_features types every observation.* key as STATE).
        for key in [k for k in (self.input_features or {}) if k.startswith(OBS_GRIPPER_PREFIX)]:
            del self.input_features[key]
        # pi0 / pi0.5 see RGB cameras only: a MiGA dataset's depth maps (one-channel VISUAL
        # features) stay in the data for other consumers but are not model inputs.
        for key, ft in list((self.input_features or {}).items()):
            if ft.type is FeatureType.VISUAL and len(ft.shape) == 3 and 1 in (ft.shape[0], ft.shape[-1]):
                del self.input_features[key]
        for i in range(self.empty_cameras):
            key = OBS_IMAGES + f".empty_camera_{i}"
            self.input_features[key] = PolicyFeature(
                type=FeatureType.VISUAL, shape=(3, *self.image_resolution)
            )
        if OBS_STATE not in self.input_features:
            self.input_features[OBS_STATE] = PolicyFeature(
                type=FeatureType.STATE, shape=(self.max_state_dim,)
            )
        if ACTION not in self.output_features:
            self.output_features[ACTION] = PolicyFeature(
                type=FeatureType.ACTION, shape=(self.max_action_dim,)
            )
        state_dim = self.input_features[OBS_STATE].shape[0]
        action_dim = self.output_features[ACTION].shape[0]
        if state_dim > self.max_state_dim or action_dim > self.max_action_dim:
            raise ValueError(
                f"state dim {state_dim} / action dim {action_dim} exceed max_state_dim "
                f"{self.max_state_dim} / max_action_dim {self.max_action_dim}"
            )

    def get_optimizer_preset(self) -> AdamWConfig:
        return GVLAAdamWConfig(
            lr=self.optimizer_lr,
            betas=self.optimizer_betas,
            eps=self.optimizer_eps,
            weight_decay=self.optimizer_weight_decay,
            grad_clip_norm=self.optimizer_grad_clip_norm,
            fused=self.optimizer_fused,
        )

    def get_scheduler_preset(self) -> CosineDecayWithWarmupSchedulerConfig | None:
        if self.optimizer_lr == 0:
            # a run that changes no weight (the 0-step reference of an adaptation: the
            # initialisation itself, saved through lerobot-train): nothing to schedule, and LeRobot's
            # cosine schedule divides by its peak rate
            return None
        return CosineDecayWithWarmupSchedulerConfig(
            peak_lr=self.optimizer_lr,
            decay_lr=self.scheduler_decay_lr,
            num_warmup_steps=self.scheduler_warmup_steps,
            num_decay_steps=self.scheduler_decay_steps,
        )

    @property
    def observation_delta_indices(self) -> None:
        return None

    @property
    def action_delta_indices(self) -> list:
        return list(range(self.chunk_size))

    @property
    def reward_delta_indices(self) -> None:
        return None

    def backbone_config(self):
        """The LeRobot ``PI05Config`` / ``PI0Config`` that the wrapped backbone reads."""
        if self.backbone == "pi05":
            from lerobot.policies.pi05.configuration_pi05 import PI05Config as BackboneConfig
        else:
            from lerobot.policies.pi0.configuration_pi0 import PI0Config as BackboneConfig
        names = {f.name for f in fields(BackboneConfig)}
        kwargs = {f.name: getattr(self, f.name) for f in fields(self) if f.name in names and f.init}
        kwargs["input_features"] = dict(self.input_features or {})
        kwargs["output_features"] = dict(self.output_features or {})
        kwargs["tokenizer_max_length"] = self.resolved_tokenizer_max_length
        kwargs["compile_model"] = False  # GVLA compiles (if asked) around its own forward
        return BackboneConfig(**kwargs)


# The fields marked `architecture(...)`, in declaration order: `init_from` copies them from the
# source checkpoint.
ARCHITECTURE_FIELDS: tuple[str, ...] = tuple(
    f.name for f in fields(GVLAConfig) if f.metadata.get(ARCHITECTURE)
)
