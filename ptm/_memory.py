"""Memory a job will need, judged from its sizes before it allocates: a job this machine cannot hold is
refused with the estimate and what is available, instead of ending in numpy's MemoryError (or the
kernel's OOM killer) after minutes."""

from __future__ import annotations

import os

from ._errors import PtmError

__all__ = ["available_memory", "require_memory"]


def available_memory() -> int | None:
    """Bytes the machine can give now: Linux's MemAvailable, else physical memory, else None."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (OSError, ValueError, AttributeError):
        return None


def _gib(n: float) -> str:
    return f"{n / 2**30:.1f} GiB" if n >= 2**30 else f"{n / 2**20:.0f} MiB"


def require_memory(nbytes: int, what: str, field: str | None = None) -> None:
    """Refuse ``what`` (e.g. "a 8192x8192 capture of 1000 images") when it needs more than is available."""
    avail = available_memory()
    if avail is not None and nbytes > avail:
        raise PtmError(f"{what} needs about {_gib(nbytes)} of memory and {_gib(avail)} is available; make it "
                       "smaller", field=field)
