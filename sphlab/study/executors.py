"""Executors: where a study's runs execute. Both call :func:`execute` once per run.

``local``: ``workers`` single-process pools (concurrent.futures.ProcessPoolExecutor), each
running one run at a time and kept for the next, so that numba's compile (or cache load) is paid
once per process, not once per run. One pool per process means that a process that dies (a
signal, the OOM killer, a crash in compiled code) breaks only its own pool: exactly the run it
held is recorded as failed, and a fresh process takes its place.

``dask``: a dask.distributed Client to a scheduler (or, with no address, a LocalCluster on
loopback). The workers must see the results directory (a shared filesystem), since each run is
written where it is executed.

A run that raises, fails or turns unstable is a result: it never stops the study. An interrupted
study (SIGINT, SIGTERM: see runner._stop_on_signals) kills its local workers at once and removes
what they were writing; their runs are not results, so the next start runs them again.
"""

from __future__ import annotations

import ctypes
import json
import multiprocessing as mp
import os
import shutil
import signal
import socket
import threading
import uuid
from contextlib import contextmanager
import sys
import traceback
from collections import deque
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import yaml

from .. import __version__
from ..errors import UserError
from ..output import atomic_write
from .layout import temp_run_dir, temp_run_dirs


@dataclass
class Job:
    id: str
    config: dict
    dir: Path  # the final run directory


def _summary(metrics: dict) -> dict:
    return {k: metrics.get(k) for k in ("status", "status_reason", "wall_time_s")}


# A dask task's stop flag (a file of the results directory): once the study that sent the task
# has created it (it was interrupted), the task publishes nothing; dask cannot stop a task that
# runs already, and it would otherwise publish after the study had left. Per worker thread.
_task = threading.local()


def _stopped() -> bool:
    flag = getattr(_task, "stop_flag", None)
    return bool(flag) and os.path.exists(flag)


def publish(tmp: Path, final: Path) -> bool:
    """Move a complete run into place; False when another process finished it first, or when
    the study that sent this run has stopped (see _task)."""
    if _stopped() or (final / "metrics.json").exists():
        shutil.rmtree(tmp, ignore_errors=True)
        return False
    if final.exists():  # an interrupted run's leftovers (its metrics.json never written)
        shutil.rmtree(final)
    os.rename(tmp, final)
    return True


temp_dir = temp_run_dir


def write_failure(final: Path, config: dict, reason: str, tb: str = "",
                  retry: bool = False) -> dict:
    """A failed run's directory: its config, the reason and the traceback, published atomically.
    ``retry``: the run did not fail by itself (its worker died), so the study's next start runs
    it again (Store.to_run) instead of taking the failure for its result."""
    tmp = temp_dir(final)
    metrics = {"status": "failed", "status_reason": reason, "sphlab_version": __version__}
    if retry:
        metrics["retry"] = True
    atomic_write(tmp / "config.yaml", yaml.safe_dump(config, sort_keys=False))
    if tb:
        atomic_write(tmp / "traceback.txt", tb)
    atomic_write(tmp / "metrics.json", json.dumps(metrics, indent=2, sort_keys=True))
    publish(tmp, final)
    return metrics


def execute(config: dict, run_dir: str) -> dict:
    """Run one resolved config into ``run_dir``: written next to it, renamed into place when done.

    Runs inside a worker. An exception anywhere (not only inside the simulation, which records
    its own) becomes a failed run; only the worker's death escapes, and the executor records it.
    """
    from ..config import validate
    from ..output import read_metrics
    from ..run import run_to_dir

    final = Path(run_dir)
    done = read_metrics(final)
    if done is not None:  # finished meanwhile (a resumed study on a shared scheduler)
        return _summary(done)
    tmp = temp_dir(final)
    try:
        metrics = run_to_dir(validate(config), tmp, progress=False)
    except Exception as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        return _summary(write_failure(final, config, f"{type(exc).__name__}: {exc}",
                                      traceback.format_exc()))
    publish(tmp, final)
    return _summary(metrics)


def _discard_partial(job: Job) -> None:
    """Remove what a dead worker was writing for ``job`` (never the published run)."""
    for tmp in temp_run_dirs(job.dir):
        shutil.rmtree(tmp, ignore_errors=True)


def _record(job: Job, reason: str, tb: str = "", died: bool = False) -> dict:
    if died:
        _discard_partial(job)
        reason += f"; the study's next start runs it again (run directory {job.dir})"
    return _summary(write_failure(job.dir, job.config, reason, tb, retry=died))


# ---------------------------------------------------------------------------------------------
# local


def _init_worker(study_pid: int) -> None:
    """Die with the study: an orphaned run would race the restarted study for the same run;
    and leave stopping to the study (SIGINT, SIGTERM ignored, see below).

    The parent is the forkserver (which dies with the study, see _forkserver.py) or the study.
    """
    if sys.platform.startswith("linux"):
        try:  # SIGKILL when the parent exits
            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass
    try:
        os.kill(study_pid, 0)
    except ProcessLookupError:  # the study died before prctl took effect
        os._exit(1)
    except PermissionError:
        pass
    # A stop reaches every process (Ctrl-C the process group, a batch system each process):
    # the study alone decides and kills its workers itself (LocalExecutor.run). A worker that
    # died of the signal first would be taken for a crashed run, and its run recorded failed.
    # Killing a worker on its own takes SIGKILL, which records its run failed.
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)
    _start_numba_threads()


def _start_numba_threads() -> None:
    """Start numba's thread pool now, and release the named semaphore it takes for that.

    numba guards its start with a multiprocessing RLock whenever the start method contains
    "fork" (forkserver does), a named semaphore that only this process's exit unlinks; a worker
    the study kills (it does, interrupted) never exits normally, and the resource tracker warns
    of a leaked semaphore. Started, numba never takes the lock again.
    """
    try:
        from numba.np.ufunc import parallel

        parallel._launch_threads()
        if parallel._is_initialized and hasattr(parallel, "_nop"):
            lock, parallel._backend_init_process_lock = parallel._backend_init_process_lock, parallel._nop()
            del lock  # its finalizer unlinks the semaphore and tells the resource tracker
    except Exception:  # another numba: at worst the warning comes back
        pass


def default_workers() -> int:
    """The cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _context():
    """Workers start from a clean process, never forked from the study itself: a process that
    has run numba's threaded code (OpenMP) cannot fork safely. The forkserver imports sphlab once
    and forks each worker from that."""
    if "forkserver" not in mp.get_all_start_methods():
        return mp.get_context("spawn")
    ctx = mp.get_context("forkserver")
    ctx.set_forkserver_preload(["sphlab.study._forkserver"])
    return ctx


def _kill_workers(lanes: list) -> None:
    """SIGKILL every worker of these pools and wait for them: shutdown() alone would let each
    finish its run (and the interpreter's exit waits for that), long after the user said stop.
    (The pool's processes are its private ``_processes``; Python 3.14 adds kill_workers().)"""
    procs = [p for pool in lanes if pool is not None
             for p in list((getattr(pool, "_processes", None) or {}).values())]
    for p in procs:
        try:
            p.kill()
        except (OSError, ValueError):  # gone already, or never started
            pass
    for p in procs:
        try:
            p.join(5.0)
        except (OSError, ValueError, AssertionError):
            pass


class LocalExecutor:
    name = "local"

    def __init__(self, workers: int | None = None, target=execute):
        self.workers = workers or default_workers()
        self.target = target

    def describe(self) -> str:
        return f"local, {self.workers} worker process(es)"

    @contextmanager
    def session(self, root: Path):
        yield self

    def _pool(self) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(1, mp_context=_context(), initializer=_init_worker,
                                   initargs=(os.getpid(),))

    def run(self, jobs: list[Job], on_done: Callable[[Job, dict], None]) -> None:
        queue = deque(jobs)
        lanes: list[ProcessPoolExecutor | None] = [None] * min(self.workers, max(len(jobs), 1))
        running: dict = {}  # future -> (lane, job)
        clean = False
        try:
            while queue or running:
                busy = {lane for lane, _ in running.values()}
                for lane in range(len(lanes)):
                    if queue and lane not in busy:
                        lanes[lane] = lanes[lane] or self._pool()
                        job = queue.popleft()
                        running[lanes[lane].submit(self.target, job.config, str(job.dir))] = (lane, job)
                done, _ = wait(running, return_when=FIRST_COMPLETED)
                for fut in done:
                    lane, job = running.pop(fut)
                    on_done(job, self._outcome(fut, job, lanes, lane))
            clean = True
        finally:
            if not clean:  # interrupted: stop now, not after the runs in flight
                _kill_workers(lanes)
                # Every job, not only those in `running`: the signal may land between a submit
                # and its entry in `running`, and that run's worker may have begun its
                # directory. The workers are dead and the store is locked, so no one else
                # writes these; a published run has no temporary directory left.
                for job in jobs:
                    _discard_partial(job)
            for pool in lanes:
                if pool is not None:
                    pool.shutdown(wait=True, cancel_futures=True)

    def _outcome(self, fut, job: Job, lanes: list, lane: int) -> dict:
        try:
            return fut.result()
        except BrokenProcessPool:
            lanes[lane].shutdown(wait=False)
            lanes[lane] = None  # the next run of this lane gets a fresh process
            return _record(job, "the worker process running it died (killed by a signal, out of "
                                "memory, or a crash in compiled code)", died=True)
        except Exception as exc:  # raised by the worker outside execute's own guard
            return _record(job, f"{type(exc).__name__}: {exc}",
                           "".join(traceback.format_exception(exc)))


# ---------------------------------------------------------------------------------------------
# dask


def _dask_task(target, config: dict, run_dir: str, stop_flag: str) -> dict:
    """A run on a dask worker: ``target`` with this task's stop flag set (see _task)."""
    _task.stop_flag = stop_flag
    try:
        if _stopped():  # queued when the study stopped, and not cancelled in time
            return {"status": None, "status_reason": "the study was stopped"}
        return target(config, run_dir)
    finally:
        _task.stop_flag = None


def _write_probe(path: str, token: str) -> str:
    """On a worker: write ``token`` to ``path``; return where this worker runs."""
    Path(path).write_text(token, encoding="utf-8")
    return f"{socket.gethostname()}:{os.getcwd()}"


class DaskExecutor:
    name = "dask"
    connect_timeout = "10s"  # a scheduler that does not answer in this time is a user error
    cancel_timeout = 30.0  # s to wait, interrupted, for the scheduler to drop the queued runs
    probe_timeout = 120.0  # s for a worker to run the shared-filesystem probe (not a batch queue)

    def __init__(self, scheduler: str | None = None, workers: int | None = None, target=execute,
                 cluster_spec: dict | None = None):
        self.scheduler, self.workers, self.target = scheduler, workers, target
        self.cluster_spec = cluster_spec
        self.client = self.root = None

    def describe(self) -> str:
        if self.cluster_spec is not None:
            return f"dask, a {self.cluster_spec.get('kind', 'local')} cluster from the cluster spec"
        where = self.scheduler or "a LocalCluster on 127.0.0.1"
        return f"dask, scheduler {where}"

    def _client(self):
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise UserError("--executor dask needs dask.distributed: pip install 'sphlab[dask]'") from None
        if self.scheduler:
            try:
                return Client(self.scheduler, timeout=self.connect_timeout), None
            except (OSError, TimeoutError, ValueError) as exc:
                raise UserError(f"cannot reach the dask scheduler at {self.scheduler}: {exc}") from None
        if self.cluster_spec is not None:
            from .cluster import start_cluster

            cluster = start_cluster(self.cluster_spec)
            return Client(cluster, timeout=self.connect_timeout), cluster
        cluster = LocalCluster(n_workers=self.workers or default_workers(), threads_per_worker=1,
                               processes=True, host="127.0.0.1", dashboard_address=None)
        return Client(cluster), cluster

    @contextmanager
    def session(self, root: Path):
        """Connect, and prove that the workers write where this process reads, before the
        study writes anything: a task writes a probe file, this process reads it back."""
        self.root = Path(root).absolute()  # a worker's working directory is not ours
        client, cluster = self._client()
        try:
            self._probe_shared(client)
            self.client = client
            yield self
        finally:
            self.client = None
            client.close()
            if cluster is not None:
                cluster.close()

    def _probe_shared(self, client) -> None:
        folder = self.root
        while not folder.exists() and folder.parent != folder:
            folder = folder.parent
        token = uuid.uuid4().hex
        probe = folder / f".sphlab-dask-probe-{token}"
        # A batch system's jobs may wait in its queue for hours: wait for them as long as it takes.
        batch = (self.cluster_spec or {}).get("kind", "local") != "local"
        timeout = None if batch else self.probe_timeout
        try:
            where = client.submit(_write_probe, str(probe), token, pure=False).result(
                timeout=timeout)
        except TimeoutError:
            raise UserError(f"no dask worker ran a task within {timeout:g} s: does the "
                            f"scheduler have workers?") from None
        except Exception as exc:
            raise UserError(f"the dask workers cannot write into {folder}: "
                            f"{type(exc).__name__}: {exc}") from None
        try:
            seen = probe.read_text(encoding="utf-8") if probe.exists() else None
        finally:
            probe.unlink(missing_ok=True)
        if seen != token:
            raise UserError(f"a dask worker ({where}) wrote {probe}, but it is not there as this "
                            f"machine sees it: the workers need the results directory on a "
                            f"filesystem they share with this machine")

    def run(self, jobs: list[Job], on_done: Callable[[Job, dict], None]) -> None:
        from distributed import as_completed

        if self.client is None:  # called without a session (tests, scripts): open one
            with self.session(jobs[0].dir.parent.parent if jobs else Path.cwd()):
                return self.run(jobs, on_done)
        stop_flag = self.root / "runs" / f".stop-{uuid.uuid4().hex}"
        futures = {}
        clean = False
        try:
            for job in jobs:
                fut = self.client.submit(_dask_task, self.target, job.config,
                                         str(job.dir.absolute()), str(stop_flag), pure=False,
                                         key=f"sphlab-run-{job.id}-{stop_flag.name[6:14]}")
                futures[fut] = job
            for fut in as_completed(futures):
                on_done(futures[fut], self._outcome(fut, futures[fut]))
            clean = True
        finally:
            if not clean:
                self._stop(stop_flag, futures)

    def _stop(self, stop_flag: Path, futures: dict) -> None:
        """Interrupted: no task of this study may publish from now on (the flag), and none
        still queued may start; wait (with the lock held) until the scheduler says so."""
        from distributed import wait as dask_wait

        stop_flag.parent.mkdir(parents=True, exist_ok=True)
        stop_flag.write_text("stopped\n", encoding="utf-8")
        pending = [f for f in futures if not f.done()]
        if not pending:
            return
        try:
            self.client.cancel(pending, force=True)
            dask_wait(pending, timeout=self.cancel_timeout)
        except Exception:  # a scheduler gone away: the flag still keeps the tasks from publishing
            pass

    def _outcome(self, fut, job: Job) -> dict:
        try:
            summary = fut.result()
        except Exception as exc:
            if type(exc).__name__ == "KilledWorker":  # dask gave up after workers died on it
                return _record(job, f"the dask workers running it died: {exc}", died=True)
            return _record(job, f"{type(exc).__name__}: {exc}",
                           "".join(traceback.format_exception(exc)))
        if not (job.dir / "metrics.json").exists():
            return _record(job, "the dask worker finished it, but its run directory is not "
                                f"visible here ({job.dir}): the workers need a shared filesystem")
        return summary


def make_executor(name: str, workers: int | None, scheduler: str | None, target=execute,
                  cluster_spec: dict | None = None):
    if name == "dask":
        if scheduler and cluster_spec is not None:
            raise UserError("--scheduler and --cluster: give one (a cluster spec starts its own "
                            "scheduler)")
        return DaskExecutor(scheduler, workers, target, cluster_spec)
    if scheduler or cluster_spec is not None:
        raise UserError(f"--{'scheduler' if scheduler else 'cluster'} is for --executor dask")
    return LocalExecutor(workers, target)
