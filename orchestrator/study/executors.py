"""Running chains: one chain in order with resume, and the executors that run chains in parallel.

Executors: ``"local"`` (default): a process pool of ``workers`` processes (2 by default);
``"serial"``: in this process (debugging); ``"dask"``: a ``dask.distributed.Client`` on the
``scheduler`` address; or any object with ``submit(fn, *args)`` returning futures with ``result()``
(a ``concurrent.futures.Executor`` or a ``distributed.Client``). The output folder must be visible to
every worker (a shared file system on a cluster).

On (re)start a chain skips the points whose file exists, takes the continuation state from the
last finished point and computes the rest: an interrupted sweep loses nothing and recomputes
nothing, and because every point function is deterministic the resumed result equals the
uninterrupted one. A stored point that cannot be read whole is moved aside (``.npz.corrupt``) and
computed again from the state of the point before it.

Worker lifetime (``"local"``): each pool worker asks the kernel to kill it when its parent dies
(``prctl(PR_SET_PDEATHSIG, SIGKILL)`` on Linux, and a thread that watches ``getppid()`` anywhere),
and ignores SIGINT/SIGHUP, which the terminal sends to the whole process group: the parent decides.
The parent knows its workers by what they report, not by the pool's private table: each worker's
initializer (:func:`start_worker`) sends its pid on a queue, and on interruption the parent kills the
live children of its own (``multiprocessing.active_children()``) whose pids were reported
(:class:`WorkerPids`). On SIGINT, SIGTERM or SIGHUP the parent stops polling, kills its workers and raises
:class:`~gearcosim.run.signals.RunInterrupted`; the points stored so far are kept and a resumed
sweep computes the rest (a point being computed at that moment is computed again).
"""

from __future__ import annotations

import ctypes
import json
import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from gearcosim.run.signals import RunInterrupted, interruptible
from gearcosim.study.points import resolve_point
from gearcosim.study.spec import SweepError, SweepSpec
from gearcosim.study.storage import (
    CorruptPoint,
    point_path,
    quarantine,
    read_point,
    stored_points,
    write_point,
)

__all__ = ["PROGRESS_POLL_S", "WorkerPids", "execute", "make_executor", "run_chain", "start_worker"]


def run_chain(spec: SweepSpec, c: int, direction: str, out_dir: str) -> dict[str, Any]:
    """Run (or resume) one chain; returns counts and timings. Module-level so workers can import it."""
    out = Path(out_dir)
    chain = spec.chain_name(c, direction)
    case = spec.cases[c]
    point = resolve_point(spec.point)
    for stale in (out / "points" / chain).glob("*.tmp*"):
        stale.unlink(missing_ok=True)
    log = out / "chains" / f"{chain}.jsonl"
    log.parent.mkdir(parents=True, exist_ok=True)
    state: np.ndarray | None = None
    computed = skipped = 0
    moved: list[str] = []
    t0 = time.perf_counter()
    for i, value in spec.chain_values(direction):
        path = point_path(out, chain, i)
        if path.exists():
            try:
                stored = read_point(path)
            except CorruptPoint as exc:  # moved aside and computed again from the previous state
                aside = quarantine(path)
                moved.append(str(aside))
                print(f"warning: {exc}; moved to {aside.name}, computing the point again", file=sys.stderr)
            else:
                state = np.asarray(stored["y_final"], float).copy()
                state = state if state.size else None  # after a failed point: restart from equilibrium
                skipped += 1
                continue
        tp = time.perf_counter()
        try:
            res = point(spec, case, value, state)
        except (SweepError, ImportError):
            raise  # a configuration problem: every point would fail the same way
        except Exception as exc:  # a physical failure (contact, divergence): stored, never silent
            res = _failed_point(exc)
        meta = {
            "case": c,
            "case_label": SweepSpec.case_label(case),
            "direction": direction,
            "index": i,
            "value": value,
            "seconds_point": time.perf_counter() - tp,
            "pid": os.getpid(),
        }
        write_point(path, res, meta)
        state = np.asarray(res["y_final"], float)
        state = state if state.size else None
        computed += 1
        with open(log, "a") as fh:
            fh.write(json.dumps({**meta, "label": res["scalars"].get("label")}) + "\n")
    return {
        "chain": chain,
        "computed": computed,
        "skipped": skipped,
        "moved_aside": moved,
        "seconds": time.perf_counter() - t0,
    }


def _failed_point(exc: BaseException) -> dict[str, Any]:
    """Record of a point whose simulation raised: label ``failed``, the message, no continuation state.

    The chain goes on from the static equilibrium at the next value (a contact or a divergence at one
    speed must not end the sweep); the report lists failed points.
    """
    return {
        "y_final": np.zeros(0),
        "scalars": {
            "label": "failed",
            "family": "failed",
            "period": None,
            "lam_T": None,
            "lam_err_T": None,
            "K": None,
            "reason": f"{type(exc).__name__}: {exc}",
            "ptp": None,
            "settled": False,
            "drift_mean": None,
            "drift_spread": None,
            "transient_periods": 0,
        },
    }


def die_with_parent(parent: int) -> None:
    """In a pool worker: end when the parent process ends, even by SIGKILL; leave SIGINT/SIGHUP to it.

    ``prctl(PR_SET_PDEATHSIG, SIGKILL)`` (Linux) has the kernel kill the worker the moment its
    parent dies; a daemon thread that compares ``getppid()`` with ``parent`` every second does the
    same where ``prctl`` is missing.
    """
    for sig in (signal.SIGINT, signal.SIGHUP):
        signal.signal(sig, signal.SIG_IGN)
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL), 0, 0, 0)  # PR_SET_PDEATHSIG = 1
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent:  # the parent died before the request took effect
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(1.0)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="gearcosim-parent-watch", daemon=True).start()


def start_worker(parent: int, pids: Any) -> None:
    """A pool worker's initializer: report this process's pid on ``pids`` (a queue of the parent's
    :class:`WorkerPids`), then :func:`die_with_parent`.

    Parameters
    ----------
    parent : int
        The parent's pid.
    pids : multiprocessing.SimpleQueue
        Where the pid goes.
    """
    pids.put(os.getpid())
    die_with_parent(parent)


class WorkerPids:
    """The worker processes of a local pool, known through public interfaces only.

    Each worker reports its pid at start (:func:`start_worker` as the pool's initializer, with
    :attr:`queue` among its arguments); :meth:`kill` kills the live children of this process
    (``multiprocessing.active_children()``) whose pids were reported. ``concurrent.futures`` has no
    public handle on a pool's processes (``ProcessPoolExecutor._processes`` is private); a pid that
    was reported but whose process has ended (and might be reused) is not a live child, so no other
    process is ever signalled.

    Parameters
    ----------
    context : multiprocessing context
        The pool's context (the queue must be one its workers inherit).
    """

    def __init__(self, context: Any) -> None:
        self.queue = context.SimpleQueue()
        self._seen: set[int] = set()

    def reported(self) -> set[int]:
        """Every pid reported so far."""
        while not self.queue.empty():
            self._seen.add(int(self.queue.get()))
        return set(self._seen)

    def kill(self) -> list[int]:
        """SIGKILL the live reported workers; returns their pids."""
        import multiprocessing as mp

        pids = self.reported()
        live = [proc for proc in mp.active_children() if proc.pid in pids]
        for proc in live:
            proc.kill()
        return [int(proc.pid) for proc in live if proc.pid is not None]

    def close(self) -> None:
        """Close the queue (after the pool has shut down: no worker reports any more)."""
        self.queue.close()


#: ``shutdown(kill)``: give the executor back; ``kill=True`` (interruption) ends running work at once.
Shutdown = Callable[[bool], None]


def make_executor(spec: SweepSpec, executor: Any) -> tuple[Any, Shutdown, str]:
    """Return (submit-capable object, shutdown callable, kind)."""
    if executor is None:
        executor = "dask" if spec.scheduler else "local"
    if isinstance(executor, str):
        if executor == "serial":
            return None, lambda kill=False: None, "serial"
        if executor == "local":
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor

            context = mp.get_context("fork")
            workers = WorkerPids(context)
            pool = ProcessPoolExecutor(
                max_workers=spec.workers,
                mp_context=context,
                initializer=start_worker,
                initargs=(os.getpid(), workers.queue),
            )

            def shutdown(kill: bool = False) -> None:
                if kill:
                    workers.kill()
                pool.shutdown(wait=True, cancel_futures=kill)
                workers.close()

            return pool, shutdown, "local"
        if executor == "dask":
            if not spec.scheduler:
                raise SweepError("sweep.scheduler: the dask executor needs a scheduler address")
            from distributed import Client

            client = Client(spec.scheduler)
            return client, lambda kill=False: client.close(), "dask"
        raise SweepError(f"executor: {executor!r}; allowed: 'local', 'serial', 'dask' or an executor object")
    if not hasattr(executor, "submit"):
        raise SweepError(f"executor: {type(executor).__name__} has no submit()")
    return executor, lambda kill=False: None, type(executor).__name__


def execute(spec: SweepSpec, out: Path, ex: Any, kind: str, progress: bool) -> list[dict[str, Any]]:
    """Run every chain (serially, or one task each on ``ex``); progress counts the stored points.

    Workers write each point file as it finishes, so the parent shows progress point by point by
    counting the point files (any executor: the folder is shared by design), not chain by chain.
    """
    chains = spec.chains()
    results: list[dict[str, Any]] = []
    total = len(chains) * len(spec.values)
    bar = _Progress(total, progress, stored_points(out))
    try:
        if ex is None:
            for c, d in chains:
                results.append(run_chain(spec, c, d, str(out)))
                bar.set(stored_points(out))
        else:
            with interruptible() as stop:  # the parent only polls: a signal stops it between polls
                pending = [ex.submit(run_chain, spec, c, d, str(out)) for c, d in chains]
                while pending:
                    waiting = []
                    for f in pending:
                        if f.done():
                            results.append(f.result())  # a chain's exception surfaces here
                        else:
                            waiting.append(f)
                    pending = waiting
                    bar.set(stored_points(out))
                    if stop:
                        for f in pending:
                            f.cancel()
                        raise RunInterrupted(f"signal {stop.signal}")
                    if pending:
                        time.sleep(PROGRESS_POLL_S)
    finally:
        bar.close()
    results.sort(key=lambda r: r["chain"])
    return results


#: Seconds between two looks at the point files while chains run (progress only).
PROGRESS_POLL_S = 0.5


class _Progress:
    """A progress bar over points (tqdm on stderr) that is set to a count, or nothing."""

    def __init__(self, total: int, on: bool, initial: int = 0) -> None:
        self._bar = None
        if on:
            from tqdm import tqdm

            self._bar = tqdm(total=total, initial=initial, desc="sweep points", unit="pt")

    def set(self, n: int) -> None:
        if self._bar is not None and n != self._bar.n:
            self._bar.update(min(n, self._bar.total) - self._bar.n)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
