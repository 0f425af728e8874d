"""Background writer: batches samples and events, commits at least every ``commit_interval_s``.

The acquisition thread only appends to a queue (no I/O, no locks held for long); this thread
owns its own SQLite connection and commits one transaction per interval. With the default
0.05 s interval a ``kill -9`` loses at most ~0.05 s of rows plus one commit's duration and
the commit thread's scheduling delay: inside the 200 ms budget at load average 5 on 2 cores
(0.1 s lost 235 ms there once; docs/rig.md).
"""

from __future__ import annotations

import os
import queue
import threading
import time

from hardware.recorder.database import (
    INSERT_EVENT_SQL,
    INSERT_SAMPLE_SQL,
    connect,
    event_params,
    sample_params,
)
from hardware.recorder.rows import EventRow, SampleRow

_STOP = object()


class SampleWriter:
    """Commit queued rows of run ``run_id`` of database ``path`` on a background thread."""

    def __init__(
        self,
        path: str | os.PathLike,
        run_id: int,
        commit_interval_s: float = 0.05,
        synchronous: str = "FULL",
    ) -> None:
        if not 0.001 <= commit_interval_s <= 0.2:
            raise ValueError(
                f"commit_interval_s = {commit_interval_s} is not allowed: 0.001 to 0.2 s"
            )
        self.path = path
        self.run_id = run_id
        self.commit_interval_s = commit_interval_s
        self.synchronous = synchronous
        self._queue: queue.SimpleQueue = queue.SimpleQueue()
        self._error: BaseException | None = None
        self._flushed = threading.Condition()
        self._flush_requests = 0
        self._flush_done = 0
        self.samples_committed = 0
        self.events_committed = 0
        self.commits = 0
        self.max_commit_s = 0.0
        self._ready = threading.Event()
        self._thread = threading.Thread(target=self._run, name=f"recorder-{run_id}", daemon=True)
        self._thread.start()
        self._ready.wait(10.0)
        self._raise_if_failed()

    # -- producer side ------------------------------------------------------------------------
    def add_sample(self, sample: SampleRow) -> None:
        self._raise_if_failed()
        self._queue.put(sample)

    def add_event(self, event: EventRow) -> None:
        self._raise_if_failed()
        self._queue.put(event)

    def flush(self, timeout_s: float = 10.0) -> None:
        """Block until everything queued so far is committed."""
        with self._flushed:
            self._flush_requests += 1
            target = self._flush_requests
        self._queue.put(("flush", target))
        with self._flushed:
            ok = self._flushed.wait_for(
                lambda: self._flush_done >= target or self._error is not None, timeout_s
            )
        self._raise_if_failed()
        if not ok:
            raise RuntimeError(f"recorder: flush did not complete within {timeout_s} s")

    def close(self) -> None:
        """Commit what is queued and stop the thread (idempotent)."""
        if self._thread.is_alive():
            self._queue.put(_STOP)
            self._thread.join(30.0)
        self._raise_if_failed()

    def _raise_if_failed(self) -> None:
        if self._error is not None:
            raise RuntimeError(f"recorder thread failed: {self._error}") from self._error

    # -- writer thread ------------------------------------------------------------------------
    def _run(self) -> None:
        try:
            conn = connect(self.path, self.synchronous)
        except BaseException as exc:  # reported to the producer
            self._error = exc
            self._ready.set()
            return
        self._ready.set()
        samples: list[SampleRow] = []
        events: list[EventRow] = []
        flush_target = 0
        deadline = time.monotonic() + self.commit_interval_s
        stopping = False
        try:
            while not stopping:
                timeout = max(0.0, deadline - time.monotonic())
                try:
                    item = self._queue.get(timeout=timeout)
                except queue.Empty:
                    item = None
                if item is _STOP:
                    stopping = True
                elif isinstance(item, SampleRow):
                    samples.append(item)
                elif isinstance(item, EventRow):
                    events.append(item)
                elif isinstance(item, tuple):
                    flush_target = max(flush_target, item[1])
                if stopping or flush_target > self._flush_done or time.monotonic() >= deadline:
                    self._commit(conn, samples, events)
                    samples, events = [], []
                    deadline = time.monotonic() + self.commit_interval_s
                    if flush_target > self._flush_done:
                        with self._flushed:
                            self._flush_done = flush_target
                            self._flushed.notify_all()
        except BaseException as exc:
            self._error = exc
            with self._flushed:
                self._flushed.notify_all()
        finally:
            conn.close()

    def _commit(self, conn, samples: list[SampleRow], events: list[EventRow]) -> None:
        t0 = time.perf_counter()
        conn.execute("BEGIN")
        try:
            if samples:
                conn.executemany(INSERT_SAMPLE_SQL, sample_params(self.run_id, samples))
            if events:
                conn.executemany(INSERT_EVENT_SQL, event_params(self.run_id, events))
            conn.execute(
                "UPDATE runs SET heartbeat_time=? WHERE id=?", (time.time(), self.run_id)
            )
            conn.execute("COMMIT")
        except BaseException:
            conn.execute("ROLLBACK")
            raise
        self.samples_committed += len(samples)
        self.events_committed += len(events)
        self.commits += 1
        self.max_commit_s = max(self.max_commit_s, time.perf_counter() - t0)
