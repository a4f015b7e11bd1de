"""GVLA against its own backbone, in the same run.

* added parameters at ``full`` size (built on the meta device: no memory), goal <= 0.5 %;
* training step time (forward + backward + AdamW step, each policy with its own optimizer kept
  across steps, as in training) and action-chunk latency (``predict_action_chunk``: prefix once,
  ``num_inference_steps`` denoising steps) at ``tiny`` size on CPU, goals <= 3 % / <= 2 %. GVLA and
  the backbone run interleaved, and the figures are the median over rounds of each round's GVLA /
  backbone ratio (one call of each per round, the order cycling through all permutations), in
  wall-clock time and in the process's CPU time (robust on a shared machine; use ``--threads 1``
  there, since idle OpenMP threads spin and count as CPU time).
* the overheads at ``full`` size, from the FLOPs of each part: printed as an estimate (no GPU run);
  ``bench/gpu_check.py`` measures them on a GPU.
* ``--components``: where GVLA's extra time goes, each part timed on its own (forward + backward,
  paired medians) at the shapes of the tiny training step: the prompt tokens in the prefix (the
  backbone with extra prefix tokens and nothing else), the gripper-id read, the prompt lookup, the
  routers, the adapters, the load-balance loss, the gripper head, the optimizer's extra parameters
  and the ``gvla_gripper_processor`` step; and the overhead they imply at ``full`` size.

The backbone is GVLA with ``gripper_tokenizer=none``: the parity tests show it computes exactly
what LeRobot's pi0 / pi0.5 computes. A second copy of the backbone runs in the same rounds; its
difference to the first is the measurement's noise floor. The machine's load average is printed,
and when the noise floor of the chosen clock (``--clock``) exceeds ``--max_noise_pct`` (1 %) for
the training step or the action chunk, no overhead is reported: exit status 3.

glibc returns freed heap memory to the system and takes it back on the next step, so a step can
cost tens of thousands of page faults or none, at random: the benchmark fixes the allocator's trim
and mmap thresholds (``--malloc=default`` keeps glibc's defaults) and prints the page faults per
step of each policy.

    .venv/bin/python bench/bench_policy.py --backbone pi05 --threads 1 --components
"""

from __future__ import annotations

import argparse
import contextlib
import ctypes
import datetime
import itertools
import json
import os
import resource
import statistics
import sys
import time
from collections.abc import Callable

os.environ.setdefault("HF_HUB_OFFLINE", "1")

import torch
from lerobot.configs import FeatureType, PolicyFeature
from lerobot.utils.constants import ACTION, OBS_LANGUAGE_ATTENTION_MASK, OBS_LANGUAGE_TOKENS, OBS_STATE

from lerobot_gvla.configuration_gvla import GVLAConfig
from lerobot_gvla.modeling_gvla import GVLAPolicy

IMG = 64


def features(img: int):
    inputs = {
        "observation.images.front": PolicyFeature(FeatureType.VISUAL, (3, img, img)),
        "observation.images.wrist": PolicyFeature(FeatureType.VISUAL, (3, img, img)),
        OBS_STATE: PolicyFeature(FeatureType.STATE, (8,)),
    }
    return inputs, {ACTION: PolicyFeature(FeatureType.ACTION, (7,))}


def full_size_parameters(backbone: str) -> dict:
    inputs, outputs = features(224)
    cfg = GVLAConfig(backbone=backbone, input_features=inputs, output_features=outputs, device="cpu")
    with torch.device("meta"):
        policy = GVLAPolicy(cfg, load_pretrained_weights=False)  # shapes only: no weights to load
    base = sum(p.numel() for p in policy.model.parameters())
    added = policy.num_added_parameters()
    return {"backbone_params": base, "added_params": added, "added_pct": 100.0 * added / base}


def make_batch(bsize: int, chunk: int, lang: int, seed: int = 0, img: int = IMG) -> dict:
    """A random batch of ``features(img)``: two cameras, state, an action chunk, language tokens and
    gripper ids (on the CPU; move it to the policy's device)."""
    g = torch.Generator().manual_seed(seed)
    batch = {
        "observation.images.front": torch.rand(bsize, 3, img, img, generator=g),
        "observation.images.wrist": torch.rand(bsize, 3, img, img, generator=g),
        OBS_STATE: torch.randn(bsize, 8, generator=g),
        ACTION: torch.randn(bsize, chunk, 7, generator=g),
        OBS_LANGUAGE_TOKENS: torch.randint(4, 600, (bsize, lang), generator=g),
        OBS_LANGUAGE_ATTENTION_MASK: torch.ones(bsize, lang, dtype=torch.bool),
        "observation.gripper.platform": torch.randint(0, 4, (bsize,), generator=g),
        "observation.gripper.type": torch.randint(0, 5, (bsize,), generator=g),
        "observation.gripper.instance": torch.randint(0, 8, (bsize,), generator=g),
    }
    return batch


def tiny_policies(args) -> dict[str, GVLAPolicy]:
    inputs, outputs = features(IMG)
    common = dict(
        backbone=args.backbone,
        backbone_size="tiny",
        chunk_size=args.chunk,
        n_action_steps=args.chunk,
        device="cpu",
        input_features=inputs,
        output_features=outputs,
    )
    torch.manual_seed(0)
    gvla = GVLAPolicy(GVLAConfig(**common))
    out = {}
    for name in ("backbone", "backbone_copy"):  # the copy measures the noise floor (A/A)
        base = GVLAPolicy(GVLAConfig(**dict(common, input_features=dict(inputs), gripper_tokenizer="none")))
        base.load_state_dict(gvla.state_dict(), strict=False)
        out[name] = base
    out["gvla"] = gvla
    return out


def _timed(fn, iters: int) -> tuple[float, float, int]:
    """(wall, process CPU) seconds per call, and minor page faults per call."""
    faults = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    wall, cpu = time.perf_counter(), time.process_time()
    for _ in range(iters):
        fn()
    wall, cpu = (time.perf_counter() - wall) / iters, (time.process_time() - cpu) / iters
    return wall, cpu, (resource.getrusage(resource.RUSAGE_SELF).ru_minflt - faults) // iters


def make_optimizer(params) -> torch.optim.Optimizer:
    """The benchmarks' optimizer: AdamW (torch's default implementation for the device)."""
    return torch.optim.AdamW(params, lr=1e-5)


class Runner:
    """A policy's training step (with its own AdamW, kept across steps) and its action chunk.

    ``optimizer``: an AdamW to use instead of a new one (policies that share their backbone's weights
    share it too: a parameter without a gradient is skipped by the step). ``autocast``: a context
    for the forward passes (mixed precision). ``sync``: called at the end of each call, so that a
    clock read after it covers the device's work (``torch.cuda.synchronize``).
    """

    def __init__(
        self,
        policy: GVLAPolicy,
        train_batch: dict,
        infer_batch: dict,
        optimizer: torch.optim.Optimizer | None = None,
        autocast: Callable[[], contextlib.AbstractContextManager] = contextlib.nullcontext,
        sync: Callable[[], None] | None = None,
    ):
        self.policy, self.train_batch, self.infer_batch = policy, train_batch, infer_batch
        self.opt = optimizer if optimizer is not None else make_optimizer(policy.get_optim_params())
        self.autocast, self.sync = autocast, sync

    def train_step(self) -> None:
        self.policy.train()
        with self.autocast():
            loss, _ = self.policy.forward(self.train_batch)
        self.opt.zero_grad(set_to_none=True)
        loss.backward()  # outside autocast, as torch recommends (and lerobot-train does)
        self.opt.step()
        if self.sync is not None:
            self.sync()

    def chunk(self) -> None:
        self.policy.eval()
        with self.autocast():
            self.policy.predict_action_chunk(self.infer_batch)
        if self.sync is not None:
            self.sync()


def tune_malloc() -> bool:
    """Keep freed heap memory in the process (glibc): no page-fault storms between steps."""
    try:
        libc = ctypes.CDLL("libc.so.6")
    except OSError:
        return False
    m_trim_threshold, m_mmap_threshold = -1, -3
    return bool(libc.mallopt(m_trim_threshold, 1 << 30)) and bool(libc.mallopt(m_mmap_threshold, 32 << 20))


def paired(
    runners: dict, kind: str, rounds: int, iters: int, deadline: float | None = None
) -> dict[str, list[tuple[float, float, int]]]:
    """One call of each runner per round, the order cycling through every permutation (load changes
    and any effect of a call's position in the round hit all runners alike).

    ``deadline`` (a ``time.perf_counter()`` value): no new round starts after it, so fewer than
    ``rounds`` rounds may come back (at least one); every runner has the same number of calls."""
    times: dict[str, list] = {name: [] for name in runners}
    orders = list(itertools.permutations(runners))
    for r in range(rounds):
        if r and deadline is not None and time.perf_counter() >= deadline:
            break
        for name in orders[r % len(orders)]:
            fn = runners[name].train_step if kind == "train" else runners[name].chunk
            times[name].append(_timed(fn, iters))
    return times


def summarize(times: dict, reference: str = "backbone") -> dict:
    out = {}
    for clock, col in (("wall", 0), ("cpu", 1)):
        series = {name: [t[col] for t in v] for name, v in times.items()}
        for name, values in series.items():
            out[f"{clock}_{name}_s"] = statistics.median(values)
            ratios = [a / b for a, b in zip(values, series[reference], strict=True)]
            out[f"{clock}_{name}_pct"] = 100.0 * (statistics.median(ratios) - 1.0)
    for name, v in times.items():
        out[f"faults_{name}"] = statistics.median(t[2] for t in v)
    return out


# --------------------------------------------------------------------------------------------------
# Components
# --------------------------------------------------------------------------------------------------
def _median_cost(fn, rounds: int) -> float:
    """Median CPU seconds of ``fn`` (forward + backward of one part), after warm-up."""
    for _ in range(10):
        fn()
    values = []
    for _ in range(rounds):
        t = time.process_time()
        fn()
        values.append(time.process_time() - t)
    return statistics.median(values)


def component_costs(args, policies: dict, train_batch: dict, rounds: int) -> dict:
    """Each of GVLA's parts timed on its own at the tiny training step's shapes (ms, CPU time)."""
    import torch.nn.functional as F

    from lerobot_gvla.moa import load_balance_loss

    gvla = policies["gvla"]
    gvla.train()
    cfg = gvla.config
    bsize = train_batch[OBS_STATE].shape[0]
    vocab = cfg.gripper_vocabulary
    pools = {"platform": len(vocab["platform"]), "gripper": len(vocab["type"])}
    ids = gvla._gripper_ids(train_batch)
    enc = gvla.gripper_conditioner(ids)
    prompt_len = enc.tokens.shape[1]
    prefix = prefix_length(cfg) + prompt_len
    expert = gvla.model.expert_width
    x = torch.randn(bsize, args.chunk, expert, requires_grad=True)
    feats = torch.randn(bsize, prefix, gvla.model.vlm_width, requires_grad=True)
    mask = torch.ones(bsize, prefix, dtype=torch.bool)

    def keys():
        e = gvla.gripper_conditioner(ids)
        return e.platform_key.detach().requires_grad_(), e.gripper_key.detach().requires_grad_()

    pk, gk = keys()
    moas = list(gvla.moa.values())

    def routers():
        out = [m.route(pk, gk, ids.platform, ids.type) for m in moas]
        sum(r.weights.sum() + r.probs.sum() for layer in out for r in layer.values()).backward()

    routes = [{k: _detached(r) for k, r in m.route(pk, gk, ids.platform, ids.type).items()} for m in moas]

    def adapters():
        sum((x + m.prepare(r)(x)).sum() for m, r in zip(moas, routes, strict=True)).backward()

    def lb():
        load_balance_loss(routes, pools).backward()

    def head():
        ctx = type("Ctx", (), {})()
        ctx.prefix_features, ctx.prompt_len, ctx.lang_len, ctx.prefix_pad_masks = (
            feats,
            prompt_len,
            cfg.resolved_tokenizer_max_length,
            mask,
        )
        logits = gvla.gripper_head(gvla._pooled_visual(ctx))
        ce = F.cross_entropy(logits, ids.type)
        (logits.argmax(dim=-1) == ids.type).float().mean().item()
        ce.backward()

    def prompts():
        e = gvla.gripper_conditioner(ids)
        (e.tokens.sum() + e.platform_key.sum() + e.gripper_key.sum()).backward()

    def read_ids():
        gvla._gripper_ids(train_batch)

    costs = {
        "gripper ids (range checks)": _median_cost(read_ids, rounds),
        "prompt lookup (P(r), P(g), P(u), router keys)": _median_cost(prompts, rounds),
        "routers (2 MLPs, top-k)": _median_cost(routers, rounds),
        "adapters (gather, fuse, apply)": _median_cost(adapters, rounds),
        "load-balance loss": _median_cost(lb, rounds),
        "gripper head (pool, linear, CE)": _median_cost(head, rounds),
    }
    costs["optimizer (GVLA's extra parameters)"] = optimizer_extra_cost(gvla, rounds)
    costs["gvla_gripper_processor step (per batch)"] = processor_step_cost(gvla, bsize, rounds)
    return {k: 1e3 * v for k, v in costs.items()}


def _detached(r):
    """A router's output as leaves that take gradients (each part's backward stops at its inputs)."""
    from lerobot_gvla.moa import Routing

    def leaf(t):
        return t.detach().requires_grad_()

    return Routing(
        pool=r.pool, indices=r.indices, weights=leaf(r.weights), gates=leaf(r.gates), probs=leaf(r.probs)
    )


def optimizer_extra_cost(gvla: GVLAPolicy, rounds: int) -> float:
    """AdamW step over GVLA's own parameters alone (what it adds to the backbone's step)."""
    params = gvla.gripper_parameters()
    for p in params:
        p.grad = torch.randn_like(p)
    opt = make_optimizer(params)
    return _median_cost(opt.step, rounds)


def processor_step_cost(gvla: GVLAPolicy, bsize: int, rounds: int) -> float:
    """The gvla_gripper_processor step on a dataset batch (the only step pi0.5's pipeline lacks)."""
    from lerobot.processor.converters import batch_to_transition

    from lerobot_gvla.processor_gvla import GVLAGripperProcessorStep

    cfg = gvla.config
    vocab = cfg.gripper_vocabulary
    step = GVLAGripperProcessorStep(
        model_vocabulary=vocab, source_vocabulary=vocab, instance_types=cfg.gripper_instance_types
    )
    g = torch.Generator().manual_seed(0)
    batch = {
        OBS_STATE: torch.randn(bsize, 8, generator=g),
        "index": torch.arange(bsize),
        "episode_index": torch.zeros(bsize, dtype=torch.int64),
        "task": ["pick up the red cube"] * bsize,
    }
    instances = torch.randint(0, len(vocab["instance"]), (bsize,), generator=g)
    types = [vocab["type"].index(cfg.gripper_instance_types[vocab["instance"][i]]) for i in instances]
    batch["observation.gripper.platform"] = torch.randint(0, len(vocab["platform"]), (bsize, 1), generator=g)
    batch["observation.gripper.type"] = torch.tensor(types)[:, None]
    batch["observation.gripper.instance"] = instances[:, None]
    return _median_cost(lambda: step(batch_to_transition(dict(batch))), rounds)


def prefix_length(cfg: GVLAConfig) -> int:
    """Tokens of the backbone's prefix: image patches of every camera, then the language tokens."""
    side = cfg.image_resolution[0]
    patches = (side // cfg.tiny_patch_size) ** 2 if cfg.backbone_size == "tiny" else (side // 14) ** 2
    return len(cfg.image_features) * patches + cfg.resolved_tokenizer_max_length


def prompt_token_cost(args, rounds: int, extra: int = 12) -> dict:
    """The backbone with ``extra`` prefix tokens and nothing else (the ``padding`` baseline without
    its head) against the plain backbone: the cost of one prefix token, paired medians."""
    inputs, outputs = features(IMG)
    common = dict(
        backbone=args.backbone,
        backbone_size="tiny",
        chunk_size=args.chunk,
        n_action_steps=args.chunk,
        device="cpu",
        input_features=inputs,
        output_features=outputs,
    )
    torch.manual_seed(0)
    base = GVLAPolicy(GVLAConfig(**dict(common, input_features=dict(inputs), gripper_tokenizer="none")))
    tokens = GVLAPolicy(
        GVLAConfig(
            **dict(
                common,
                input_features=dict(inputs),
                gripper_tokenizer="padding",
                use_gripper_head=False,
                baseline_num_tokens=extra,
            )
        )
    )
    lang = base.config.resolved_tokenizer_max_length
    runners = {
        "backbone": Runner(
            base, make_batch(args.train_batch, args.chunk, lang), make_batch(1, args.chunk, lang, 1)
        ),
        "tokens": Runner(
            tokens, make_batch(args.train_batch, args.chunk, lang), make_batch(1, args.chunk, lang, 1)
        ),
    }
    for r in runners.values():
        r.train_step()
        r.chunk()
    out = {"extra_tokens": extra, "prefix_tokens": prefix_length(base.config)}
    for kind, n in (("train", rounds), ("infer", rounds * 4)):
        summary = summarize(paired(runners, kind, n, 1))
        out[f"{kind}_per_token_pct"] = summary["cpu_tokens_pct"] / extra
    return out


def _flops(policy: GVLAPolicy, prefix: int, suffix: int) -> float:
    """Forward FLOPs of the backbone for one sample (matmuls: 2 per weight and token, plus attention)."""
    pgwe = policy.model.paligemma_with_expert
    lm = pgwe.paligemma.model.language_model
    vlm = sum(p.numel() for p in lm.parameters()) - lm.embed_tokens.weight.numel()
    vision = sum(p.numel() for p in pgwe.paligemma.model.vision_tower.parameters())
    expert = sum(p.numel() for p in pgwe.gemma_expert.model.parameters())
    cfg = policy.config
    patches = prefix_length(cfg) - cfg.resolved_tokenizer_max_length
    text, ex = pgwe.paligemma.config.text_config, pgwe.gemma_expert.config
    q_vlm, q_ex = text.num_attention_heads * text.head_dim, ex.num_attention_heads * ex.head_dim
    attention = 4 * text.num_hidden_layers * prefix * prefix * q_vlm
    attention += 4 * ex.num_hidden_layers * suffix * (prefix + suffix) * q_ex
    return 2.0 * (vlm * prefix + vision * patches + expert * suffix) + attention


def gripper_part_flops(policy: GVLAPolicy, prefix: int, suffix: int) -> float:
    """Forward FLOPs of the adapters, routers and gripper head for one sample."""
    cfg = policy.config
    d, b, k = policy.model.expert_width, cfg.resolved_moa_bottleneck, cfg.moa_top_k
    adapters = 2 * (2 * k) * (2 * d * b) * suffix * len(policy.moa_layers)
    routers = 2 * sum(
        p.numel() for m in (policy.moa or {}).values() for n, p in m.named_parameters() if "router" in n
    )
    head = 2 * policy.model.vlm_width * len(cfg.gripper_vocabulary["type"]) + prefix * policy.model.vlm_width
    return float(adapters + routers + head)


def flop_shares(policy: GVLAPolicy, suffix: int) -> dict:
    """GVLA's extra FLOPs over its backbone's: the prompt tokens, and the gripper parts."""
    cfg = policy.config
    prefix = prefix_length(cfg)
    prompts = sum(getattr(cfg, f"{lv}_prompt_len") for lv in ("platform", "type", "instance"))
    base = _flops(policy, prefix, suffix)
    return {
        "prefix_tokens": prefix,
        "prompt_tokens": prompts,
        "prompt_tokens_pct": 100.0 * (_flops(policy, prefix + prompts, suffix) - base) / base,
        "per_token_pct": 100.0 * (_flops(policy, prefix + 1, suffix) - base) / base,
        "gripper_parts_pct": 100.0 * gripper_part_flops(policy, prefix + prompts, suffix) / base,
    }


def full_size_estimate(backbone: str) -> dict:
    """GVLA's expected overhead at ``full`` size from the same per-part costs.

    At full size the step is compute-bound, so each part costs its arithmetic: the prompt tokens
    what 12 more prefix tokens cost the backbone (linear layers and attention), the adapters,
    routers and head their FLOPs (shapes from the meta device; the training step's backward costs
    about twice its forward for every part alike, so the shares hold for it too). The action chunk
    computes the prefix once and the expert ``num_inference_steps`` times.
    """
    inputs, outputs = features(224)
    cfg = GVLAConfig(backbone=backbone, input_features=inputs, output_features=outputs, device="cpu")
    with torch.device("meta"):
        policy = GVLAPolicy(cfg, load_pretrained_weights=False)  # shapes only: no weights to load
    train = flop_shares(policy, cfg.chunk_size)
    prefix, prompts = train["prefix_tokens"], train["prompt_tokens"]
    # action chunk: prefix pass once (no suffix), then the suffix with the cached prefix per step
    steps = cfg.num_inference_steps
    base = _flops(policy, prefix, 0) + steps * (
        _flops(policy, prefix, cfg.chunk_size) - _flops(policy, prefix, 0)
    )
    more = _flops(policy, prefix + prompts, 0) + steps * (
        _flops(policy, prefix + prompts, cfg.chunk_size) - _flops(policy, prefix + prompts, 0)
    )
    adapters = steps * 2 * (2 * cfg.moa_top_k) * (2 * policy.model.expert_width * cfg.resolved_moa_bottleneck)
    adapters *= cfg.chunk_size * len(policy.moa_layers)
    return {
        **train,
        "train_pct": train["prompt_tokens_pct"] + train["gripper_parts_pct"],
        "chunk_prompt_tokens_pct": 100.0 * (more - base) / base,
        "chunk_pct": 100.0 * (more - base + adapters) / base,
    }


def full_size_estimate_line(est: dict) -> str:
    """The full-size overheads of ``full_size_estimate`` as one line that says they are estimated."""
    return (
        f"full size action chunk, GVLA over its backbone: ~{est['chunk_pct']:+.2f} % "
        f"(training step ~{est['train_pct']:+.2f} %): estimate (no GPU run), from the FLOPs of each part "
        f"({est['prompt_tokens']} prompt tokens on a {est['prefix_tokens']}-token prefix, adapters in each "
        "denoising step); measure it with bench/gpu_check.py"
    )


# --------------------------------------------------------------------------------------------------
def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--backbone", default="pi05", choices=["pi05", "pi0"])
    parser.add_argument("--repeats", type=int, default=40, help="paired rounds of training steps")
    parser.add_argument("--iters", type=int, default=1, help="training steps per timing")
    parser.add_argument("--infer_repeats", type=int, default=150, help="paired rounds of action chunks")
    parser.add_argument("--infer_iters", type=int, default=1, help="action chunks per timing")
    parser.add_argument("--train_batch", type=int, default=16)
    parser.add_argument("--chunk", type=int, default=10)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--clock", default="cpu", choices=["cpu", "wall"], help="the clock the verdict uses")
    parser.add_argument("--max_noise_pct", type=float, default=1.0, help="refuse above this noise floor")
    parser.add_argument("--malloc", default="tuned", choices=["tuned", "default"])
    parser.add_argument("--components", action="store_true", help="also time each GVLA part on its own")
    parser.add_argument("--component_rounds", type=int, default=200)
    parser.add_argument("--json", default=None, help="also write the results to this file")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    tuned = tune_malloc() if args.malloc == "tuned" else False
    load_before = os.getloadavg()

    result = {"backbone": args.backbone, "full": full_size_parameters(args.backbone)}
    policies = tiny_policies(args)
    lang = policies["gvla"].config.resolved_tokenizer_max_length
    train_batch = make_batch(args.train_batch, args.chunk, lang)
    infer_batch = make_batch(1, args.chunk, lang, seed=1)
    runners = {name: Runner(p, train_batch, infer_batch) for name, p in policies.items()}
    for _ in range(3):  # warm-up: the optimizers' state, the heap's working set
        for r in runners.values():
            r.train_step()
            r.chunk()
    tiny = {
        "params_backbone": sum(p.numel() for p in policies["backbone"].parameters()),
        "params_gvla": sum(p.numel() for p in policies["gvla"].parameters()),
        "train": summarize(paired(runners, "train", args.repeats, args.iters)),
        "infer": summarize(paired(runners, "infer", args.infer_repeats, args.infer_iters)),
    }
    load_after = os.getloadavg()
    result.update(tiny=tiny, settings=vars(args), load_average=[load_before, load_after], malloc_tuned=tuned)
    full = result["full"]
    when = datetime.datetime.now().strftime("%Y-%m-%d %H:%M")
    print(
        f"# GVLA vs {args.backbone} ({when}; same run, {args.threads} CPU threads, paired medians of "
        f"{args.repeats} / {args.infer_repeats} rounds; allocator {'tuned' if tuned else 'default'})"
    )
    print(
        "load average (1, 5, 15 min): before "
        + ", ".join(f"{v:.2f}" for v in load_before)
        + "; after "
        + ", ".join(f"{v:.2f}" for v in load_after)
        + f" on {os.cpu_count()} CPUs"
    )
    print(
        f"full size: backbone {full['backbone_params'] / 1e9:.3f} B params, GVLA adds "
        f"{full['added_params'] / 1e6:.2f} M ({full['added_pct']:.3f} %)"
    )
    noisy = []
    for kind, what, goal in (
        ("train", f"train step (batch {args.train_batch})", 3.0),
        ("infer", f"action chunk ({args.chunk} actions, batch 1)", 2.0),
    ):
        t = tiny[kind]
        for clock in ("cpu", "wall"):
            print(
                f"tiny {what}, {clock} time: backbone {t[f'{clock}_backbone_s'] * 1e3:.1f} ms, "
                f"GVLA {t[f'{clock}_gvla_s'] * 1e3:.1f} ms ({t[f'{clock}_gvla_pct']:+.2f} %, goal <= {goal:g} %; "
                f"noise floor, backbone vs its copy: {t[f'{clock}_backbone_copy_pct']:+.2f} %)"
            )
        print(
            f"  page faults per call (median): backbone {t['faults_backbone']:.0f}, "
            f"copy {t['faults_backbone_copy']:.0f}, GVLA {t['faults_gvla']:.0f}"
        )
        if abs(t[f"{args.clock}_backbone_copy_pct"]) > args.max_noise_pct:
            noisy.append(f"{kind}: {t[f'{args.clock}_backbone_copy_pct']:+.2f} %")
    # This benchmark runs on the CPU at tiny size only: the full-size figure is the FLOP model's
    # (bench/gpu_check.py measures it on a GPU).
    est = full_size_estimate(args.backbone)
    result["full_size_estimate"] = est
    print(full_size_estimate_line(est))

    if args.components:
        per_token = prompt_token_cost(args, max(args.repeats // 2, 10))
        parts = component_costs(args, policies, train_batch, args.component_rounds)
        step_ms = tiny["train"]["cpu_backbone_s"] * 1e3
        print(
            f"# where GVLA's extra tiny training-step time goes (CPU time, share of the backbone's {step_ms:.1f} ms step)"
        )
        n_prompt = sum(
            getattr(policies["gvla"].config, f"{lv}_prompt_len") for lv in ("platform", "type", "instance")
        )
        token_pct = per_token["train_per_token_pct"] * n_prompt
        print(
            f"  {n_prompt} prompt tokens in the prefix ({per_token['prefix_tokens']} tokens): "
            f"{token_pct:+.2f} % ({per_token['train_per_token_pct']:.3f} % per token, measured with "
            f"{per_token['extra_tokens']} extra tokens); action chunk {per_token['infer_per_token_pct'] * n_prompt:+.2f} %"
        )
        parts_pct = 0.0
        for name, ms in parts.items():
            pct = 100.0 * ms / step_ms
            if "processor" not in name:
                parts_pct += pct
            print(f"  {name}: {ms:.3f} ms ({pct:.2f} %)")
        print(
            f"  sum: prompt tokens {token_pct:.2f} % + gripper parts {parts_pct:.2f} % = {token_pct + parts_pct:.2f} %"
        )
        tiny_flops = flop_shares(policies["gvla"], args.chunk)
        print(
            f"  (the FLOP count predicts {tiny_flops['per_token_pct']:.3f} % per prefix token and "
            f"{tiny_flops['gripper_parts_pct']:.3f} % for the gripper parts at tiny size: at this size the parts "
            "cost their operator count, not their arithmetic)"
        )
        print(
            f"# expected at full size ({est['prompt_tokens']} prompt tokens on a {est['prefix_tokens']}-token "
            f"prefix, from the FLOPs of each part): prompt tokens {est['prompt_tokens_pct']:.2f} %, gripper parts "
            f"{est['gripper_parts_pct']:.3f} %: training step ~{est['train_pct']:.2f} %; action chunk "
            f"~{est['chunk_pct']:.2f} % (prompt tokens {est['chunk_prompt_tokens_pct']:.2f} %)"
        )
        result["components"] = {
            "per_token": per_token,
            "parts_ms": parts,
            "tiny_flop_shares": tiny_flops,
            "full_size_estimate": est,
        }

    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=2)
    if noisy:
        print(
            f"REFUSED: the noise floor ({args.clock} time) exceeds {args.max_noise_pct:g} % ({'; '.join(noisy)}): "
            "the machine is too busy for these overheads to mean anything; rerun when it is quieter "
            "(or with more rounds)",
            file=sys.stderr,
        )
        return 3
    return 0


if __name__ == "__main__":
    sys.exit(main())
