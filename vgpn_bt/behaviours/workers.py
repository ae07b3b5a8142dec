"""Long work off the tick: a leaf starts a job in ``initialise``, polls it in ``update`` and
cancels it in ``terminate(INVALID)``, so a tick never blocks.

Jobs receive a ``threading.Event`` that is set on cancellation; services that wait on the world
(a wake word, a camera frame) check it. The runtime uses a :class:`ThreadPoolExecutor`; the
tick-by-tick harness uses :class:`ManualExecutor`, which runs jobs only when told to, so a test
decides exactly on which tick a job completes.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future
from typing import Any

import py_trees

from vgpn_bt.behaviours.ports import Leaf

# Standard logging (stderr), never py_trees' console logger, which prints to stdout.
logger = logging.getLogger(__name__)


class WouldBlock(Exception):  # noqa: N818 - a signal, not an error
    """Raised by a scripted fake when the external event it stands for has not happened yet.

    :class:`ManualExecutor` keeps such a job pending and runs it again on the next round.
    Real services never raise it: they block (cancellably) instead.
    """


class ManualExecutor:
    """A deterministic executor: ``submit`` queues, ``run_pending`` runs the queue in this thread.

    A job that raises :class:`WouldBlock` stays queued; any other exception resolves its future
    with that exception. Cancelled futures are dropped.
    """

    def __init__(self) -> None:
        self._jobs: list[tuple[Future, Callable[..., Any], tuple]] = []

    def submit(self, fn: Callable[..., Any], *args: Any) -> Future:
        future: Future = Future()
        self._jobs.append((future, fn, args))
        return future

    @property
    def pending(self) -> int:
        """How many jobs are queued and not cancelled."""
        return sum(1 for future, _, _ in self._jobs if not future.cancelled())

    def run_pending(self) -> int:
        """Run every queued job once.

        A job's future stays pending (so still cancellable) until the job completes.

        Returns:
            How many jobs completed (successfully or with an exception).
        """
        jobs, self._jobs = self._jobs, []
        completed = 0
        for future, fn, args in jobs:
            if future.cancelled():
                continue
            try:
                result = fn(*args)
            except WouldBlock:
                self._jobs.append((future, fn, args))
                continue
            except BaseException as error:  # noqa: BLE001 - handed to the leaf
                outcome: tuple[str, Any] = ("error", error)
            else:
                outcome = ("result", result)
            if not future.set_running_or_notify_cancel():
                continue
            if outcome[0] == "error":
                future.set_exception(outcome[1])
            else:
                future.set_result(outcome[1])
            completed += 1
        return completed

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        for future, _, _ in self._jobs:
            future.cancel()
        self._jobs = []


class WorkerLeaf(Leaf):
    """A leaf whose work runs in an executor job.

    Subclasses implement :meth:`start` (read inputs on the tick thread, return the job callable
    taking the cancel event) and :meth:`finish` (turn the result into outputs and a status);
    :meth:`failed` maps an exception to a status (default: FAILURE with the message).

    Args:
        name: the node name.
        executor: anything with ``submit(fn, *args) -> Future``.
        remap: port remapping.
    """

    def __init__(self, name: str, *, executor: Any, remap: dict[str, str] | None = None) -> None:
        super().__init__(name=name, remap=remap)
        self.executor = executor
        self._future: Future | None = None
        self._cancel = threading.Event()
        self._started_at = 0.0
        self.elapsed_s = 0.0

    def start(self) -> Callable[[threading.Event], Any]:
        raise NotImplementedError

    def finish(self, result: Any) -> py_trees.common.Status:
        raise NotImplementedError

    def failed(self, error: BaseException) -> py_trees.common.Status:
        self.feedback_message = f"{type(error).__name__}: {error}"
        logger.warning("%s: %s", self.name, self.feedback_message)
        return py_trees.common.Status.FAILURE

    def on_cancel(self) -> None:
        """Called when the leaf is pre-empted while its job runs (e.g. cancel a goal)."""

    def initialise(self) -> None:
        self._cancel = threading.Event()
        job = self.start()
        self._started_at = time.monotonic()
        self._future = self.executor.submit(self._timed(job), self._cancel)
        self.feedback_message = "started"

    def _timed(self, job: Callable[[threading.Event], Any]) -> Callable[[threading.Event], Any]:
        def run(cancel: threading.Event) -> Any:
            began = time.perf_counter()
            try:
                return job(cancel)
            finally:
                self.elapsed_s = time.perf_counter() - began

        return run

    def update(self) -> py_trees.common.Status:
        future = self._future
        if future is None:
            return py_trees.common.Status.FAILURE
        if not future.done():
            self.feedback_message = "working"
            return py_trees.common.Status.RUNNING
        self._future = None
        error = future.exception()
        if error is not None:
            return self.failed(error)
        return self.finish(future.result())

    def terminate(self, new_status: py_trees.common.Status) -> None:
        if new_status == py_trees.common.Status.INVALID and self._future is not None:
            self._cancel.set()
            self._future.cancel()
            self._future = None
            self.on_cancel()
            self.feedback_message = "cancelled"
