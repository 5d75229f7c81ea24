"""How the process runs: one pool of threads for array work (numpy lets go of the GIL in its
loops over big arrays, so blocks of such work run on every core), and memory pages."""

from __future__ import annotations

import concurrent.futures
import functools
import os
from typing import Callable, Iterable, TypeVar

T = TypeVar("T")
R = TypeVar("R")


def workers() -> int:
    """Threads for array work: $POSER2HANIM_THREADS, or one per core."""
    try:
        return max(1, int(os.environ.get("POSER2HANIM_THREADS", "0")) or os.cpu_count() or 1)
    except ValueError:
        return os.cpu_count() or 1


@functools.lru_cache(maxsize=1)
def pool() -> concurrent.futures.ThreadPoolExecutor:
    return concurrent.futures.ThreadPoolExecutor(max_workers=workers(), thread_name_prefix="poser2hanim")


def blockwise(work: Callable[[T], R], items: Iterable[T], parallel: bool = True) -> list[R]:
    """work applied to each item, in order; in the pool when parallel and there are threads to spare."""
    if parallel and workers() > 1:
        return list(pool().map(work, items))
    return [work(item) for item in items]


def small_pages() -> None:
    """Ask numpy not to request transparent huge pages for big arrays.

    Where the kernel compacts memory on the spot to serve them (defrag 'madvise' or 'always'),
    a fresh array of tens of megabytes costs far more to fault in than it saves; a conversion
    makes many such arrays, once each.
    """
    try:
        with open("/sys/kernel/mm/transparent_hugepage/defrag") as f:
            stalls = any(f"[{mode}]" in f.read() for mode in ("madvise", "always"))
    except OSError:
        return
    if stalls:
        from numpy._core import multiarray

        multiarray._set_madvise_hugepage(False)
