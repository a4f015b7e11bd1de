#!/usr/bin/env bash
# The pre-fix adaptation (code of 54b3d0f^: the new instance's prompt from the mean of every same-type
# vocabulary row, the normaliser rebuilt from the adaptation demos) from one of Table 4's base
# checkpoints, then evaluated with today's miga-benchmark on the same protocol episodes.
# The 0-step reference uses lr 1e-12: the old code cannot take lr 0 (LeRobot's cosine schedule divides by
# the peak lr); one Adam step moves a weight by about the lr, below float32 resolution at these scales.
# usage: run.sh <label> <base train dir>
set -euo pipefail
label=$1; base=$2
cd /work/main && source .venv/bin/activate
S=/work/main/outputs/experiments/mini/store
out=/work/main/outputs/experiments/old_adapt/$label
mkdir -p "$out"
# the base checkpoint, less the three config fields the old code does not know (their defaults)
rm -rf "$out/base" && cp -r "$base/checkpoints/last/pretrained_model" "$out/base"
python - "$out/base/config.json" <<'PY'
import json, sys
p = sys.argv[1]; c = json.load(open(p))
for k in ("decoded_frame_cache_mb", "renormalize", "trained_hide_gripper"):
    c.pop(k, None)
if c.get("use_gripper_head") is None:  # today's "auto" (on for gvla); the old field was a plain bool
    c["use_gripper_head"] = c["gripper_tokenizer"] == "gvla"
json.dump(c, open(p, "w"), indent=4)
PY
common=(--policy.type=gvla --policy.init_from=$out/base --policy.device=cpu --policy.push_to_hub=false
  --policy.adapt_instances=[robotiq_2f85] --policy.train_mode=gripper
  --dataset.repo_id=local/miga_exp --dataset.root=$S/generate/081e821e4827 --dataset.video_backend=pyav
  --batch_size=8 --log_freq=25 --num_workers=1 --seed=0 --wandb.enable=false --job_name=experiment)
for kind in adapt zero; do
  if [ $kind = adapt ]; then extra=(--policy.optimizer_lr=0.0001 --policy.scheduler_warmup_steps=50 --policy.scheduler_decay_steps=200 --steps=200 --save_freq=50)
  else extra=(--policy.optimizer_lr=1e-12 --policy.scheduler_warmup_steps=1 --policy.scheduler_decay_steps=1 --steps=1 --save_freq=1); fi
  if [ ! -f "$out/$kind/checkpoints/last/pretrained_model/config.json" ]; then
    rm -rf "$out/$kind"
    /usr/bin/time -f "%e s" env PYTHONPATH=/tmp/before/src lerobot-train "${common[@]}" "${extra[@]}" --output_dir=$out/$kind > "$out/$kind.log" 2>&1
  fi
  if [ ! -f "$out/eval_$kind/eval_info.json" ]; then
    /usr/bin/time -f "%e s" miga-benchmark --policy.path=$out/$kind/checkpoints/last/pretrained_model --policy.device=cpu \
      --env.task=FlatCan --env.grippers=[robotiq_2f85] --env.platforms=[franka_panda] --env.image_size=64 \
      --eval.n_episodes=20 --eval.batch_size=1 --seed=1000 --env.episode_length=120 --output_dir=$out/eval_$kind > "$out/eval_$kind.log" 2>&1
  fi
done
echo "$label done"
