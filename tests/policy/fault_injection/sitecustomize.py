"""Faults injected into a real ``lerobot-train`` process (on PYTHONPATH only in the tests that ask).

* ``GVLA_FAULT_KILL_AT_RELINK=<step>``: at that step's checkpoint, LeRobot's ``update_last_checkpoint``
  unlinks ``checkpoints/last`` and the process is then killed (SIGKILL) before it relinks: the window
  in LeRobot's save that a kill, a pre-empted node or an out-of-memory killer can hit.
* ``GVLA_FAULT_NO_SPACE_AT_WRITE=<n>``: the n-th safetensors file written writes half of its bytes and
  raises what safetensors raises on a full disk (measured on a full tmpfs:
  ``Error while serializing: I/O error: No space left on device (os error 28)``).
"""

import os

if os.environ.get("GVLA_FAULT_KILL_AT_RELINK"):
    import signal
    from pathlib import Path

    from lerobot.common import train_utils

    _kill_step = int(os.environ["GVLA_FAULT_KILL_AT_RELINK"])
    _relink = train_utils.update_last_checkpoint

    def update_last_checkpoint(checkpoint_dir: Path):
        if int(Path(checkpoint_dir).name) == _kill_step:
            link = Path(checkpoint_dir).parent / "last"
            if link.is_symlink():
                link.unlink()
            os.kill(os.getpid(), signal.SIGKILL)
        return _relink(checkpoint_dir)

    train_utils.update_last_checkpoint = update_last_checkpoint

if os.environ.get("GVLA_FAULT_NO_SPACE_AT_WRITE"):
    import safetensors.torch
    from safetensors import SafetensorError

    _fail_at = int(os.environ["GVLA_FAULT_NO_SPACE_AT_WRITE"])
    _save_file = safetensors.torch.save_file
    _writes = [0]

    def save_file(tensors, filename, metadata=None):
        _writes[0] += 1
        if _writes[0] == _fail_at:
            _save_file(tensors, filename, metadata)
            with open(filename, "r+b") as f:  # what a full disk leaves: the start of the file
                f.truncate(os.path.getsize(filename) // 2)
            raise SafetensorError("Error while serializing: I/O error: No space left on device (os error 28)")
        return _save_file(tensors, filename, metadata)

    safetensors.torch.save_file = save_file
