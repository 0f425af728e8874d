"""The progress callback convention of every pasoro core, and a heartbeat for long gmsh calls.

A core that runs long takes ``progress`` and calls
``progress(stage: str, done: float, total: float | None = None, info: str = "")``; the
edge renders it (``validation.edge.progress.ProgressRenderer``). No shared type is imported
across packages, so the package map holds.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable, Iterator

Progress = Callable[..., None]


def quiet(stage: str, done: float, total: float | None = None, info: str = "") -> None:
    """The callback that reports nothing (the default of every core function)."""
    del stage, done, total, info


@contextlib.contextmanager
def heartbeat(progress: Progress, stage: str, done: float, total: float | None,
              info: str, every_s: float = 1.0) -> Iterator[None]:
    """Repeat ``progress(stage, done, total, f"{info} (N s)")`` every ``every_s`` while the
    body runs: one gmsh call (meshing) can take minutes without returning, and a log should
    still show that the run is alive. gmsh releases the GIL while it works."""
    stop = threading.Event()
    start = time.monotonic()

    def beat() -> None:
        while not stop.wait(every_s):
            progress(stage, done, total, f"{info} ({time.monotonic() - start:.0f} s)")

    progress(stage, done, total, info)
    thread = threading.Thread(target=beat, name=f"heartbeat {stage}", daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join()
