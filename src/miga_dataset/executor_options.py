"""The ``miga-generate`` executor options: where and how the shard tasks run, and the checks that
refuse an unusable combination before any work.

This module imports neither datatrove nor Ray (``ExecutorOptions.prepare`` imports Ray when it
connects), so a command line can declare these flags (``miga-generate``'s config inherits them)
without paying for the executors at ``--help`` time. :mod:`miga_dataset.executors` runs them.
"""

from __future__ import annotations

import math
import os
import re
import shutil
from dataclasses import dataclass, field, fields

from miga_dataset.schema import MigaFormatError

EXECUTORS = ("local", "slurm", "ray")
START_METHODS = ("spawn", "forkserver", "fork")
#: sbatch directives the executor writes itself from its own options
MANAGED_SBATCH = {
    "array": "--num_shards",
    "partition": "--partition",
    "cpus-per-task": "--cpus_per_task",
    "time": "--time",
    "mem": "--mem",
    "mem-per-cpu": "--mem",
    "job-name": "--job_name",
    "output": "the executor's slurm_logs folder",
    "error": "the executor's slurm_logs folder",
    "qos": "--qos",
}
_SLURM_TIME = re.compile(r"^(\d+-)?\d+(:\d{1,2}){0,2}$")
_MEM = re.compile(r"^(\d+(?:\.\d+)?)\s*([KMGT]?)B?$", re.IGNORECASE)
_MEM_GB = {"K": 1 / 1024**2, "M": 1 / 1024, "": 1 / 1024, "G": 1.0, "T": 1024.0}


@dataclass
class ExecutorOptions:
    """Where and how the shard tasks run (the ``miga-generate`` executor flags)."""

    # where the shard tasks run: local (worker processes), slurm (a job array), ray (a Ray cluster)
    executor: str = "local"
    # local: worker processes (None, 0 or 1: one shard after the other in this process);
    # slurm / ray: most shard tasks running at once (None or 0: no limit)
    num_workers: int | None = None
    # local: how worker processes start (spawn: a fresh interpreter, safe with MuJoCo's EGL)
    mp_start_method: str = "spawn"
    # slurm: partition, time limit per task (sbatch syntax: 12:00:00, 2-00:00:00), memory per task
    # (8G, 16000M; default 2G per CPU), quality of service, job name of the shard array (the merge
    # job adds -merge), environment set-up command of each job (default: activate this venv), more
    # sbatch directives ('{account: me}')
    partition: str | None = None
    time: str | None = None
    mem: str | None = None
    qos: str | None = None
    job_name: str = "miga-generate"
    env_command: str | None = None
    sbatch_args: dict[str, str] = field(default_factory=dict)
    # slurm / ray: CPUs reserved per shard task
    cpus_per_task: int = 1
    # ray: cluster address (default: RAY_ADDRESS, else a new local instance) and memory reserved
    # per CPU of a task, in GB
    ray_address: str | None = None
    mem_per_cpu_gb: float = 2.0

    @classmethod
    def of(cls, config: object) -> ExecutorOptions:
        """The executor options of ``config``, any object with these fields (a command's config
        that inherits them, e.g. ``miga-generate``'s), as a plain :class:`ExecutorOptions`."""
        return cls(**{f.name: getattr(config, f.name) for f in fields(cls)})

    # --- checks, before any work ------------------------------------------------------------------
    def check(self, shard_index: int | None = None) -> None:
        """Refuse unusable options with one clear line (:class:`MigaFormatError`)."""
        if self.executor not in EXECUTORS:
            raise MigaFormatError(f"unknown --executor {self.executor!r}; valid: {', '.join(EXECUTORS)}")
        if self.num_workers is not None and self.num_workers < 0:
            raise MigaFormatError(
                f"--num_workers must be 0 (no limit) or positive, got {self.num_workers}"
                if self.executor != "local"
                else f"--num_workers must be 0 or positive (0, 1: in this process), got {self.num_workers}"
            )
        if self.cpus_per_task < 1:
            raise MigaFormatError(f"--cpus_per_task must be at least 1, got {self.cpus_per_task}")
        slurm_only = {
            "--partition": self.partition,
            "--time": self.time,
            "--mem": self.mem,
            "--qos": self.qos,
            "--env_command": self.env_command,
            "--sbatch_args": self.sbatch_args or None,
        }
        if self.executor != "slurm":
            for flag, value in slurm_only.items():
                if value is not None:
                    raise MigaFormatError(
                        f"{flag} applies to --executor=slurm only (got --executor={self.executor})"
                    )
        if self.executor != "ray" and self.ray_address is not None:
            raise MigaFormatError(
                f"--ray_address applies to --executor=ray only (got --executor={self.executor})"
            )
        if self.executor != "local" and shard_index is not None:
            raise MigaFormatError(
                f"--shard_index runs one shard by hand (--executor=local); --executor={self.executor} runs "
                f"every shard itself: drop --shard_index"
            )
        if self.executor == "local":
            if self.mp_start_method not in START_METHODS:
                raise MigaFormatError(
                    f"unknown --mp_start_method {self.mp_start_method!r}; valid: {', '.join(START_METHODS)}"
                )
        elif self.executor == "slurm":
            self._check_slurm()
        else:
            self._check_ray()

    def _check_slurm(self) -> None:
        if not self.job_name or not self.job_name.strip():
            raise MigaFormatError("--job_name must not be empty (the name of the Slurm job array)")
        if not self.partition:
            raise MigaFormatError("--executor=slurm needs --partition (the Slurm partition to submit to)")
        if not self.time:
            raise MigaFormatError(
                "--executor=slurm needs --time, each task's time limit (e.g. --time=12:00:00)"
            )
        if not _SLURM_TIME.match(self.time):
            raise MigaFormatError(
                f"--time {self.time!r} is not a Slurm time limit; valid: MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM:SS"
            )
        self.mem_per_cpu()  # parses --mem
        for key in self.sbatch_args:
            name = key.lstrip("-")
            if name in MANAGED_SBATCH:
                raise MigaFormatError(
                    f"--sbatch_args sets {name!r}, which the executor writes itself: use {MANAGED_SBATCH[name]}"
                )
        if "SLURM_ARRAY_TASK_ID" in os.environ:  # datatrove would run that task here instead of submitting
            raise MigaFormatError(
                "--executor=slurm must submit from a login node, not from inside a Slurm array task "
                f"(SLURM_ARRAY_TASK_ID={os.environ['SLURM_ARRAY_TASK_ID']} is set)"
            )
        if shutil.which("sbatch") is None:
            raise MigaFormatError(
                "--executor=slurm needs the sbatch command on PATH: run miga-generate on a Slurm login node"
            )

    def _check_ray(self) -> None:
        try:
            import ray  # noqa: F401
        except ImportError:
            raise MigaFormatError(
                "--executor=ray needs Ray, which is not installed: pip install 'lerobot_policy_gvla[ray]'"
            ) from None
        if not (isinstance(self.mem_per_cpu_gb, int | float) and math.isfinite(self.mem_per_cpu_gb)):
            raise MigaFormatError(
                f"--mem_per_cpu_gb must be a positive number of GB, got {self.mem_per_cpu_gb}"
            )
        if self.mem_per_cpu_gb <= 0:
            raise MigaFormatError(f"--mem_per_cpu_gb must be positive, got {self.mem_per_cpu_gb}")

    def mem_per_cpu(self) -> int:
        """``--mem`` (per task) as whole GB per CPU, as datatrove's Slurm executor writes it."""
        if self.mem is None:
            return 2
        m = _MEM.match(str(self.mem).strip())
        if not m:
            raise MigaFormatError(f"--mem {self.mem!r} is not a memory size; valid: e.g. 8G, 16000M, 1T")
        gb = float(m.group(1)) * _MEM_GB[m.group(2).upper()]
        if gb <= 0:
            raise MigaFormatError(f"--mem must be positive, got {self.mem!r}")
        return max(1, math.ceil(gb / self.cpus_per_task))

    def max_tasks(self) -> int:
        """Concurrent tasks for slurm / ray (datatrove's ``workers``; -1: no limit)."""
        return self.num_workers if self.num_workers and self.num_workers > 0 else -1

    def prepare(self) -> None:
        """Connect to the cluster where one is needed (ray), before any work is written."""
        if self.executor != "ray":
            return
        import ray

        if ray.is_initialized():
            return
        try:
            ray.init(address=self.ray_address, log_to_driver=False, include_dashboard=False)
        except (ConnectionError, RuntimeError, ValueError) as err:
            where = self.ray_address or os.environ.get("RAY_ADDRESS") or "a new local instance"
            raise MigaFormatError(f"--ray_address: cannot start or reach Ray at {where} ({err})") from None


# --- pipeline steps ---------------------------------------------------------------------------------
#: errno values of a full disk or quota: nothing more can be written, the log files included
