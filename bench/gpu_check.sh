#!/usr/bin/env bash
# The GPU check on a GPU machine: shows the GPU, runs bench/gpu_check.py (full-size pi0.5 and pi0,
# GVLA vs its backbone, an 8-minute budget of its own) under a hard stop a little after that budget,
# and keeps its printout and JSON.
#
#   bash bench/gpu_check.sh                        # -> outputs/gpu_check/gpu_check.{json,txt}
#   bash bench/gpu_check.sh --backbones=[pi05]     # any option of bench/gpu_check.py
#   GPU_CHECK_OUT=/some/folder bash bench/gpu_check.sh
#
# Uses the project's .venv when there is one, else the python on PATH (with src/ on PYTHONPATH):
# a machine without network can run it from an environment prepared beforehand.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
if [ -x "$ROOT/.venv/bin/python" ]; then
    PY="$ROOT/.venv/bin/python"
else
    PY="${PYTHON:-python3}"
    export PYTHONPATH="$ROOT/src${PYTHONPATH:+:$PYTHONPATH}"
fi
export HF_HUB_OFFLINE="${HF_HUB_OFFLINE:-1}"
if ! "$PY" -c "import torch, lerobot, lerobot_gvla" 2>/dev/null; then
    echo "gpu_check.sh: error: $PY cannot import torch, lerobot and lerobot_gvla; set up the venv first (source scripts/_venv.sh)" >&2
    exit 2
fi
OUT="${GPU_CHECK_OUT:-$ROOT/outputs/gpu_check}"
mkdir -p "$OUT"
if command -v nvidia-smi >/dev/null 2>&1; then
    nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader || true
fi
# gpu_check.py plans its phases to end within --budget_s (480 s); the hard stop only catches a hang.
timeout -k 15 "${GPU_CHECK_TIMEOUT:-570}" "$PY" bench/gpu_check.py --json "$OUT/gpu_check.json" "$@" 2>&1 \
    | tee "$OUT/gpu_check.txt"
