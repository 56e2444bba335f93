"""Where the columns of a dynamic surface build run: this process, local processes, or Dask.

A build (``cw_ros.surfaces.dynamic``) is a list of independent jobs, one per column (all u0 at
one ``(v0, alpha_w, condition)``); a column's result depends only on its job (its seed comes
from its index), so the order and the place the jobs run in change nothing.  This module runs
them and reports progress:

- ``workers == 1`` and no scheduler: in this process, with a progress report after every
  grid point;
- ``workers > 1``: a ``ProcessPoolExecutor`` of spawned processes, one report per column;
- ``scheduler`` (an address such as ``tcp://10.0.0.5:8786``, or a ``distributed.Client``):
  the columns are submitted to a Dask distributed cluster, one report per column.

On a Dask cluster nothing is assumed about a shared file system: a task gets the vehicle
file's *text* and the column's progress record so far (for a resumed build), runs the column
in a private temporary folder and returns the column's progress record; this process writes
it to the progress folder atomically, exactly as a local worker would (so on a cluster a
column's progress reaches the folder when the column is finished: an interrupted Dask build
resumes from its last finished columns, a local one from its last finished points).  The
workers need
``cw_ros`` importable (the same version: the progress key includes ``MODEL_VERSIONS`` and the
vehicle file) and, like any Dask deployment, they exchange the tasks' arguments and results
with the client by Dask's own serialisation (cloudpickle over its comms) -- these are plain
tuples, lists, dicts and strings here, and nothing the project reads from a file is pickled.
"""

import json
import tempfile
from concurrent.futures import ProcessPoolExecutor, as_completed
from multiprocessing import get_context
from pathlib import Path

from cw_ros.files import write_atomic

#: positions in a ``dynamic`` job tuple (see ``dynamic.build_dynamic_surface``)
VEHICLE_PATH, MEAN_SPEED, INDEX, PROGRESS_PATH = 0, 2, 6, 10


def column_points(job):
    """Number of grid points of a job's column."""
    return len(job[MEAN_SPEED])


def run_column_remote(job, vehicle_name, vehicle_text, record_text):
    """Run one column on a Dask worker without a shared file system (module notes).

    Returns ``(finished, record_text)``: the column's progress record as JSON text (None when
    it has no point yet).
    """
    from cw_ros.surfaces import dynamic
    with tempfile.TemporaryDirectory(prefix="cw_column-") as folder:
        vehicle = Path(folder) / vehicle_name
        vehicle.write_text(vehicle_text)
        progress = Path(folder) / "column.json"
        if record_text is not None:
            progress.write_text(record_text)
        local = list(job)
        local[VEHICLE_PATH], local[PROGRESS_PATH] = str(vehicle), str(progress)
        finished = dynamic._column(tuple(local))
        text = progress.read_text() if progress.exists() else None
    return finished, text


def _write_atomic(path, text):
    write_atomic(path, lambda fh: fh.write(text), binary=False)


def _point_count(progress_path):
    try:
        return len(json.loads(Path(progress_path).read_text())["points"])
    except (OSError, ValueError, KeyError, TypeError):
        return 0


def run_columns(jobs, column, workers=1, scheduler=None, progress=None):
    """Run every job with ``column`` (``dynamic._column``); return the list of their results.

    Parameters
    ----------
    jobs : list of tuple
    column : callable
        ``column(job, on_point=None) -> bool`` (True: the column is complete).
    workers : int
        Local processes when no ``scheduler`` is given.
    scheduler : str or distributed.Client, optional
        A Dask scheduler address, or a client to use (module notes).
    progress : callable, optional
        ``progress(done, total, point)`` after each finished point (one worker) or column:
        ``done``/``total`` grid points of this build (points resumed from the progress files
        included), ``point`` the job index tuple and u0 index just finished, or None.
    """
    total = sum(column_points(j) for j in jobs)
    done_per_job = [_point_count(j[PROGRESS_PATH]) for j in jobs]

    def report(point=None):
        if progress is not None:
            progress(sum(done_per_job), total, point)

    report()
    results = [None] * len(jobs)
    if scheduler is not None:
        return _run_dask(jobs, scheduler, done_per_job, report)
    if workers == 1:
        for k, job in enumerate(jobs):
            def on_point(iu, _k=k, _job=job):
                done_per_job[_k] += 1
                report((tuple(_job[INDEX]), iu))
            results[k] = column(job, on_point=on_point)
        return results
    with ProcessPoolExecutor(workers, mp_context=get_context("spawn")) as pool:
        futures = {pool.submit(column, job): k for k, job in enumerate(jobs)}
        for future in as_completed(futures):
            k = futures[future]
            results[k] = future.result()
            done_per_job[k] = _point_count(jobs[k][PROGRESS_PATH])
            report((tuple(jobs[k][INDEX]), None))
    return results


def _run_dask(jobs, scheduler, done_per_job, report):
    try:
        import distributed
    except ImportError:   # pragma: no cover - pinned in requirements.txt
        raise ValueError("--scheduler needs the dask 'distributed' package") from None
    client = scheduler if isinstance(scheduler, distributed.Client) else None
    own = client is None
    if own:
        try:
            client = distributed.Client(str(scheduler), timeout="30s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise ValueError(f"scheduler {scheduler!r}: cannot connect: {exc}") from None
    try:
        futures = {}
        for k, job in enumerate(jobs):
            vehicle = Path(job[VEHICLE_PATH])
            progress = Path(job[PROGRESS_PATH])
            record = progress.read_text() if progress.exists() else None
            # pure=False: a resubmitted column after an interruption must run, not be shared
            future = client.submit(run_column_remote, job, vehicle.name, vehicle.read_text(),
                                   record, pure=False)
            futures[future] = k
        results = [None] * len(jobs)
        for future in distributed.as_completed(list(futures)):
            k = futures[future]
            finished, text = future.result()
            if text is not None:
                _write_atomic(jobs[k][PROGRESS_PATH], text)
            results[k] = finished
            done_per_job[k] = _point_count(jobs[k][PROGRESS_PATH])
            report((tuple(jobs[k][INDEX]), None))
        return results
    finally:
        if own:
            client.close()
