"""The machine a benchmark ran on, for the header of its report (shared by the benchmarks)."""

from __future__ import annotations

import os
import platform
from typing import Any


def machine(**versions: str) -> dict[str, Any]:
    """Platform, CPU count, Python, the given library versions and the load average."""
    info: dict[str, Any] = {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": platform.processor() or platform.machine(),
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        **versions,
    }
    if hasattr(os, "getloadavg"):
        info["load_average"] = [round(x, 2) for x in os.getloadavg()]
    return info
