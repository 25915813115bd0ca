"""Running a study: jobs on a local process pool or a Dask cluster, cached by key, resumable after a kill.

* **Cache.** A job's result folder (:meth:`Job.result_dir`) ends with the start of its key
  (:func:`collocate.study.file.job_key`) and holds ``job.json``; a rerun reuses every folder that exists.
* **Atomic results.** A job writes into ``DIR/.partial/<key>-<pid>`` and renames that folder into place when it
  is complete, so a ``kill -9`` never leaves a result that counts as done (the partial folders of a killed run
  are removed by the next one).
* **Chains and warm starts.** The variants of one participant, trial and problem form a chain; with
  ``warm_start`` a chain runs in variant order and each variant starts from the previous variant's solution
  (``solution.npz``) and reuses its simulated baseline when the baseline problem is the same
  (``simulated_baseline.npz``). Chains run in parallel.
* **Failures** are recorded (``status`` is the error) and never stop the study.

``DIR/study.json`` lists every job under ``jobs`` (``participant``, ``trial``, ``problem``, ``variant``,
``status``, ``warnings`` (its ``summary.json["warnings"]``), ``result_dir``, ``cached``, ``seconds``, ...) and the
participant level under ``participants`` (:mod:`collocate.study.summary`); ``DIR/report.html`` is
:mod:`collocate.study.report`.
"""

from __future__ import annotations

import concurrent.futures as cf
import json
import multiprocessing
import os
import shutil
import sys
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import CollocateError, display_path
from .. import formulations
from ..formulations.solution import load_guess
from ..problem.file import load_problem
from .file import Job, Study
from .progress import Progress
from .report import write_study_report
from .summary import participant_summaries

PARTIAL = ".partial"
JOB_FILE = "job.json"
#: every job runs with single-threaded BLAS (casadi's OpenBLAS under MUMPS, numpy's): two workers of a 2-core
#: machine with OpenBLAS's own threads each ran 20–100 % slower per job, and a job's result then does not depend
#: on the number of workers (OpenBLAS's threading changes the last digits and so, at times, the iterations)
SINGLE_THREADED = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


# ---- one job (runs in a worker) ---------------------------------------------------------------------------------

def run_job(spec: dict) -> dict:
    """Solve one job (``spec`` from :func:`_spec`) into its partial folder, then rename it into place; return its
    record. Never raises: an error is the record's ``status``."""
    t0 = time.perf_counter()
    for name, value in SINGLE_THREADED.items():  # before casadi loads its linear-solver plugins (first build)
        os.environ.setdefault(name, value)
    record = {k: spec[k] for k in ("participant", "trial", "problem", "variant", "key")}
    final, partial = Path(spec["final"]), Path(spec["partial"])
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # they are in summary.json["warnings"]
            problem = load_problem(spec["problem_path"], spec["overrides"])
            built = formulations.build(problem, threads=spec["threads"], verbose=False)
            guess = load_guess(spec["initial_guess"]) if spec["initial_guess"] else None
            solution = built.solve(partial, verbose=False, progress=False, initial_guess=guess,
                                   simulated_baseline=spec["simulated_baseline"])
        summary = json.loads((partial / "summary.json").read_text())
        record.update(status=summary["status"], warnings=list(summary.get("warnings", [])),
                      iterations=solution.iterations,
                      solve_seconds=solution.solve_seconds, warm_started=guess is not None,
                      baseline_reused=isinstance(spec["simulated_baseline"], str),
                      seconds=time.perf_counter() - t0)
        (partial / JOB_FILE).write_text(json.dumps(record, indent=2))
        _publish(partial, final)
    except Exception as exc:  # noqa: BLE001 - one failed job never stops the study
        shutil.rmtree(partial, ignore_errors=True)
        message = str(exc) if isinstance(exc, CollocateError) else f"{type(exc).__name__}: {exc}"
        record.update(status=f"error: {message}", seconds=time.perf_counter() - t0)
    return record


def _publish(partial: Path, final: Path) -> None:
    """Rename the complete ``partial`` folder to ``final`` (atomic on one file system); when another run got
    there first (same key, same result), keep its folder."""
    final.parent.mkdir(parents=True, exist_ok=True)
    try:
        os.rename(partial, final)
    except OSError:
        if not (final / JOB_FILE).is_file():
            raise
        shutil.rmtree(partial, ignore_errors=True)


# ---- executors ----------------------------------------------------------------------------------------------------

class _ProcessPool:
    """A local process pool (spawned workers, one solve each at a time)."""

    def __init__(self, workers: int):
        self.pool = cf.ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"))

    def submit(self, spec: dict):
        return self.pool.submit(run_job, spec)

    @staticmethod
    def wait(futures) -> list:
        done, _ = cf.wait(futures, return_when=cf.FIRST_COMPLETED)
        return list(done)

    def close(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)


class _DaskPool:
    """Dask distributed: the scheduler at ``address``, or a ``LocalCluster`` of ``workers`` single-threaded
    worker processes."""

    def __init__(self, workers: int, address: str | None):
        try:
            import distributed  # optional dependency (extra "cluster")
        except ImportError:
            raise CollocateError("the dask executor needs dask's distributed package: pip install "
                                 "'collocate[cluster]'") from None
        self.distributed, self.cluster = distributed, None
        if address is None:
            self.cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                                    dashboard_address=None)
            address = self.cluster
        self.client = distributed.Client(address)

    def submit(self, spec: dict):
        return self.client.submit(run_job, spec, key=f"collocate-{spec['key']}", pure=False)

    def wait(self, futures) -> list:
        done = self.distributed.wait(futures, return_when="FIRST_COMPLETED").done
        return list(done)

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


# ---- the study --------------------------------------------------------------------------------------------------

@dataclass
class StudyRun:
    """The outcome of :func:`run_study`: every job's record, in the study's job order, and the files written."""

    records: list
    study_json: Path
    report: Path | None = None
    seconds: float = 0.0
    failed: list = field(default_factory=list)


def _spec(job: Job, out: Path, threads: int, initial_guess: str | None, baseline) -> dict:
    return {"participant": job.participant, "trial": job.trial, "problem": job.problem, "variant": job.variant,
            "key": job.key, "problem_path": job.problem_path, "overrides": list(job.overrides),
            "final": str(out / job.result_dir()), "partial": str(out / PARTIAL / f"{job.key}-{os.getpid()}"),
            "threads": threads, "initial_guess": initial_guess, "simulated_baseline": baseline}


def _cached(job: Job, out: Path) -> dict | None:
    path = out / job.result_dir() / JOB_FILE
    if job.key is None or not path.is_file():
        return None
    record = json.loads(path.read_text())
    if "warnings" not in record:  # a result of an earlier version: its summary.json has them
        summary = path.parent / "summary.json"
        record["warnings"] = json.loads(summary.read_text()).get("warnings", []) if summary.is_file() else []
    return {**record, "cached": True}


def _chains(jobs, warm_start: bool) -> list[list[tuple[int, Job]]]:
    """(index, job) of the jobs without an error, grouped into chains in study order; without warm starts every
    job is a chain of its own."""
    chains: dict = {}
    for i, job in enumerate(jobs):
        if job.error is None:
            chains.setdefault(job.chain if warm_start else i, []).append((i, job))
    return list(chains.values())


class _Chain:
    """Walks one chain: the next job to submit, with its warm start and reusable baseline."""

    def __init__(self, out: Path, study: Study):
        self.out, self.study, self.index = out, study, 0
        self.last_success: Job | None = None
        self.baselines: dict = {}  # baseline key → simulated_baseline.npz of a finished job

    def note(self, job: Job, record: dict) -> None:
        folder = self.out / job.result_dir()
        if record["status"] == "success":
            self.last_success = job
        if job.baseline_key and (folder / "simulated_baseline.npz").is_file():
            self.baselines.setdefault(job.baseline_key, str(folder / "simulated_baseline.npz"))

    def spec(self, job: Job, threads: int) -> dict:
        guess = None
        if self.study.warm_start and self.last_success is not None:
            path = self.out / self.last_success.result_dir() / "solution.npz"
            guess = str(path) if path.is_file() else None
        baseline = self.study.simulated_baseline and self.baselines.get(job.baseline_key, True)
        return _spec(job, self.out, threads, guess, baseline)


def run_study(study: Study, output_dir, workers: int | None = None, scheduler: str | None = None,
              progress: bool | None = None, report: bool = True) -> StudyRun:
    """Run every job of ``study`` that has no result in ``output_dir`` yet; write ``study.json`` (after every job,
    atomically) and ``report.html``. ``workers``: parallel jobs (default: the study's); ``scheduler``: a Dask
    scheduler address (implies the dask executor); ``progress``: a live bar (default: when stderr is a terminal),
    else lines on stdout: the study's start, and every job's start and end, with the counts and the elapsed time
    (:class:`~collocate.study.progress.Progress`)."""
    t0 = time.perf_counter()
    out = Path(output_dir)
    out.mkdir(parents=True, exist_ok=True)
    shutil.rmtree(out / PARTIAL, ignore_errors=True)  # what a killed run left unfinished
    workers = workers or study.workers
    threads = max(1, (os.cpu_count() or 1) // workers)
    records: dict = {}
    for i, job in enumerate(study.jobs):
        if job.error is not None:
            records[i] = _error_record(job, study)
    chains = _chains(study.jobs, study.warm_start)
    bar = Progress(len(study.jobs), live=sys.stderr.isatty() if progress is None else progress)
    bar.begin(study.name, workers)
    for record in records.values():
        bar.finished(record)
    walkers = [(_Chain(out, study), c) for c in chains]
    executor = None
    running: dict = {}
    saved_environment = {name: os.environ.get(name) for name in SINGLE_THREADED}
    for name, value in SINGLE_THREADED.items():  # inherited by the workers spawned below
        os.environ.setdefault(name, value)

    def advance(walker, items) -> None:
        nonlocal executor
        while walker.index < len(items):
            i, job = items[walker.index]
            cached = _cached(job, out)
            if cached is None:
                if executor is None:
                    executor = (_DaskPool(workers, scheduler) if scheduler or study.executor == "dask"
                                else _ProcessPool(workers))
                running[executor.submit(walker.spec(job, threads))] = (walker, items)
                bar.started(job.name)
                return
            records[i] = {**_base_record(job), **cached}
            walker.note(job, cached)
            bar.finished(records[i])
            walker.index += 1
        _write_study_json(out, study, records)

    try:
        for walker, items in walkers:
            advance(walker, items)
        while running:
            for future in executor.wait(list(running)):
                walker, items = running.pop(future)
                i, job = items[walker.index]
                records[i] = {**_base_record(job), **future.result(), "cached": False}
                if records[i]["status"].startswith("error: "):
                    records[i].update(result_dir=None, status=_error_status(job, study, records[i]["status"][7:]))
                walker.note(job, records[i])
                bar.finished(records[i], ran=True)
                walker.index += 1
                _write_study_json(out, study, records)
                advance(walker, items)
    finally:
        bar.close()
        if executor is not None:
            executor.close()
        for name, value in saved_environment.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value
    ordered = [records[i] for i in range(len(study.jobs))]
    run = StudyRun(ordered, _write_study_json(out, study, records, final=True), seconds=time.perf_counter() - t0,
                   failed=[r for r in ordered if r["status"] != "success"])
    if report:
        run.report = write_study_report(study, out, ordered)
    return run


def _base_record(job: Job) -> dict:
    return {"participant": job.participant, "trial": job.trial, "problem": job.problem, "variant": job.variant,
            "key": job.key, "result_dir": job.result_dir() if job.key else None, "warnings": []}


def _error_status(job: Job, study: Study, message: str) -> str:
    """``error: <study file>: participants[i].trials[j] (participant/trial), problem P: <message>``."""
    return (f"error: {display_path(study.source)}: {job.field} ({job.participant}/{job.trial}), problem "
            f"{job.problem}: {message}")


def _error_record(job: Job, study: Study) -> dict:
    return {**_base_record(job), "result_dir": None, "status": _error_status(job, study, job.error), "cached": False,
            "seconds": 0.0}


def _write_study_json(out: Path, study: Study, records: dict, final: bool = False) -> Path:
    """``DIR/study.json`` (written to a temporary name, then replaced): the jobs so far, and at the end the
    participant level."""
    jobs = [records[i] for i in sorted(records)]
    for r in jobs:
        if r.get("result_dir") and not (out / r["result_dir"] / JOB_FILE).is_file():
            r["result_dir"] = None
    data = {"study": study.name, "study_file": os.path.basename(study.source), "complete": final,
            "jobs_total": len(study.jobs), "jobs": jobs}
    if final:
        data["participants"] = participant_summaries(jobs, out)
    path = out / "study.json"
    partial = out / "study.json.partial"
    partial.write_text(json.dumps(data, indent=2, default=float, allow_nan=True))
    os.replace(partial, path)
    return path
