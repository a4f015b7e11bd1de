#!/usr/bin/env bash
# The project's main job, end to end on a laptop CPU, with LeRobot's own commands:
#   1. generate  expert demonstrations of two gripper types whose strategies diverge on one task
#                (FlatCan: franka_hand pinches across the can, ur10_suction_cup seals on its top line)
#                -> outputs/main/dataset (training) and outputs/main/heldout (other seeds)  (miga-generate)
#   2. validate  both datasets against the format                                    (miga-validate)
#   3. train     tiny GVLA and the gripper-agnostic baseline (gripper_tokenizer=none), same budget
#                -> outputs/main/train_gvla, outputs/main/train_baseline               (lerobot-train)
#   4. evaluate  both on the benchmark protocol's seeds, rolled up per category and gripper type
#                -> outputs/main/eval_<run>/{eval_info.json,benchmark.md,benchmark.png} (miga-benchmark,
#                   lerobot-eval's own rollouts)
#   5. analyse   PE, CAPD, probes and embedding plots on the held-out split
#                -> outputs/main/analysis_<run>/                                      (gvla-analyze)
#   6. report    outputs/main/report.md: one results table (SR per category and gripper type with 95 %
#                intervals, PE, CAPD) and the plots
# Defaults fit about 30 minutes on a 2-core CPU; override with environment variables, e.g.
#   STEPS=1500 EPISODES=40 bash scripts/main.sh
# Every step resumes or is skipped when its output is complete: re-run the same command after an
# interruption (training resumes from its last checkpoint). FRESH=1 starts over.
source "$(dirname "$0")/_venv.sh"

OUT="${OUT:-outputs/main}"
TASK="${TASK:-FlatCan}"
GRIPPERS="${GRIPPERS:-[franka_hand,ur10_suction_cup]}"
PLATFORMS="${PLATFORMS:-[franka_panda]}"
EPISODES="${EPISODES:-30}"                  # training episodes per (task, gripper, platform) cell
HELDOUT_EPISODES="${HELDOUT_EPISODES:-4}"   # held-out episodes per cell (other seeds), for PE / CAPD
IMAGE_SIZE="${IMAGE_SIZE:-64}"
STEPS="${STEPS:-800}"                       # training steps of each of the two runs
BATCH_SIZE="${BATCH_SIZE:-8}"
EVAL_EPISODES="${EVAL_EPISODES:-5}"         # per cell, on the benchmark protocol's seeds
EVAL_EPISODE_LENGTH="${EVAL_EPISODE_LENGTH:-120}"  # control steps (the experts need about 40-50)
ANALYSIS_SAMPLES="${ANALYSIS_SAMPLES:-128}"
WORKERS="${WORKERS:-2}"
REPO_ID="local/miga_main"
START=$(date +%s)

if [ "${FRESH:-0}" = 1 ]; then rm -rf "$OUT"; fi
mkdir -p "$OUT"
stamp() { printf '[%4ds] ' $(( $(date +%s) - START )); echo "$@"; }

stamp "== 1/6 generate ($TASK x $GRIPPERS x $PLATFORMS: $EPISODES training + $HELDOUT_EPISODES held-out episodes per cell)"
miga-generate --repo_id="$REPO_ID" --root="$OUT/dataset" --source=expert --tasks="[$TASK]" \
    --grippers="$GRIPPERS" --platforms="$PLATFORMS" --episodes_per_cell="$EPISODES" \
    --image_size="$IMAGE_SIZE" --num_workers="$WORKERS" --seed=0
miga-generate --repo_id="${REPO_ID}_heldout" --root="$OUT/heldout" --source=expert --tasks="[$TASK]" \
    --grippers="$GRIPPERS" --platforms="$PLATFORMS" --episodes_per_cell="$HELDOUT_EPISODES" \
    --image_size="$IMAGE_SIZE" --num_workers="$WORKERS" --seed=1 --failure_rate=0.0

stamp "== 2/6 validate"
miga-validate --repo_id="$REPO_ID" --root="$OUT/dataset"
miga-validate --repo_id="${REPO_ID}_heldout" --root="$OUT/heldout"
miga-info --repo_id="$REPO_ID" --root="$OUT/dataset"

# train RUN TOKENIZER: tiny GVLA over pi0.5 with the from-scratch schedule of lerobot_configs/gvla_tiny_cpu.json
train() {
    local run="$1" tokenizer="$2" dir="$OUT/train_$1"
    # the newest numbered checkpoint whose files are all whole decides: `checkpoints/last` may be
    # missing (a save killed between LeRobot's unlink and relink) or name a half-written folder (a
    # full disk); a folder holding only partial checkpoints stops the job (exit 1), never deleted
    local decision
    decision=$(python -m lerobot_gvla.checkpoints --output_dir="$dir" --steps="$STEPS") || exit 1
    local newest="${decision#* }"
    case "$decision" in
        done*) stamp "   $run: checkpoint of step $STEPS exists, skipped"; return ;;
        resume*)
            stamp "   $run: resuming from $(basename "$newest")"
            lerobot-train --config_path="$newest/pretrained_model/train_config.json" --resume=true --steps="$STEPS"
            return ;;
    esac
    rm -rf "$dir"  # "fresh": started but no checkpoint file saved yet, nothing to keep
    # --num_workers=0: the policy keeps decoded frames (decoded_frame_cache_mb), so after the first
    # epoch a loader process would take a core from the update for almost nothing to do
    # (bench/bench_train_throughput.py: after vs after_in_process)
    lerobot-train --policy.type=gvla --policy.backbone=pi05 --policy.backbone_size=tiny \
        --policy.gripper_tokenizer="$tokenizer" --policy.device=cpu --policy.push_to_hub=false \
        --policy.chunk_size=10 --policy.n_action_steps=10 --policy.optimizer_lr=3e-4 \
        --policy.scheduler_warmup_steps=100 --policy.scheduler_decay_steps="$STEPS" \
        --dataset.repo_id="$REPO_ID" --dataset.root="$OUT/dataset" --dataset.video_backend=pyav \
        --output_dir="$dir" --job_name="main_$run" --steps="$STEPS" --batch_size="$BATCH_SIZE" \
        --save_freq=$(( STEPS > 4 ? STEPS / 4 : STEPS )) --log_freq=25 --num_workers=0 --seed=1000 \
        --wandb.enable=false
}
stamp "== 3/6 train tiny GVLA and the gripper-agnostic baseline ($STEPS steps at batch $BATCH_SIZE each)"
train gvla gvla
train baseline none

# the trained checkpoint of RUN: its newest complete one (the `last` link may be missing)
checkpoint_of() {
    local d; d=$(python -m lerobot_gvla.checkpoints --output_dir="$OUT/train_$1" --steps="$STEPS") || exit 1
    echo "${d#* }/pretrained_model"
}

stamp "== 4/6 evaluate on the benchmark protocol ($EVAL_EPISODES episodes per cell)"
for run in gvla baseline; do
    ckpt=$(checkpoint_of "$run")
    if [ -f "$OUT/eval_$run/benchmark.json" ] && [ "$OUT/eval_$run/benchmark.json" -nt "$ckpt/model.safetensors" ]; then
        stamp "   $run: evaluated, skipped"; continue
    fi
    rm -rf "$OUT/eval_$run"
    miga-benchmark --policy.path="$ckpt" --policy.device=cpu \
        --env.task="$TASK" --env.grippers="$GRIPPERS" --env.platforms="$PLATFORMS" \
        --env.image_size="$IMAGE_SIZE" --env.episode_length="$EVAL_EPISODE_LENGTH" \
        --eval.n_episodes="$EVAL_EPISODES" --eval.batch_size=1 --output_dir="$OUT/eval_$run"
done

stamp "== 5/6 analyse (PE, CAPD, LPA, GCS, S_type, embeddings) on the held-out split"
if command -v gvla-analyze >/dev/null 2>&1; then
    for run in gvla baseline; do
        ckpt=$(checkpoint_of "$run")
        if [ -f "$OUT/analysis_$run/analysis.json" ] && [ "$OUT/analysis_$run/analysis.json" -nt "$ckpt/model.safetensors" ]; then
            stamp "   $run: analysed, skipped"; continue
        fi
        gvla-analyze --policy.path="$ckpt" --policy.device=cpu \
            --dataset.repo_id="${REPO_ID}_heldout" --dataset.root="$OUT/heldout" --dataset.video_backend=pyav \
            --max_samples="$ANALYSIS_SAMPLES" --output_dir="$OUT/analysis_$run"
    done
else
    stamp "   gvla-analyze is not installed (pip install -e .): analysis skipped, the report has no PE / CAPD"
fi

stamp "== 6/6 report"
python -m lerobot_gvla.benchmark.report --out "$OUT" --runs gvla baseline \
    --note "task $TASK, grippers $GRIPPERS on $PLATFORMS, $EPISODES training episodes per cell, ${IMAGE_SIZE}px" \
    --note "tiny GVLA (pi0.5 backbone) vs the gripper-agnostic baseline (--policy.gripper_tokenizer=none), $STEPS steps at batch $BATCH_SIZE each" \
    --note "evaluation: $EVAL_EPISODES episodes per cell on the miga-benchmark-v1 protocol seeds, at most $EVAL_EPISODE_LENGTH steps"
stamp "done: $OUT/report.md"
