"""How the process runs: one pool of threads for array work (blockwise), and how it takes memory
(tune_memory); bench/RUNTIME.md says why."""

from __future__ import annotations

import concurrent.futures
import ctypes
import functools
import os
import sys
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


def tune_memory() -> None:
    """Set up memory for big arrays and threads; call it before any thread starts."""
    _one_malloc_arena()
    _small_pages()


M_ARENA_MAX = -8  # glibc's mallopt parameter
NUMPY_HUGEPAGE_VAR = "NUMPY_MADVISE_HUGEPAGE"  # read by numpy as it is imported: 0 asks for no huge pages


def _one_malloc_arena() -> None:
    """Keep glibc's malloc to one arena for all threads; nothing where malloc is not glibc's."""
    try:
        ctypes.CDLL(None).mallopt(M_ARENA_MAX, 1)
    except (OSError, AttributeError):  # not glibc
        pass


def _small_pages() -> None:
    """Ask numpy not to request transparent huge pages for big arrays where the kernel compacts
    memory on the spot to serve them (defrag 'madvise' or 'always'); numpy not yet imported is told
    by the variable it reads as it loads, so that commands that need no numpy (--help) never load it."""
    try:
        with open("/sys/kernel/mm/transparent_hugepage/defrag") as f:
            stalls = any(f"[{mode}]" in f.read() for mode in ("madvise", "always"))
    except OSError:
        return
    if not stalls:
        return
    if "numpy" not in sys.modules:
        os.environ[NUMPY_HUGEPAGE_VAR] = "0"
        return
    from numpy._core import multiarray

    multiarray._set_madvise_hugepage(False)
