"""pi0 / pi0.5 backbones for GVLA, at LeRobot's full size or a CPU-sized tiny one.

GVLA never re-implements pi0 / pi0.5. It subclasses LeRobot's ``PI05Pytorch`` / ``PI0Pytorch`` and
``PaliGemmaWithExpertModel`` and overrides three narrow points:

* construction: ``full`` builds exactly LeRobot's modules (LeRobot's own ``PaliGemmaWithExpertModel``
  constructor with the Gemma 2B / 300M configs); ``tiny`` builds the same module classes
  (``PaliGemmaForConditionalGenerationWithPiGemma``, ``PiGemmaForCausalLM``) from small Gemma and
  SigLIP configs, because LeRobot's constructor fixes the SigLIP size and the vocabulary.
* ``embed_prefix``: calls LeRobot's, then prepends the gripper soft prompts (paper eq. 2) as
  bidirectional prefix tokens.
* ``PaliGemmaWithExpertModel.forward``: when adapters are active, the joint (training) pass runs the
  same per-layer function LeRobot runs (``compute_layer_complete``) and adds the MoA residual to the
  action-expert stream after the chosen layers; the suffix-only (denoising) pass gets the same
  residual from forward hooks on those expert layers. With no gripper context set and
  ``attention_implementation="eager"``, every call goes straight to LeRobot's code, so GVLA with its
  gripper parts off *is* the backbone; with ``"sdpa"`` (the default) the joint pass runs the same
  layer function in GVLA's loop with torch's fused attention in place of the explicit one
  (:mod:`lerobot_gvla.speedups`), equal up to float rounding.
"""

from __future__ import annotations

import contextlib
import json
import logging
import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch
from lerobot.policies.pi0 import modeling_pi0
from lerobot.policies.pi05 import modeling_pi05
from lerobot.policies.pi_gemma import (
    PaliGemmaForConditionalGenerationWithPiGemma,
    PiGemmaForCausalLM,
    layernorm_forward,
)
from torch import Tensor, nn

from .speedups import fused_attention

logger = logging.getLogger(__name__)

# LeRobot's PaliGemma: vocabulary 257152 (+ image token), SigLIP so400m/14, projection to 2048.
FULL_VOCAB_SIZE = 257152

# GVLA's own modules beside the backbone (``GVLAPolicy`` attributes, state-dict prefixes; see
# modeling_gvla): never in a pi0 / pi0.5 checkpoint, the parameters ``train_mode="gripper"`` trains.
GRIPPER_MODULES = ("gripper_conditioner", "moa", "gripper_head")


@dataclass
class TinySpec:
    """Sizes of the tiny backbone. 8 query heads throughout (LeRobot's joint attention assumes 8)."""

    width: int = 128
    depth: int = 4
    mlp_dim: int = 512
    expert_width: int = 64
    expert_mlp_dim: int = 256
    vision_width: int = 64
    vision_depth: int = 2
    vision_heads: int = 4
    vision_mlp_dim: int = 256
    patch_size: int = 8
    vocab_size: int = 1024

    @property
    def head_dim(self) -> int:
        return self.width // 8

    @classmethod
    def from_config(cls, config) -> TinySpec:
        return cls(**{f: getattr(config, f"tiny_{f}") for f in cls.__dataclass_fields__})


@dataclass
class GripperContext:
    """What the gripper components hand the backbone for one forward / sampling call."""

    prompt_tokens: Tensor | None = None  # (B, p, d_vlm), prepended to the prefix
    layer_deltas: dict[int, Callable[[Tensor], Tensor]] = field(default_factory=dict)  # expert layer -> dx
    # Prefix states to keep for the gripper head: "last_layer_input", "final_output" or None.
    capture: str | None = None
    # Filled by the backbone:
    prompt_len: int = 0
    lang_len: int = 0
    prefix_pad_masks: Tensor | None = None
    prefix_features: Tensor | None = None


class _Runtime:
    """Holder shared by the backbone and its PaliGemma-with-expert for the current context."""

    def __init__(self) -> None:
        self.ctx: GripperContext | None = None
        # attention_implementation="sdpa": the joint layers run torch's fused attention (speedups.py)
        self.fused_attention = False


# --------------------------------------------------------------------------------------------------
# PaliGemma + action expert
# --------------------------------------------------------------------------------------------------
class _PGWEMixin:
    """Adds the MoA residual to LeRobot's PaliGemmaWithExpertModel (no other change)."""

    _compute_layer: Callable  # LeRobot's compute_layer_complete of the matching backbone module
    _gvla_runtime: _Runtime

    @classmethod
    def build_tiny(
        cls, spec: TinySpec, use_adarms, precision, image_size, freeze_vision_encoder, train_expert_only
    ):
        """Same modules as LeRobot's constructor, from small Gemma / SigLIP configs."""
        from transformers.models.auto import CONFIG_MAPPING

        self = cls.__new__(cls)
        nn.Module.__init__(self)
        self.freeze_vision_encoder = freeze_vision_encoder
        self.train_expert_only = train_expert_only

        vlm = CONFIG_MAPPING["paligemma"]()
        vlm._vocab_size = spec.vocab_size
        vlm.image_token_index = spec.vocab_size
        text = vlm.text_config
        text.hidden_size = spec.width
        text.intermediate_size = spec.mlp_dim
        text.num_attention_heads = 8
        text.head_dim = spec.head_dim
        text.num_hidden_layers = spec.depth
        text.num_key_value_heads = 1
        text.hidden_activation = "gelu_pytorch_tanh"
        text.dtype = "float32"
        text.vocab_size = spec.vocab_size
        text.use_adarms = use_adarms[0]
        text.adarms_cond_dim = spec.width if use_adarms[0] else None
        vision = vlm.vision_config
        vision.image_size = image_size
        vision.hidden_size = spec.vision_width
        vision.intermediate_size = spec.vision_mlp_dim
        vision.num_hidden_layers = spec.vision_depth
        vision.num_attention_heads = spec.vision_heads
        vision.patch_size = spec.patch_size
        vision.projection_dim = spec.width
        vision.projector_hidden_act = "gelu_fast"
        vision.dtype = "float32"
        expert = CONFIG_MAPPING["gemma"](
            head_dim=spec.head_dim,
            hidden_size=spec.expert_width,
            intermediate_size=spec.expert_mlp_dim,
            num_attention_heads=8,
            num_hidden_layers=spec.depth,
            num_key_value_heads=1,
            vocab_size=spec.vocab_size,
            hidden_activation="gelu_pytorch_tanh",
            dtype="float32",
            use_adarms=use_adarms[1],
            adarms_cond_dim=spec.expert_width if use_adarms[1] else None,
        )
        self.paligemma = PaliGemmaForConditionalGenerationWithPiGemma(config=vlm)
        self.gemma_expert = PiGemmaForCausalLM(config=expert)
        self.gemma_expert.model.embed_tokens = None
        self.to_bfloat16_for_selected_params(precision)
        self._set_requires_grad()
        return self

    def forward(
        self,
        attention_mask=None,
        position_ids=None,
        past_key_values=None,
        inputs_embeds=None,
        use_cache=None,
        adarms_cond=None,
    ):
        runtime = getattr(self, "_gvla_runtime", None)
        ctx = runtime and runtime.ctx
        fused = bool(runtime and runtime.fused_attention)
        joint = inputs_embeds[0] is not None and inputs_embeds[1] is not None
        if not joint or ((ctx is None or not ctx.layer_deltas) and not fused):
            # LeRobot's code path, unchanged (the suffix-only pass gets its MoA from layer hooks).
            with fused_attention(fused):
                outputs, cache = super().forward(
                    attention_mask=attention_mask,
                    position_ids=position_ids,
                    past_key_values=past_key_values,
                    inputs_embeds=inputs_embeds,
                    use_cache=use_cache,
                    adarms_cond=adarms_cond,
                )
            if ctx is not None and ctx.capture == "final_output" and inputs_embeds[0] is not None:
                ctx.prefix_features = outputs[0]
            return outputs, cache
        # The joint pass runs LeRobot's layer function in a loop of ours: for the MoA residual, and so
        # that with fused attention a checkpointed layer's recomputation (in backward) runs it too.
        return self._joint_forward(ctx, attention_mask, position_ids, inputs_embeds, adarms_cond, fused)

    @classmethod
    def _fused_compute_layer(cls, *args, **kwargs):
        with fused_attention():
            return cls._compute_layer(*args, **kwargs)

    def _joint_forward(self, ctx, attention_mask, position_ids, inputs_embeds, adarms_cond, fused):
        if adarms_cond is None:
            adarms_cond = [None, None]
        vlm_model = self.paligemma.model.language_model
        expert_model = self.gemma_expert.model
        checkpointing = self.training and (
            getattr(expert_model, "gradient_checkpointing", False)
            or getattr(self, "gradient_checkpointing", False)
        )
        depth = len(expert_model.layers)
        deltas = {(i % depth): fn for i, fn in ctx.layer_deltas.items()} if ctx is not None else {}
        compute_layer = type(self)._fused_compute_layer if fused else type(self)._compute_layer
        embeds = list(inputs_embeds)
        for i, layers in enumerate(zip(vlm_model.layers, expert_model.layers, strict=True)):
            kwargs = {"layers": layers, "rotary_emb": vlm_model.rotary_emb}
            if checkpointing:
                embeds = torch.utils.checkpoint.checkpoint(
                    compute_layer,
                    embeds,
                    attention_mask,
                    position_ids,
                    adarms_cond,
                    use_reentrant=False,
                    preserve_rng_state=False,
                    **kwargs,
                )
            else:
                embeds = compute_layer(embeds, attention_mask, position_ids, adarms_cond, **kwargs)
            if i in deltas:
                embeds = [embeds[0], embeds[1] + deltas[i](embeds[1])]
        norms = (vlm_model.norm, expert_model.norm)
        outputs = [layernorm_forward(norms[j], embeds[j], adarms_cond[j])[0] for j in range(2)]
        if ctx is not None and ctx.capture == "final_output":
            ctx.prefix_features = outputs[0]
        return outputs, None


class PI05PaliGemmaWithExpert(_PGWEMixin, modeling_pi05.PaliGemmaWithExpertModel):
    _compute_layer = staticmethod(modeling_pi05.compute_layer_complete)


class PI0PaliGemmaWithExpert(_PGWEMixin, modeling_pi0.PaliGemmaWithExpertModel):
    _compute_layer = staticmethod(modeling_pi0.compute_layer_complete)


# --------------------------------------------------------------------------------------------------
# pi0 / pi0.5 core models
# --------------------------------------------------------------------------------------------------
class _BackboneMixin:
    """Construction at full / tiny size, soft prompts in the prefix, MoA hooks on the expert."""

    _pgwe_cls: type
    _adarms: list[bool]
    _lerobot_module: Any

    def _gvla_build(self, config, size: str, tiny: TinySpec | None, rtc_processor=None) -> None:
        nn.Module.__init__(self)
        self.config = config
        self.rtc_processor = rtc_processor
        self.backbone_size = size
        if size == "full":
            vlm_cfg = self._lerobot_module.get_gemma_config(config.paligemma_variant)
            expert_cfg = self._lerobot_module.get_gemma_config(config.action_expert_variant)
            # LeRobot's own constructor: the published architecture, key for key.
            self.paligemma_with_expert = self._pgwe_cls(
                vlm_cfg,
                expert_cfg,
                use_adarms=list(self._adarms),
                precision=config.dtype,
                image_size=config.image_resolution[0],
                freeze_vision_encoder=config.freeze_vision_encoder,
                train_expert_only=config.train_expert_only,
            )
            width = expert_cfg.width
        else:
            tiny = tiny or TinySpec()
            self.paligemma_with_expert = self._pgwe_cls.build_tiny(
                tiny,
                use_adarms=list(self._adarms),
                precision=config.dtype,
                image_size=config.image_resolution[0],
                freeze_vision_encoder=config.freeze_vision_encoder,
                train_expert_only=config.train_expert_only,
            )
            width = tiny.expert_width
        self._build_projections(config, width)
        self.gradient_checkpointing_enabled = False
        self._gvla_runtime = _Runtime()
        # plain attribute (not a submodule): the PaliGemma-with-expert reads the same holder
        object.__setattr__(self.paligemma_with_expert, "_gvla_runtime", self._gvla_runtime)
        self._moa_hook_handles: list = []
        # The prefix states entering the last VLM layer, for the gripper head (both LeRobot's joint
        # pass and the prefix-only pass call this norm on them).
        last_vlm_layer = self.paligemma_with_expert.paligemma.model.language_model.layers[-1]
        last_vlm_layer.input_layernorm.register_forward_pre_hook(self._capture_last_layer_input)

    def _capture_last_layer_input(self, module, args):
        ctx = self._gvla_runtime.ctx
        if ctx is not None and ctx.capture == "last_layer_input":
            ctx.prefix_features = args[0]

    # --- gripper context ---------------------------------------------------------------------------
    @contextlib.contextmanager
    def gripper_context(self, ctx: GripperContext | None) -> Iterator[GripperContext | None]:
        previous = self._gvla_runtime.ctx
        self._gvla_runtime.ctx = ctx
        try:
            yield ctx
        finally:
            # With gradient checkpointing, backward() re-runs the checkpointed forward after this
            # block has exited: the context must still be there, so it stays until the next call.
            if not (self.training and self.gradient_checkpointing_enabled and torch.is_grad_enabled()):
                self._gvla_runtime.ctx = previous

    def install_moa_hooks(self, layers: list[int]) -> None:
        """Forward hooks that add the MoA residual after expert layers in the suffix-only pass."""
        for handle in self._moa_hook_handles:
            handle.remove()
        self._moa_hook_handles = []
        expert_layers = self.paligemma_with_expert.gemma_expert.model.layers
        depth = len(expert_layers)
        for idx in sorted({i % depth for i in layers}):

            def hook(module, args, output, _idx=idx):
                ctx = self._gvla_runtime.ctx
                if ctx is None or not ctx.layer_deltas:
                    return output
                fn = next((f for i, f in ctx.layer_deltas.items() if i % depth == _idx), None)
                return output if fn is None else output + fn(output)

            self._moa_hook_handles.append(expert_layers[idx].register_forward_hook(hook))

    def embed_prefix(self, images, img_masks, tokens, masks):
        embs, pad_masks, att_masks = super().embed_prefix(images, img_masks, tokens, masks)
        ctx = self._gvla_runtime.ctx
        if ctx is None:
            return embs, pad_masks, att_masks
        ctx.lang_len = tokens.shape[1]
        prompts = ctx.prompt_tokens
        if prompts is not None and prompts.shape[1] > 0:
            bsize, p = prompts.shape[:2]
            embs = torch.cat([prompts.to(embs.dtype), embs], dim=1)
            ones = torch.ones(bsize, p, dtype=pad_masks.dtype, device=pad_masks.device)
            pad_masks = torch.cat([ones, pad_masks], dim=1)
            zeros = torch.zeros(bsize, p, dtype=att_masks.dtype, device=att_masks.device)
            att_masks = torch.cat([zeros, att_masks], dim=1)  # bidirectional with the prefix
            ctx.prompt_len = p
        ctx.prefix_pad_masks = pad_masks
        return embs, pad_masks, att_masks

    @property
    def vlm_width(self) -> int:
        return self.paligemma_with_expert.paligemma.config.text_config.hidden_size

    @property
    def expert_width(self) -> int:
        return self.paligemma_with_expert.gemma_expert.config.hidden_size

    @property
    def expert_depth(self) -> int:
        return len(self.paligemma_with_expert.gemma_expert.model.layers)


class GVLAPI05Backbone(_BackboneMixin, modeling_pi05.PI05Pytorch):
    """LeRobot's ``PI05Pytorch`` with GVLA's construction and prefix / expert hooks."""

    _pgwe_cls = PI05PaliGemmaWithExpert
    _adarms = (False, True)
    _lerobot_module = modeling_pi05

    def __init__(self, config, size: str = "full", tiny: TinySpec | None = None, rtc_processor=None):
        self._gvla_build(config, size, tiny, rtc_processor)

    def _build_projections(self, config, width: int) -> None:
        self.action_in_proj = nn.Linear(config.max_action_dim, width)
        self.action_out_proj = nn.Linear(width, config.max_action_dim)
        self.time_mlp_in = nn.Linear(width, width)
        self.time_mlp_out = nn.Linear(width, width)


class GVLAPI0Backbone(_BackboneMixin, modeling_pi0.PI0Pytorch):
    """LeRobot's ``PI0Pytorch`` with GVLA's construction and prefix / expert hooks."""

    _pgwe_cls = PI0PaliGemmaWithExpert
    _adarms = (False, False)
    _lerobot_module = modeling_pi0

    def __init__(self, config, size: str = "full", tiny: TinySpec | None = None, rtc_processor=None):
        self._gvla_build(config, size, tiny, rtc_processor)

    def _build_projections(self, config, width: int) -> None:
        self.action_in_proj = nn.Linear(config.max_action_dim, width)
        self.action_out_proj = nn.Linear(width, config.max_action_dim)
        self.state_proj = nn.Linear(config.max_state_dim, width)
        self.action_time_mlp_in = nn.Linear(2 * width, width)
        self.action_time_mlp_out = nn.Linear(width, width)


BACKBONE_CLASSES = {"pi05": GVLAPI05Backbone, "pi0": GVLAPI0Backbone}


def build_backbone(name: str, backbone_config, size: str, tiny: TinySpec | None = None, rtc_processor=None):
    return BACKBONE_CLASSES[name](backbone_config, size=size, tiny=tiny, rtc_processor=rtc_processor)


# --------------------------------------------------------------------------------------------------
# Weight loading (LeRobot checkpoint format: model.safetensors with "model."-prefixed keys)
# --------------------------------------------------------------------------------------------------
def resolve_checkpoint_file(name_or_path: str, filename: str = "model.safetensors") -> Path:
    """A local folder, a file, or a hub id (the Hub cache works offline with HF_HUB_OFFLINE=1)."""
    path = Path(name_or_path)
    if path.is_file():
        return path
    if path.is_dir():
        candidate = path / filename
        if not candidate.is_file():
            raise FileNotFoundError(f"{filename} not found in the local folder {str(path)!r}")
        return candidate
    from huggingface_hub import hf_hub_download

    try:
        return Path(hf_hub_download(repo_id=str(name_or_path), filename=filename))
    except Exception as err:
        raise FileNotFoundError(
            f"could not get {filename} for {name_or_path!r}: not a local folder, and the Hub "
            f"(or its offline cache) did not have it ({type(err).__name__}: {err})"
        ) from None


def checkpoint_type(name_or_path: str) -> str | None:
    try:
        cfg = resolve_checkpoint_file(name_or_path, "config.json")
    except FileNotFoundError:
        return None
    return json.loads(cfg.read_text()).get("type")


def backbone_state_dict(policy_like, name_or_path: str, backbone: str) -> dict[str, Tensor]:
    """A LeRobot pi0 / pi0.5 checkpoint's weights, keys fixed the way LeRobot fixes them."""
    from safetensors.torch import load_file

    state = load_file(str(resolve_checkpoint_file(name_or_path)))
    policy_cls = modeling_pi05.PI05Policy if backbone == "pi05" else modeling_pi0.PI0Policy
    # LeRobot's own key fixer (adaRMS / time-MLP renames, lm_head -> embed_tokens); it only needs
    # `self.model.paligemma_with_expert`, which GVLA's policy has.
    fixed = policy_cls._fix_pytorch_state_dict_keys(policy_like, state, policy_like.config)
    return {k if k.startswith("model.") else f"model.{k}": v for k, v in fixed.items()}


def load_backbone_weights(policy, name_or_path: str, backbone: str, backbone_prefix: str = "model.") -> dict:
    """Load a pi0 / pi0.5 checkpoint into ``policy.model``'s backbone part.

    Returns ``{"missing": [...], "unexpected": [...]}`` restricted to backbone keys (GVLA's own
    gripper modules are never in such a checkpoint); raises when either is not empty.
    """
    state = backbone_state_dict(policy, name_or_path, backbone)
    own = policy.state_dict()
    gvla_keys = {k for k in own if _is_gvla_key(k)}
    shape_errors = [
        f"{k}: checkpoint {tuple(v.shape)} vs model {tuple(own[k].shape)}"
        for k, v in state.items()
        if k in own and own[k].shape != v.shape
    ]
    if shape_errors:
        raise ValueError(
            f"{name_or_path!r} does not fit this {backbone} backbone (size / variant mismatch?): "
            + "; ".join(shape_errors[:5])
        )
    result = policy.load_state_dict(state, strict=False)
    missing = [k for k in result.missing_keys if k not in gvla_keys and k.startswith(backbone_prefix)]
    # A weight tied to a loaded one (lm_head <-> embed_tokens) is not missing.
    params = dict(policy.named_parameters(remove_duplicate=False))
    loaded_ptrs = {params[k].data_ptr() for k in state if k in params}
    missing = [k for k in missing if k not in params or params[k].data_ptr() not in loaded_ptrs]
    unexpected = list(result.unexpected_keys)
    if missing or unexpected:
        raise ValueError(
            f"loading the {backbone} backbone from {name_or_path!r}: {len(missing)} missing keys "
            f"{missing[:5]}, {len(unexpected)} unexpected keys {unexpected[:5]}"
        )
    return {"missing": missing, "unexpected": unexpected}


def _is_gvla_key(key: str) -> bool:
    return any(re.match(rf"^{m}\.", key) for m in GRIPPER_MODULES)
