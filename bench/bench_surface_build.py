"""Cost of the dynamic surface build per grid point, and the saving from sharing along u0.

Run: .venv/bin/python bench/bench_surface_build.py [--quick]
     .venv/bin/python bench/bench_surface_build.py --project CLASS [N]
     .venv/bin/python bench/bench_surface_build.py --compare CLASS [N]

``--compare CLASS N [--against RULE]``: N columns of the default grid (a seeded draw), each
built alone twice in this process, timed the same way (CPU time): with the default settings and
with the previous ones -- ``--against nearest`` (default): adaptive lines turning to the nearest
crossing (``adapt_rule`` "nearest", the rule before the plane; the guards of this version);
``--against ea5e359``: no bisection of the run of P_G = 1, xtol 1e-3, no adaptive lines.
Prints both, the ratio, the estimates in the warning band (1e-3 to 3e-2) side by side, and the
projection of the default set from the new cost per column (a product, labelled as such).

``--project CLASS N``: the cost of the default preset for one class (road or train): N whole
columns of its default grid (all u0 at one (v0, alpha_w, condition), chosen by a seeded draw)
are built with the default settings, and the printed projection is the measured mean time per
column times the number of columns -- a product of measured numbers, labelled as such.
Also printed: one batch of simulations with the full 14-s records against the fast records
(``GustLimitState(fast=True)``), the same samples, timed the same way.

For the truck and the car with trailer, one column of the grid (v0 = 80 km/h, alpha_w = 0,
wet; u0 from 8 to 32 m/s every 4 m/s) is built twice in this process, timed the same way:

- baseline, ``share=False``: every point on its own (amplitude-axis direction, secant search
  from c = 0, every point simulated), what a user without the grid structure would run;
- ``share=True``: the column from the largest u0 down, each point starting its secant search at
  its upper neighbour's index, and points below ``SKIP_BELOW`` bounded by monotonicity.

Both use the same per-point seeds.  Printed: CPU time of this process (run it with
``NUMBA_NUM_THREADS=1``; on a shared machine wall time counts the others' load) and limit-state
calls per point, and the ratio.  The default set's total is then a product of measured numbers
(cost per simulated point times points), marked as an estimate: nothing of it is extrapolated
into the ratios.
"""

import dataclasses
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))   # run from a source checkout without installing

from cw_ros.surfaces import dynamic  # noqa: E402
from cw_ros.vehicles.catalogue import default_vehicle_directory, load_catalogue  # noqa: E402


def column(vehicle, mean_speed, settings):
    with tempfile.TemporaryDirectory() as tmp:
        start = time.process_time()   # CPU time (NUMBA_NUM_THREADS=1): robust to other load
        s = dynamic.build_dynamic_surface(vehicle, Path(tmp) / "s.npz", mean_speed,
                                          np.array([80.0, 90.0]) / 3.6, np.array([0.0, 0.1]),
                                          ("wet",), settings, seed=1)
        return time.process_time() - start, s


def project(name, n_columns):
    from cw_ros.surfaces.limit_state import GustLimitState
    from cw_ros.vehicles.ranking import load_model
    vehicle = load_catalogue(default_vehicle_directory(), [name])[name]
    preset = dynamic.preset_for(vehicle, "default")
    u0, v0, alpha = preset["mean_speed"], preset["vehicle_speed"], preset["wind_angle"]
    conditions = preset["conditions"]
    if vehicle.kind == "road":
        ls = GustLimitState(load_model(vehicle), 24.0, 80 / 3.6, 0.0, 0.5)
        u = np.random.default_rng(1).standard_normal((64, ls.variables.dim))
        u[:, 0] = np.linspace(-1.0, 4.0, 64)
        x = ls.variables.to_physical(u)
        ls(x[:2])
        ls.modes(x[:2])                           # compiled before timing
        # CPU time of this process (run with NUMBA_NUM_THREADS=1): on a shared machine the
        # wall time also counts the other users' load
        t0 = time.process_time()
        ls.modes(x, fast=False)
        t1 = time.process_time()
        ls(x)
        t2 = time.process_time()
        print(f"{name}: 64 samples (u0 24, 80 km/h, wet, A from -1 to 4 sigma), CPU time: full "
              f"records {(t1 - t0) / 64 * 1e3:.1f} ms/sim, fast {(t2 - t1) / 64 * 1e3:.1f} "
              f"ms/sim, x{(t1 - t0) / (t2 - t1):.2f}")
    n_all = v0.size * alpha.size * len(conditions)
    rng = np.random.default_rng(2015)
    picks = rng.choice(n_all, size=n_columns, replace=False)
    walls, calls = [], []
    for k in picks:
        iv, rest = divmod(int(k), alpha.size * len(conditions))
        ia, ic = divmod(rest, len(conditions))
        with tempfile.TemporaryDirectory() as tmp:
            start, cpu = time.perf_counter(), time.process_time()
            # the second angle inside [-90, 90] deg: below a positive one
            twin = [-1e-3, 0.0] if alpha[ia] > 0.0 else [0.0, 1e-3]
            s = dynamic.build_dynamic_surface(vehicle, Path(tmp) / "s.npz", u0,
                                              v0[[iv, iv]] + [0.0, 0.1], alpha[[ia, ia]]
                                              + twin, (conditions[ic],),
                                              preset["settings"], seed=1, workers=1)
            # 4 columns (2 v0 x 2 alpha_w, nearly the same): report per column
            walls.append((time.process_time() - cpu) / 4)
            calls.append(s.metadata["samples"]["limit_state_calls"] / 4)
        print(f"  column v0 {v0[iv] * 3.6:.0f} km/h, alpha_w {np.degrees(alpha[ia]):.0f} deg, "
              f"{conditions[ic]}: CPU {walls[-1]:.1f} s, wall "
              f"{(time.perf_counter() - start) / 4:.1f} s, {calls[-1]:.0f} calls, "
              f"{walls[-1] / max(calls[-1], 1) * 1e3:.1f} ms/call, methods "
              f"{s.metadata['methods_used']}", flush=True)
    per = float(np.mean(walls))
    print(f"{name}: default grid {u0.size} u0 x {v0.size} v0 x {alpha.size} alpha_w x "
          f"{len(conditions)} = {u0.size * n_all} points in {n_all} columns; measured CPU "
          f"{per:.1f} s/column ({np.mean(calls):.0f} calls) over {len(walls)} x 4 columns, 1 "
          f"thread; projection (product, not measured): {n_all} x {per:.1f} s = "
          f"{n_all * per / 3600:.2f} h on one core, {n_all * per / 7200:.2f} h on two "
          "(columns are independent: two workers)")


def one_column(vehicle, u0, v0, alpha, condition, index, settings, folder):
    """CPU time, limit-state calls and records of one column built alone (``_column``)."""
    job = (str(vehicle.path), vehicle.vehicle_class, list(map(float, u0)), float(v0),
           float(alpha), condition, index, 1, dataclasses.asdict(settings), 0.05,
           str(Path(folder) / f"c{index}.json"), None, 0)
    start = time.process_time()
    dynamic._column(job)
    cpu = time.process_time() - start
    points = json.loads(Path(job[10]).read_text())["points"]
    return cpu, sum(r["n_calls"] for r in points.values()), points


def compare(name, n_columns, against="nearest"):
    """The default settings against the previous ones (module notes)."""
    vehicle = load_catalogue(default_vehicle_directory(), [name])[name]
    preset = dynamic.preset_for(vehicle, "default")
    u0, v0, alpha = preset["mean_speed"], preset["vehicle_speed"], preset["wind_angle"]
    conditions = preset["conditions"]
    new = preset["settings"]
    if against == "ea5e359":   # the default settings of that model version
        old = dataclasses.replace(new, xtol=1e-3, bisect=False, adapt_direction=False)
    elif against == "nearest":
        old = dataclasses.replace(new, adapt_rule="nearest")
    else:
        raise SystemExit(f"--against must be nearest or ea5e359, got {against!r}")
    rng = np.random.default_rng(2015)
    cols = v0.size * alpha.size * len(conditions)
    picks = rng.choice(cols, size=n_columns, replace=False)
    totals = {"old": [0.0, 0], "new": [0.0, 0]}
    with tempfile.TemporaryDirectory() as tmp:
        # compile the kernels before timing
        one_column(vehicle, u0[-3:], v0[2], alpha[6], conditions[0], (99, 0, 0),
                   dataclasses.replace(new, lines=2, max_lines=2), tmp)
        for k in picks:
            iv, rest = divmod(int(k), alpha.size * len(conditions))
            ia, ic = divmod(rest, len(conditions))
            row, band = [], {}
            for label, settings in (("old", old), ("new", new)):
                folder = Path(tmp) / label
                folder.mkdir(exist_ok=True)
                cpu, calls, points = one_column(vehicle, u0, v0[iv], alpha[ia], conditions[ic],
                                                (iv, ia, ic), settings, folder)
                totals[label][0] += cpu
                totals[label][1] += calls
                row.append(f"{label} CPU {cpu:6.1f} s {calls:6d} calls")
                band[label] = {int(k): r for k, r in points.items()}
            print(f"  {name} v0 {v0[iv] * 3.6:3.0f} km/h, alpha_w {np.degrees(alpha[ia]):4.0f} "
                  f"deg, {conditions[ic]}: " + " | ".join(row), flush=True)
            for k in sorted(band["new"], reverse=True):
                a, b = band["old"][k], band["new"][k]
                if 1e-3 <= max(a["pf"], b["pf"]) <= 3e-2:
                    print(f"      u0 {u0[k]:4.0f} m/s: old {a['pf']:.2e} (cov "
                          f"{a['cov'] or 0:.2f}, {a['method']}) | new {b['pf']:.2e} (cov "
                          f"{b['cov'] or 0:.2f}, {b['method']})")
    (c0, n0), (c1, n1) = totals["old"], totals["new"]
    print(f"{name}: {n_columns} columns, CPU old {c0:.1f} s / new {c1:.1f} s = x{c0 / c1:.2f}, "
          f"calls x{n0 / n1:.2f} (1 thread, same columns, same process)")
    print(f"{name}: default grid now {cols} columns; projection (product, not measured): "
          f"{cols} x {c1 / n_columns:.1f} s = {cols * c1 / n_columns / 7200:.2f} h on two cores")


def main():
    if "--compare" in sys.argv:
        i = sys.argv.index("--compare")
        n = int(sys.argv[i + 2]) if len(sys.argv) > i + 2 and sys.argv[i + 2].isdigit() else 2
        against = (sys.argv[sys.argv.index("--against") + 1] if "--against" in sys.argv
                   else "nearest")
        return compare(sys.argv[i + 1], n, against)
    if "--project" in sys.argv:
        i = sys.argv.index("--project")
        n = int(sys.argv[i + 2]) if len(sys.argv) > i + 2 else 2
        return project(sys.argv[i + 1], n)
    quick = "--quick" in sys.argv
    catalogue = load_catalogue(default_vehicle_directory(), ["truck", "car_trailer"])
    mean_speed = np.arange(8.0, 32.0 + 1e-9, 8.0 if quick else 4.0)
    base = dynamic.Settings(lines=10, max_lines=20 if quick else 40, target_cov=0.3,
                            check_points=3)
    default = dynamic.PRESETS["default"]
    n_default = (default["mean_speed"].size * default["vehicle_speed"].size
                 * default["wind_angle"].size * len(default["conditions"]))
    print(f"one column (u0 {mean_speed[0]:g}..{mean_speed[-1]:g} m/s, {mean_speed.size} points) "
          "x 2 v0 x 2 alpha_w, wet; settings " + str(dataclasses.asdict(base)))
    # warm the numba caches so neither run pays compilation
    dynamic.build_dynamic_surface(catalogue["truck"], Path(tempfile.mkdtemp()) / "w.npz",
                                  np.array([20.0, 24.0]), np.array([80.0, 90.0]) / 3.6,
                                  np.array([0.0, 0.1]), ("wet",),
                                  dataclasses.replace(base, lines=2, max_lines=2), seed=1)
    for name in ("truck", "car_trailer"):
        results = {}
        for share in (False, True):
            wall, s = column(catalogue[name], mean_speed, dataclasses.replace(base, share=share))
            n = s.probability_table.size
            results[share] = (wall, s.metadata["samples"]["limit_state_calls"], n, s)
        (w0, c0, n, s0), (w1, c1, _, s1) = results[False], results[True]
        print(f"\n{name}: {n} grid points")
        print(f"  baseline (no sharing): {w0 / n:6.2f} s/point  {c0 / n:7.1f} calls/point  "
              f"({w0 / c0 * 1e3:.1f} ms/call)")
        print(f"  shared along u0:       {w1 / n:6.2f} s/point  {c1 / n:7.1f} calls/point  "
              f"methods {s1.metadata['methods_used']}")
        print(f"  saving: time x{w0 / w1:.2f}, calls x{c0 / c1:.2f}")
        print("  P_G (baseline / shared) at v0 80 km/h, alpha_w 0: "
              + "  ".join(f"{u:g}: {a:.1e}/{b:.1e}" for u, a, b in zip(
                  mean_speed, s0.probability_table[:, 0, 0, 0],
                  s1.probability_table[:, 0, 0, 0])))
        print(f"  default set (estimate, not measured): {n_default} points x {w1 / n:.2f} s "
              f"= {n_default * w1 / n / 3600:.1f} h for this class on this machine")


if __name__ == "__main__":
    main()
