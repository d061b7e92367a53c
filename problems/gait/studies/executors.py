"""Where the cases of a study run: in this process, in local processes, or on a Dask cluster,
behind one ``submit(fn, *args) -> Future`` interface.

Ctrl-C: local workers ignore SIGINT (a terminal sends it to all of them); the study process's
KeyboardInterrupt ends them at once when it leaves the executor, so an interrupted case is never
recorded (its temporary directory is removed by the next run)."""
from __future__ import annotations

import ctypes
import logging
import os
import signal
import sys
import threading
import time
from concurrent.futures import Future, ProcessPoolExecutor

from problems.gait.studies.progress import set_sink

PR_SET_PDEATHSIG = 1          # <linux/prctl.h>
PARENT_POLL_S = 1.0


def exit_with_parent(parent: int) -> None:
    """Worker initializer: end this process when the study's process (`parent`) dies, however
    it dies (SIGKILL included) — on Linux by the kernel's parent-death signal (SIGKILL, which
    also ends a worker busy in Ipopt), elsewhere by a thread that watches the parent pid."""
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent:             # the parent died before the signal was armed
        os._exit(1)

    def watch():
        while os.getppid() == parent:
            time.sleep(PARENT_POLL_S)
        os._exit(1)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


def _start_worker(parent: int, events) -> None:
    """Initializer of a local worker: ends with `parent`, leaves Ctrl-C to it, sends its progress
    events to the `events` queue (None: none)."""
    exit_with_parent(parent)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    set_sink(events.put if events is not None else None)


class _LocalProcesses(ProcessPoolExecutor):
    """Local worker processes; left on an exception (Ctrl-C), the running workers are ended
    instead of awaited (their solves can take minutes)."""

    def __exit__(self, exc_type, exc, tb):
        if exc_type is not None:
            for process in list((self._processes or {}).values()):   # no public API before 3.14
                process.terminate()
            self.shutdown(wait=True, cancel_futures=True)
            return False
        return super().__exit__(exc_type, exc, tb)


class _SerialExecutor:
    """The executor interface, running each task at submission (workers=1, no pickling)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def submit(self, fn, *args):
        future = Future()
        future.set_result(fn(*args))
        return future


class _DaskExecutor:
    """concurrent.futures-style wrapper of a dask.distributed Client."""

    def __init__(self, workers: int, address: str | None):
        from distributed import Client, LocalCluster
        self.cluster = None if address else LocalCluster(n_workers=workers, threads_per_worker=1,
                                                         processes=True, dashboard_address=None)
        self.client = Client(address or self.cluster)
        self.executor = self.client.get_executor(pure=False)

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is not None:      # Ctrl-C: Dask's logs of the cancelled tasks are noise
            logging.getLogger("distributed").setLevel(logging.CRITICAL)
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()
        return False

    def submit(self, fn, *args):
        return self.executor.submit(fn, *args)


def executor(workers: int, scheduler: str | None, events=None):
    """Serial (1 worker), local processes, or Dask (``scheduler`` "dask" or an address).
    events: a multiprocessing queue for the local workers' progress events (Dask: none)."""
    if scheduler:
        return _DaskExecutor(workers, None if scheduler == "dask" else scheduler)
    if workers > 1:
        return _LocalProcesses(max_workers=workers, initializer=_start_worker,
                               initargs=(os.getpid(), events))
    return _SerialExecutor()
