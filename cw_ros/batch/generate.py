"""Regenerate surfaces by simulation (the CLI's ``build --model dynamic`` and the node's code).

What ``crosswind surfaces build --model dynamic`` and the ``surface_generator`` node both run.

For each class: the dynamic build (``cw_ros.surfaces.dynamic``) on the preset's grid, on local
processes or a Dask cluster (``scheduler``), with progress reports; the surface written
atomically (``save_surface``), its sha256 taken from the bytes written, the MCAP build log
written (``cw_ros.batch.build_log``), the progress folder removed, and ``on_written`` told
(the node announces the file there).  A build interrupted at any point resumes from its
progress files when run again with the same options.
"""

import dataclasses
import hashlib
import math
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np


@dataclasses.dataclass(frozen=True)
class Progress:
    """One progress report (the fields of ``cw_msgs/SurfaceBuildProgress``)."""

    vehicle_class: str
    preset: str
    state: str                 # running, finished, failed
    points_done: int
    points_total: int
    classes_done: int
    classes_total: int
    u0: float = math.nan
    v0: float = math.nan
    wind_angle: float = math.nan
    condition: str = ""
    elapsed: float = 0.0
    eta: float = math.nan
    message: str = ""


@dataclasses.dataclass(frozen=True)
class Written:
    """A surface file written (the fields of ``cw_msgs/SurfaceUpdate``)."""

    vehicle_class: str
    path: str
    sha256: str
    model: str
    model_version: str
    preset: str
    seed: int
    log: str                   # the MCAP build log folder ("" when not written)
    seconds: float
    metadata: dict


def generate(catalogue, out_dir, preset="default", seed=20150101, workers=1, scheduler=None,
             roughness_length=0.05, probability_dtype=np.float32, log_dir=None,
             on_progress=None, on_written=None, grid=None, settings=None, provenance=None):
    """Build, write and log the dynamic surface of every class of ``catalogue``.

    Parameters
    ----------
    catalogue : dict
        Class name -> ``Vehicle`` (road classes and the train).
    out_dir : path
        Folder of the ``<class>.npz`` files.
    preset : str
        A key of ``cw_ros.surfaces.dynamic.PRESETS`` (road) and ``RAIL_PRESETS`` (rail);
        ``dynamic.preset_for`` picks the vehicle's.
    log_dir : path or None
        Folder of the MCAP build logs (``<log_dir>/<class>``, rosbag2 layout); None: none.
    on_progress : callable, optional
        ``on_progress(Progress)``.
    on_written : callable, optional
        ``on_written(Written)`` after each class's file is in place.
    grid : dict, optional
        Axes replacing the preset's (``mean_speed``, ``vehicle_speed``, ``wind_angle`` in SI
        units, ``conditions``); the method settings stay the preset's.
    settings : dict, optional
        ``dynamic.Settings`` fields replacing the preset's (``acceleration``, ``gust_model``,
        ``turbulence``, ...), recorded in each file's metadata.
    provenance : dict, optional
        What made the file (the CLI gives its ``command`` line, the node its parameters),
        stored as ``metadata["provenance"]`` with the ``code_version`` (:func:`code_version`).

    Returns
    -------
    list of Written
    """
    from cw_ros.batch.build_log import write_build_log
    from cw_ros.surfaces import dynamic
    from cw_ros.surfaces.io import save_surface

    if preset not in dynamic.PRESETS or preset not in dynamic.RAIL_PRESETS:
        raise ValueError(f"preset must be one of {', '.join(dynamic.PRESETS)}, got {preset!r}")
    grids = {name: _grid(dynamic.preset_for(vehicle, preset), grid, settings)
             for name, vehicle in catalogue.items()}
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    version = code_version()       # at the start: the code that runs, whatever changes later
    names = list(catalogue)
    for k, name in enumerate(names):
        vehicle, grid = catalogue[name], grids[name]
        path = out_dir / f"{name}.npz"
        start = time.monotonic()
        first = {}

        def progress(done, total, point, _name=name, _k=k, _start=start, _first=first,
                     grid=grid):
            if on_progress is None:
                return
            elapsed = time.monotonic() - _start
            _first.setdefault("done", done)    # points resumed from files cost nothing now
            new = done - _first["done"]
            eta = elapsed / new * (total - done) if new > 0 else math.nan
            where = {}
            if point is not None:
                (iv, ia, ic), iu = point
                where = dict(v0=float(grid["vehicle_speed"][iv]),
                             wind_angle=float(grid["wind_angle"][ia]),
                             condition=grid["conditions"][ic],
                             u0=float(grid["mean_speed"][iu]) if iu is not None else math.nan)
            on_progress(Progress(_name, preset, "running", done, total, _k, len(names),
                                 elapsed=elapsed, eta=eta, **where))

        surface = dynamic.build_dynamic_surface(
            vehicle, path, grid["mean_speed"], grid["vehicle_speed"], grid["wind_angle"],
            grid["conditions"], grid["settings"], seed=seed, roughness_length=roughness_length,
            workers=workers, preset=preset, scheduler=scheduler, on_progress=progress)
        progress_dir = Path(str(path) + ".progress")
        log = ""
        if log_dir is not None:
            log = str(write_build_log(Path(log_dir) / name, vehicle, progress_dir, grid,
                                      surface.metadata))
        surface.metadata["provenance"] = dict(provenance or {}, code_version=version)
        save_surface(surface, path, probability_dtype=probability_dtype)
        sha = hashlib.sha256(path.read_bytes()).hexdigest()
        shutil.rmtree(progress_dir, ignore_errors=True)
        meta = surface.metadata
        w = Written(name, str(path.resolve()), sha, meta["model"], meta["model_version"], preset,
                    int(seed), log, time.monotonic() - start, meta)
        written.append(w)
        if on_progress is not None:
            total = int(np.prod(surface.probability_table.shape))
            on_progress(Progress(name, preset, "finished", total, total, k + 1, len(names),
                                 elapsed=w.seconds, eta=0.0))
        if on_written is not None:
            on_written(w)
    return written


def _grid(preset, grid, settings):
    """The preset's axes and settings with the caller's replacements, checked."""
    out = dict(preset, **{k: v for k, v in (grid or {}).items() if v is not None and len(v)})
    for key in ("mean_speed", "vehicle_speed", "wind_angle"):
        axis = np.asarray(out[key], dtype=float)
        if axis.ndim != 1 or axis.size < 2 or not np.all(np.diff(axis) > 0):
            raise ValueError(f"grid {key} must have >= 2 strictly increasing values, got "
                             f"{axis.tolist()}")
        out[key] = axis
    out["conditions"] = tuple(out["conditions"])
    if settings:
        out["settings"] = dataclasses.replace(out["settings"], **settings)
    return out


def code_version():
    """The package's version and, in a git checkout, its commit (``+dirty`` with changes)."""
    from cw_ros import __version__
    here = Path(__file__).resolve().parent
    try:
        run = dict(cwd=here, capture_output=True, text=True, timeout=10, check=True)
        commit = subprocess.run(["git", "rev-parse", "HEAD"], **run).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               **run).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return __version__
    return f"{__version__} ({commit}{'+dirty' if dirty else ''})"
