"""What every benchmark prints about the machine it ran on, and how it finds the project's commands."""

from __future__ import annotations

import os
import platform
import shutil
import sys
from pathlib import Path

#: the folder of this interpreter's console scripts (the venv's bin/)
BIN = Path(sys.executable).parent


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``), else what the platform module says."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def machine_line() -> str:
    """``<CPU model>, <n> CPUs, load average a, b, c``: the line a timed figure names its machine by."""
    load = ", ".join(f"{v:.2f}" for v in os.getloadavg())
    return f"{cpu_model()}, {os.cpu_count()} CPUs, load average {load}"


def console_tool(name: str) -> str:
    """The path of console script ``name`` in this interpreter's venv (else ``name`` on PATH)."""
    return shutil.which(name, path=str(BIN)) or name
