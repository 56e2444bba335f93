"""Speed-up of a dynamic surface build on a 2-worker Dask ``LocalCluster`` against one process.

Run: .venv/bin/python bench/bench_surface_dask.py [--quick]

The same build (the truck, the CI preset's settings, u0 20 and 28 m/s, v0 60 and 100 km/h,
alpha_w 0 and 30 deg, wet and dry: 8 columns; ``--quick``: wet only, 4 columns) is run, in this
process and timed the same way (wall time of ``build_dynamic_surface``):

1. baseline: ``workers=1`` in this process, what a user without a cluster runs;
2. ``workers=2`` local processes (``ProcessPoolExecutor``);
3. ``scheduler=`` a ``LocalCluster(n_workers=2, threads_per_worker=1, processes=True)``
   started beforehand (its start-up is printed apart, not counted).

The numba kernels are compiled (cache) before the first timing by a warm-up build of one
point, and each worker process loads them from the cache on its first column; that load is
part of the 2-worker times, as it would be for a user.  The files are checked to be equal.
On this 2-core machine the best possible speed-up is 2; a user with N machines gets up to the
number of columns (the grid's v0 x alpha_w x conditions) in parallel.
"""

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))   # run from a source checkout without installing

from cw_ros.surfaces import dynamic  # noqa: E402
from cw_ros.vehicles.catalogue import default_vehicle_directory, load_catalogue  # noqa: E402


def main():
    quick = "--quick" in sys.argv
    from distributed import LocalCluster
    vehicle = load_catalogue(default_vehicle_directory(), ["truck"])["truck"]
    settings = dynamic.PRESETS["ci"]["settings"]
    grid = (np.array([20.0, 28.0]), np.array([60.0, 100.0]) / 3.6, np.deg2rad([0.0, 30.0]),
            ("wet",) if quick else ("wet", "dry"))
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        dynamic.build_dynamic_surface(vehicle, tmp / "warm.npz", grid[0], grid[1], grid[2],
                                      ("wet",), settings, seed=9, max_points=1)

        def timed(name, **options):
            start = time.perf_counter()
            s = dynamic.build_dynamic_surface(vehicle, tmp / f"{name}.npz", *grid, settings,
                                              seed=3, **options)
            return time.perf_counter() - start, s

        t1, s1 = timed("one")
        t2, s2 = timed("two", workers=2)
        start = time.perf_counter()
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster:
            up = time.perf_counter() - start
            td, sd = timed("dask", scheduler=cluster.scheduler_address)
    for s in (s2, sd):
        np.testing.assert_array_equal(s.probability_table, s1.probability_table)
    columns = len(grid[1]) * len(grid[2]) * len(grid[3])
    print(f"truck, CI settings, {columns} columns of {len(grid[0])} points")
    print(f"  1 process (baseline)      {t1:7.1f} s")
    print(f"  2 local processes         {t2:7.1f} s   speed-up {t1 / t2:4.2f}")
    print(f"  Dask LocalCluster(2)      {td:7.1f} s   speed-up {t1 / td:4.2f}   "
          f"(cluster start {up:.1f} s, not counted)")
    print("  same probabilities in all three: yes")


if __name__ == "__main__":
    main()
