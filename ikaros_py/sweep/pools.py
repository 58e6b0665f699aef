"""The run pools: where a sweep's runs run, chosen with ``--executor local|dask``.

``local`` (default) runs each run in its own forked worker process, at most ``workers`` at
once, so a killed worker is that run's failure and stopping the sweep stops exactly the
running runs; ``dask`` submits the runs to a Dask cluster (``address``, else a
``distributed.LocalCluster`` of ``workers`` processes).  A pool has ``capacity``,
``running``, ``submit(run_id, job)``, ``wait(timeout)``, ``stop()`` and ``close()``.
(The kernel's *executor* is the tick loop; these are pools of runs.  The flag and
``run_sweep(executor=)`` keep their names.)
"""
from __future__ import annotations

import math
import os
import signal
import sys
import time

from ..errors import GraphError, did_you_mean
from .worker import run_one

POOLS = ("local", "dask")
_STOP_WAIT = 5.0            # seconds a stopped worker gets to flush its recording before SIGKILL
_SELF_STOP_WAIT = 1.0       # seconds a worker interrupted with the sweep gets to end by itself
PR_SET_PDEATHSIG = 1


def _die_with_parent(parent: int) -> None:
    """A worker must not outlive its sweep (a SIGKILLed sweep would leave it writing while a
    resumed one starts the same run): on Linux the kernel sends it SIGTERM when the parent
    dies (prctl PR_SET_PDEATHSIG), elsewhere a thread watches the parent's pid.  SIGTERM
    stops the run cleanly: its recording is flushed and marked incomplete."""
    armed = False
    if sys.platform.startswith("linux"):
        try:
            import ctypes
            libc = ctypes.CDLL(None, use_errno=True)
            armed = libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0) == 0
        except (OSError, AttributeError):
            armed = False
    if os.getppid() != parent:             # the parent died before the request took effect
        os.kill(os.getpid(), signal.SIGTERM)
    if not armed:
        import threading

        def watch():
            while os.getppid() == parent:
                time.sleep(0.5)
            os.kill(os.getpid(), signal.SIGTERM)
        threading.Thread(target=watch, name="ikaros-parent-watch", daemon=True).start()


def _child(conn, job, parent=None):
    # a forked child inherits the sweep's handlers: Ctrl-C interrupts the run, SIGTERM ends it
    # (the runtime turns it into a clean stop once the run has started)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if parent is not None:
        _die_with_parent(parent)
    result = run_one(job)
    try:
        conn.send(result)
    finally:
        conn.close()


class LocalPool:
    """Each run in its own forked worker process, at most ``workers`` at once."""

    name = "local"

    def __init__(self, workers: int):
        import multiprocessing
        methods = multiprocessing.get_all_start_methods()
        self._mp = multiprocessing.get_context("fork" if "fork" in methods else methods[0])
        self.capacity = max(1, int(workers))
        self.running: dict[str, tuple] = {}

    def submit(self, run_id: str, job: dict) -> dict:
        recv, send = self._mp.Pipe(duplex=False)
        proc = self._mp.Process(target=_child, args=(send, job, os.getpid()), name=f"ikaros-run {run_id}",
                                daemon=True)
        proc.start()
        send.close()
        self.running[run_id] = (proc, recv)
        return {"status": "running", "pid": proc.pid}

    def wait(self, timeout: float) -> list[tuple[str, dict]]:
        from multiprocessing.connection import wait
        if not self.running:
            return []
        handles = [h for proc, conn in self.running.values() for h in (conn, proc.sentinel)]
        wait(handles, timeout)
        done = []
        for run_id, (proc, conn) in list(self.running.items()):
            result = None
            try:
                if conn.poll():
                    result = conn.recv()
            except (EOFError, OSError):
                result = None
            if result is None and proc.is_alive():
                continue
            proc.join(_STOP_WAIT)
            conn.close()
            del self.running[run_id]
            if result is None:
                code = proc.exitcode
                how = f"killed by signal {-code}" if code is not None and code < 0 else f"exit code {code}"
                result = {"status": "failed", "error": f"the worker process died ({how}) before the run ended"}
            done.append((run_id, result))
        return done

    def stop(self) -> list[str]:
        """Stop every running run (SIGTERM, then SIGKILL after a grace period); returns their ids.

        Ctrl-C in a terminal reaches the workers too: they are already stopping and flushing their
        recordings, so they get a moment to end by themselves before SIGTERM could cut that short."""
        from multiprocessing.connection import wait
        stopped = list(self.running)
        deadline = time.monotonic() + _SELF_STOP_WAIT
        alive = [proc for proc, _ in self.running.values() if proc.is_alive()]
        while alive and time.monotonic() < deadline:
            wait([p.sentinel for p in alive], max(0.0, deadline - time.monotonic()))
            alive = [p for p in alive if p.is_alive()]
        for proc in alive:
            proc.terminate()
        deadline = time.monotonic() + _STOP_WAIT
        for proc, conn in self.running.values():
            proc.join(max(0.0, deadline - time.monotonic()))
            if proc.is_alive():
                proc.kill()
                proc.join()
            conn.close()
        self.running.clear()
        return stopped

    def close(self):
        self.stop()


class DaskPool:
    """Runs on a Dask cluster: ``address`` (tcp://HOST:PORT), else a LocalCluster of ``workers``."""

    name = "dask"

    def __init__(self, workers: int, address: str | None = None):
        try:
            import dask
            from distributed import Client, LocalCluster
        except ImportError:
            raise GraphError("--executor dask needs Dask: pip install 'ikaros-py[dask]' "
                             "(in a clone: pip install -e '.[dask]')", "--executor") from None
        import logging
        self.capacity = math.inf            # the scheduler queues and places the runs
        self.cluster = None
        self.futures: dict = {}
        # a worker that dies takes its run with it: report it, do not retry it elsewhere
        dask.config.set({"distributed.scheduler.allowed-failures": 0,
                         # the worker's sampling profiler walks every thread's stack each 10 ms:
                         # it doubles the time of a tick loop of small numpy calls
                         "distributed.worker.profile.enabled": False})
        try:
            if address:
                self.client = Client(address, timeout=10)
            else:
                self.cluster = LocalCluster(n_workers=max(1, int(workers)), threads_per_worker=1, processes=True,
                                            dashboard_address=":0", silence_logs=logging.ERROR)   # any free port: no clash
                self.client = Client(self.cluster)
        except (OSError, TimeoutError) as exc:
            raise GraphError(f"cannot reach the Dask scheduler: {exc}", address or "--executor") from None

    def submit(self, run_id: str, job: dict) -> dict:
        self.futures[run_id] = self.client.submit(run_one, job, key=f"ikaros-run-{run_id}-{os.getpid()}-"
                                                  f"{time.monotonic_ns()}", pure=False)
        return {"status": "queued"}      # the scheduler says when it starts; the index does not follow

    @property
    def running(self):
        return self.futures

    def wait(self, timeout: float) -> list[tuple[str, dict]]:
        from distributed import wait
        if not self.futures:
            return []
        try:
            wait(list(self.futures.values()), timeout=timeout, return_when="FIRST_COMPLETED")
        except TimeoutError:
            return []
        done = []
        for run_id, fut in list(self.futures.items()):
            if not fut.done():
                continue
            del self.futures[run_id]
            try:
                result = fut.result()
            except Exception as exc:  # KilledWorker, a lost connection: that run's failure
                result = {"status": "failed", "error": f"on the Dask cluster: {type(exc).__name__}: {exc}"}
            done.append((run_id, result))
        return done

    def stop(self) -> list[str]:
        stopped = list(self.futures)
        if self.futures:
            self.client.cancel(list(self.futures.values()), force=True)
        self.futures.clear()
        return stopped

    def close(self):
        self.stop()
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()        # ends the worker processes (and any run still in them)


def check_pool(name: str, address: str | None = None) -> None:
    """Refuse an unknown pool (`--executor`), an address without Dask, or Dask not installed, before anything runs."""
    if name not in POOLS:
        raise GraphError(f"unknown executor '{name}'{did_you_mean(name, POOLS)} (local or dask)", "--executor")
    if address and name != "dask":
        raise GraphError("--address is for --executor dask", "--address")
    if name == "dask":
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise GraphError("--executor dask needs Dask: pip install 'ikaros-py[dask]' "
                             "(in a clone: pip install -e '.[dask]')", "--executor") from None


def make_pool(name: str, workers: int, address: str | None = None):
    check_pool(name, address)
    return DaskPool(workers, address) if name == "dask" else LocalPool(workers)

