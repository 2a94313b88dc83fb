"""Where sweep tasks run: in this process, in local worker processes, or on a Dask cluster.

Every runner offers ``submit(task)`` and ``next_result()`` (a finished task's result, in the order
they finish); :func:`drive` runs a :class:`~synth.explore.plan.Plan` through one, journalling each
finished point at once. Workers keep the programs they build (:mod:`synth.explore.point`), so a
structure is built (or its compiled library loaded) once per worker.
"""

from __future__ import annotations

import collections
import ctypes
import os
import signal
import sys
import threading

from synth.errors import ARGUMENT, ProblemError
from synth.explore.plan import Plan, next_step
from synth.explore.point import Task, preload, run_task
from synth.optimise.solve import dense_points
from synth.requirements import CAM, DEFAULT


class SerialRunner:
    """Tasks run in this process, one at a time, in the order submitted."""

    workers = 1

    def __init__(self, registry=DEFAULT):
        self.registry = registry
        self._queue = collections.deque()

    def submit(self, task: Task) -> None:
        self._queue.append(task)

    def next_result(self) -> dict:
        return run_task(self._queue.popleft(), self.registry)

    def close(self, cancel: bool = False) -> None:
        self._queue.clear()


def _worker_init():  # pragma: no cover - runs in the workers
    """A local worker: ends with its parent (Linux), leaves Ctrl-C to the parent."""

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass


class PoolRunner:
    """Tasks run in local worker processes (forked where the system can, so they start at once)."""

    def __init__(self, workers: int):
        import concurrent.futures as cf  # lazy: a process pool (start-up time)
        import multiprocessing as mp  # lazy: a process pool (start-up time)

        method = "fork" if sys.platform.startswith("linux") else "spawn"
        self.workers = workers
        self._cf = cf
        self._pool = cf.ProcessPoolExecutor(workers, mp_context=mp.get_context(method), initializer=_worker_init)
        self._pending: set[cf.Future[dict]] = set()
        self._ready: collections.deque[cf.Future[dict]] = collections.deque()

    def submit(self, task: Task) -> None:
        self._pending.add(self._pool.submit(run_task, task))

    def next_result(self) -> dict:
        while not self._ready:
            done, self._pending = self._cf.wait(self._pending, return_when=self._cf.FIRST_COMPLETED)
            self._ready.extend(done)
        return self._ready.popleft().result()

    def close(self, cancel: bool = False) -> None:
        if cancel:
            for p in list(getattr(self._pool, "_processes", {}).values()):
                p.terminate()
        self._pool.shutdown(wait=not cancel, cancel_futures=cancel)


class DaskRunner:
    """Tasks run on a Dask distributed cluster (a ``Client``, or the address of its scheduler)."""

    def __init__(self, client, registry=DEFAULT):
        from distributed import Client  # lazy: dask.distributed (start-up time)

        self._own = not isinstance(client, Client)
        if self._own:
            import dask  # lazy: dask (start-up time)

            try:
                with dask.config.set(
                    {"distributed.comm.timeouts.connect": "20s", "distributed.comm.timeouts.tcp": "30s"}
                ):
                    client = Client(client, timeout="20s")
            except (OSError, TimeoutError, ValueError, TypeError, MemoryError) as err:
                raise ProblemError(
                    ARGUMENT,
                    "scheduler",
                    "the address of a running Dask scheduler (tcp://HOST:PORT)",
                    f"{client}: {' '.join(str(err).split())[:120]}",
                ) from None
        self.client = client
        self.registry = registry
        self.workers = max(1, len(self.client.scheduler_info().get("workers", {})))
        self._pending = set()
        self._ready = collections.deque()

    def submit(self, task: Task) -> None:
        # the workers' own DEFAULT (a cam's task takes the workers' own CAM whatever it is given)
        registry = None if self.registry is DEFAULT or self.registry is CAM else self.registry
        self._pending.add(
            self.client.submit(run_task, task, registry, pure=False, key=f"synth-{task.id}-{os.urandom(4).hex()}")
        )

    def next_result(self) -> dict:
        from distributed import wait  # lazy: dask.distributed (start-up time)

        while not self._ready:
            done, self._pending = wait(list(self._pending), return_when="FIRST_COMPLETED")
            self._pending = set(self._pending)
            self._ready.extend(done)
        return self._ready.popleft().result()

    def close(self, cancel: bool = False) -> None:
        if cancel and self._pending:
            self.client.cancel(list(self._pending))
        if self._own:
            self.client.close()


def runner_for(plan: Plan, workers=None, scheduler=None, registry=DEFAULT, client=None):
    """The runner of a sweep: a Dask client or scheduler address if given, else local processes
    (``workers``, default: the cores, at most one per chain), in this process for one worker."""
    if client is not None or scheduler:
        return DaskRunner(client if client is not None else scheduler, registry)
    if plan.needs_anchors:  # two anchors per group, then the chains of its front
        width = len(plan.groups) * max(2, -(-plan.spec.front // plan.spec.chain))
    else:
        width = len(plan.chains())
    n = min(workers, max(1, width)) if workers else min(os.cpu_count() or 1, max(1, width))  # never more than chains
    if n <= 1 or not (registry is DEFAULT or registry is CAM):  # another's lambdas do not travel to local workers
        return SerialRunner(registry)
    if sys.platform.startswith("linux") and not plan.cam:  # forked workers inherit what this process has loaded
        dense = [(dense_points(g.problem), len(g.problem.springs.group_counts)) for g in plan.groups]
        preload(plan.known_builds(), registry, dense)
    return PoolRunner(n)


class _Interrupts:
    """Notes Ctrl-C (SIGINT) while a sweep runs, also where a C extension swallows the
    KeyboardInterrupt or turns it into another error (CasADi does, inside IPOPT and its calls): the
    driver then stops after the task, without journalling a result the interrupt may have spoilt."""

    def __init__(self):
        self.hit = False
        self._old = None

    def _handler(self, signum, frame):
        self.hit = True
        raise KeyboardInterrupt

    def __enter__(self):

        if threading.current_thread() is threading.main_thread():
            self._old = signal.signal(signal.SIGINT, self._handler)
        return self

    def __exit__(self, *exc):

        if self._old is not None:
            signal.signal(signal.SIGINT, self._old)
        return False


def drive(plan: Plan, runner, journal=None, progress=None) -> dict:
    """Run every task of a plan that the journal does not hold yet; returns every record by id.

    Anchors first (a front needs both of its ends), then each chain point by point: a point is
    submitted when its neighbour has finished, warm-started from it. Each finished task is
    appended to the journal before anything else happens.
    """
    with _Interrupts() as interrupts:
        try:
            return _drive(plan, runner, journal, progress, interrupts)
        except BaseException as err:
            if interrupts.hit and not isinstance(err, KeyboardInterrupt):
                raise KeyboardInterrupt from err
            raise


def _drive(plan: Plan, runner, journal, progress, interrupts) -> dict:
    records = dict(journal.load()) if journal is not None else {}
    if progress is not None and records:
        progress(len(records))
    in_flight = 0

    def submit(task):
        nonlocal in_flight
        runner.submit(task)
        in_flight += 1

    def advance(chain):
        step = next_step(chain, records)
        if step is not None:
            k, warm, start = step
            submit(Task(chain.ids[k], "point", chain.problems[k], chain.build, chain.build_key, warm, start))

    chains_of_point = {}

    def start_chains(groups):
        for chain in plan.chains(groups):
            for pid in chain.ids:
                chains_of_point[pid] = chain
            advance(chain)

    waiting = {}
    if plan.needs_anchors:
        for g in plan.groups:
            problems = plan.anchor_problems(g)
            have = {w: records[f"g{g.index}.{w}"]["anchor"] for w in problems if f"g{g.index}.{w}" in records}
            if len(have) == 2:
                plan.set_anchors(g, have)
                start_chains([g])
                if g.caps is None and progress is not None:
                    progress(len(plan.point_ids(g)))
                continue
            waiting[g.index] = (g, have)
            for w, p in problems.items():
                if w not in have:
                    build, key = plan.build_of(p)
                    submit(Task(f"g{g.index}.{w}", "anchor", p, build, key))
    else:
        start_chains(None)
    try:
        while in_flight:
            result = runner.next_result()
            in_flight -= 1
            if interrupts.hit:  # the result of an interrupted task is not kept
                raise KeyboardInterrupt
            records[result["id"]] = result
            if journal is not None:
                journal.append(result)
            if progress is not None:
                progress(1)
            pid = result["id"]
            if "anchor" in result:
                gi, _, which = pid.partition(".")
                g, have = waiting[int(gi[1:])]
                have[which] = result["anchor"]
                if len(have) == 2:
                    plan.set_anchors(g, have)
                    start_chains([g])
                    if g.caps is None and progress is not None:
                        progress(len(plan.point_ids(g)))  # no front to solve: its rows say why
            else:
                advance(chains_of_point[pid])
    except BaseException:
        runner.close(cancel=True)
        raise
    runner.close()
    return records
