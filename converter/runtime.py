"""How the process runs: one pool of threads for array work (numpy lets go of the GIL in its
loops over big arrays, so blocks of such work run on every core), and how it takes memory."""

from __future__ import annotations

import concurrent.futures
import ctypes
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


def tune_memory() -> None:
    """Set up memory for big arrays and threads; call it before any thread starts."""
    _one_malloc_arena()
    _small_pages()


M_ARENA_MAX = -8  # glibc's mallopt parameter


def _one_malloc_arena() -> None:
    """Keep glibc's malloc to one arena.

    Each thread that allocates would get an arena of its own, and memory freed in one is not
    reused by another: with the array work spread over threads, the peak grows by a sixth for
    the same work.  The big arrays come from mmap, without the arena's lock, so one costs no time.
    """
    try:
        ctypes.CDLL(None).mallopt(M_ARENA_MAX, 1)
    except (OSError, AttributeError):  # not glibc
        pass


def _small_pages() -> None:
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
