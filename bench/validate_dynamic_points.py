"""Validation of the dynamic surface estimates near the warning levels by crude Monte Carlo.

Run: NUMBA_NUM_THREADS=1 nice -n 10 .venv/bin/python bench/validate_dynamic_points.py \
         [--classes car van ...] [--columns 1|2] [--curves] [--cov 0.1] \
         [--max-samples 50000] \
         [--out out/validate] [--table] [--replicates N]
     ... validate_dynamic_points.py --check-lines train 160 30 straight 20 300

For each class, whole columns of the **default** preset (all u0 at one ``(v0, alpha_w,
condition)``) are built with the default settings and the build's seed through the build's own
code path (``dynamic._column``, as ``bench_surface_build.one_column``).  The columns are fixed by
a rule stated before any result was seen (``COLUMNS``): a typical speed (80 km/h on the road,
160 km/h for the train), the wind perpendicular to the road or track (``alpha_w`` 0), on a wet
road (the dissertation's warning case, figures 7.11-7.19) or straight track; the second column
(``--columns 2``) is ``alpha_w`` 30 deg on a dry road (the truck's worst angle, figure 7.14).
``--curves``: the train on the R = 2000 m curve instead, each side where it is adverse.

From each column the points whose estimate lies in ``BAND`` (1e-3 to 3e-2, the band that sets
the warning levels) are chosen by a rule too: the one nearest 1e-2 and the one nearest 2e-3
on a log scale (``pick_points``; one point where only one lies in the band).  Each is then
estimated by **crude Monte Carlo** (``cw_ros.reliability.monte_carlo``, eq. 5.12-5.14) on the
same limit state (``dynamic.make_limit_state``: the same ``GustLimitState`` or
``RailGustLimitState`` with the same fast records), with ``(1 - p) / (p cov^2)`` samples for
the build's ``p`` (at most ``--max-samples``), in seeded chunks of ``CHUNK`` samples (so an
interrupted run continues; the seeds are independent of the build's).

Printed per point: class, ``(u0, v0, alpha_w, condition)``, the build's method, estimate, cov
and 95 % interval (lognormal from its cov, ``result.lognormal_ci``), crude Monte Carlo's
estimate and its Wilson 95 % interval, the calls of each, the ratio build / MC and a z-score on
``ln P``: ``(ln p_build - ln p_MC) / sqrt(s_build^2 + s_MC^2)``, ``s^2 = ln(1 + cov^2)`` (the
lognormal spread of each estimator; binomial cov for MC).  Results are kept in
``<out>/results_<class>.json`` (and the columns' progress files in ``<out>/columns/``), so
``--table`` reprints them without simulating, and two runs on other classes can share ``<out>``.

``--replicates N``: at each stored point, the build's estimate repeated with N other seeds
(``replicate``; no Monte Carlo): their mean against crude Monte Carlo tells a biased estimator
from an unlucky draw.  Results (13 points, 7 classes): ``docs/engineer.md``, *Known limits of
the dynamic estimates*.
"""

import argparse
import dataclasses
import json
import math
import sys
import time
import zlib
from pathlib import Path

import numpy as np
from scipy import stats

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))   # run from a source checkout without installing

from cw_ros.files import write_atomic  # noqa: E402
from cw_ros.reliability.monte_carlo import monte_carlo  # noqa: E402
from cw_ros.reliability.result import lognormal_ci  # noqa: E402
from cw_ros.surfaces import dynamic  # noqa: E402
from cw_ros.surfaces.build import DEFAULT_SEED  # noqa: E402
from cw_ros.vehicles.catalogue import default_vehicle_directory, load_catalogue  # noqa: E402

CLASSES = ("car", "van", "bus", "truck", "car_trailer", "car_light_trailer", "train")
BAND = (1e-3, 3e-2)
TARGETS = (1e-2, 2e-3)     # the points picked per column: nearest each on a log scale
CHUNK = 2500               # MC samples per seeded chunk (one progress record each)
MC_SEED = 8191             # first entry of the MC seed sequences (the build uses DEFAULT_SEED)
ROUGHNESS = 0.05           # z0 of the default build (cw_ros.batch.generate)
# the columns, fixed before any result: (v0 km/h, alpha_w deg, condition) per kind
COLUMNS = {"road": [(80.0, 0.0, "wet"), (80.0, 30.0, "dry")],
           "rail": [(160.0, 0.0, "straight"), (160.0, 30.0, "straight")],
           # --curves (fixed before any result, after the outer side's bug of model 0.1): the
           # R = 2000 m curve with each side where it is the adverse one, cant deficiency
           # (160 km/h, a_y = +0.33 m/s^2, wind from the inner side) and cant excess (80 km/h,
           # a_y = -0.41 m/s^2, wind from the outer side)
           "rail_curve": [(160.0, 0.0, "curve_inner"), (80.0, 0.0, "curve_outer")]}


def column_index(preset, v0_kmh, alpha_deg, condition):
    """Indices (i_v, i_a, i_c) of a column of the preset's grid (exact grid values only)."""
    iv = int(np.flatnonzero(np.isclose(preset["vehicle_speed"] * 3.6, v0_kmh))[0])
    ia = int(np.flatnonzero(np.isclose(np.degrees(preset["wind_angle"]), alpha_deg))[0])
    return iv, ia, tuple(preset["conditions"]).index(condition)


def build_column(vehicle, preset, index, folder):
    """One whole column built alone, as the build does (``dynamic._column``, build's seed).

    Returns ``(points, cpu_s)``: the column's records by u0 index (``cpu_s`` is None when the
    progress file of an earlier run already held the whole column).
    """
    iv, ia, ic = index
    u0 = preset["mean_speed"]
    path = Path(folder) / f"{vehicle.vehicle_class}_v{iv}_a{ia}_c{ic}.json"
    job = (str(vehicle.path), vehicle.vehicle_class, list(map(float, u0)),
           float(preset["vehicle_speed"][iv]), float(preset["wind_angle"][ia]),
           preset["conditions"][ic], index, DEFAULT_SEED,
           dataclasses.asdict(preset["settings"]), ROUGHNESS, str(path), None, 0)
    done = path.exists() and len(json.loads(path.read_text())["points"]) == u0.size
    start = time.process_time()
    dynamic._column(job)   # continues from its progress file, if any
    cpu = None if done else time.process_time() - start
    points = json.loads(path.read_text())["points"]
    return {int(k): v for k, v in points.items()}, cpu


def pick_points(points, band=BAND, targets=TARGETS):
    """u0 indices of the points nearest each target (log scale) among those inside ``band``.

    Only simulated points count (not ``monotone bound`` ones, which repeat a neighbour).
    """
    inside = [i for i, r in points.items()
              if band[0] <= r["pf"] <= band[1] and "monotone bound" not in r["method"]]
    picked = []
    for t in targets:
        rest = [i for i in inside if i not in picked]
        if rest:
            picked.append(min(rest, key=lambda i: (abs(math.log(points[i]["pf"] / t)), i)))
    return sorted(picked, reverse=True)


def _model(vehicle):
    from cw_ros.vehicles.rail_vehicle import RailVehicle
    from cw_ros.vehicles.ranking import load_model
    return RailVehicle.from_vehicle(vehicle) if vehicle.kind == "rail" else load_model(vehicle)


def crude_mc(vehicle, model, preset, index, iu, n, store, key):
    """Crude Monte Carlo at one grid point in seeded chunks; the record (kept in ``store``)."""
    iv, ia, ic = index
    settings = preset["settings"]
    ls = dynamic.make_limit_state(vehicle.kind, model, preset["mean_speed"][iu],
                                  preset["vehicle_speed"][iv], preset["wind_angle"][ia],
                                  preset["conditions"][ic], ROUGHNESS, settings)
    rec = store["points"].setdefault(key, {"chunks": [], "failures": [], "cpu_s": 0.0})
    seq = np.random.SeedSequence([MC_SEED, zlib.crc32(vehicle.vehicle_class.encode()),
                                  iv, ia, ic, iu])
    seeds = seq.spawn(math.ceil(n / CHUNK))
    while len(rec["chunks"]) * CHUNK < n:
        k = len(rec["chunks"])
        start = time.process_time()
        r = monte_carlo(ls, ls.variables, CHUNK, np.random.default_rng(seeds[k]),
                        chunk_size=500, return_samples=True)
        rec["cpu_s"] += time.process_time() - start
        rec["chunks"].append([CHUNK, int(r.details["n_failures"]), int(r.n_calls)])
        # the failing samples in physical units (A m/s, T s, coefficient normals), for the
        # diagnosis of a disagreement
        rec["failures"] += r.samples[r.g_values <= 0.0].tolist()
        save(store)
    return rec


def replicate(vehicle, model, preset, index, iu, points, n, seed):
    """``n`` more estimates of the point by the build's method, each with its own seed.

    As the column does it (``dynamic.estimate_point`` with the column's upper neighbour's
    record, hence its direction and index), but without the neighbour's per-line roots (those
    belong to the column seed's lines).  Their mean, against crude Monte Carlo, separates an
    unlucky draw from a biased estimator.
    """
    iv, ia, ic = index
    settings = preset["settings"]
    up = points.get(iu + 1)
    neighbour = None if up is None else dict(up, roots=None)
    out = []
    for r in range(n):
        ls = dynamic.make_limit_state(vehicle.kind, model, preset["mean_speed"][iu],
                                      preset["vehicle_speed"][iv], preset["wind_angle"][ia],
                                      preset["conditions"][ic], ROUGHNESS, settings)
        rng = np.random.default_rng(np.random.SeedSequence(
            [seed, zlib.crc32(vehicle.vehicle_class.encode()), iv, ia, ic, iu, r]))
        rec = dynamic.estimate_point(ls, rng, settings, neighbour)
        out.append({k: rec[k] for k in ("pf", "cov", "method", "lines", "n_calls",
                                        "multiple_crossings", "direction_source")})
    return out


def save(store):
    path = Path(store["path"])
    write_atomic(path, lambda fh: json.dump({k: v for k, v in store.items() if k != "path"},
                                            fh, sort_keys=True), binary=False)


def summary(build, mc, confidence=0.95):
    """The row's numbers: build and MC estimates, intervals, ratio and z on ln P."""
    n = sum(c[0] for c in mc["chunks"])
    k = sum(c[1] for c in mc["chunks"])
    calls = sum(c[2] for c in mc["chunks"])
    p_mc = k / n
    cov_mc = math.sqrt((1.0 - p_mc) / (n * p_mc)) if k else math.inf
    wilson = stats.binomtest(k, n).proportion_ci(confidence, method="wilson")
    p_b, cov_b = build["pf"], build["cov"] if build["cov"] is not None else math.inf
    ci_b = lognormal_ci(p_b, cov_b, confidence)
    s2 = math.log1p(cov_b ** 2) + math.log1p(cov_mc ** 2)
    z = (math.log(p_b / p_mc) / math.sqrt(s2)) if k and p_b > 0 and math.isfinite(s2) \
        else math.nan
    return {"p_build": p_b, "cov_build": cov_b, "ci_build": ci_b, "calls_build":
            build["n_calls"], "p_mc": p_mc, "cov_mc": cov_mc, "ci_mc": (float(wilson.low),
                                                                          float(wilson.high)),
            "n_mc": n, "k_mc": k, "calls_mc": calls, "ratio": p_b / p_mc if k else math.inf,
            "z": z, "inside": bool(wilson.low <= p_b <= wilson.high),
            "overlap": bool(ci_b[0] <= wilson.high and wilson.low <= ci_b[1])}


def stored(folder, classes):
    """The rows of every class's results file in ``folder``."""
    rows = {}
    for name in classes:
        path = Path(folder) / f"results_{name}.json"
        if path.exists():
            rows.update(json.loads(path.read_text())["rows"])
    return {"rows": rows}


def replicates_z(row):
    """z of the replicates' mean against crude MC (both standard errors)."""
    p = np.array([r["pf"] for r in row["replicates"]])
    s = row["summary"]
    return (p.mean() - s["p_mc"]) / math.sqrt(p.var(ddof=1) / p.size
                                              + (s["p_mc"] * s["cov_mc"]) ** 2)


def check_lines(name, v0_kmh, alpha_deg, condition, u0, n, n_grid=65):
    """The build's per-line crossings against a fine scan, and its stopping rule, at a point.

    ``n`` lines along the amplitude axis: each line's probability as line sampling computes
    it in the build (secant search, ``check_points`` check, all roots where it flags a
    second crossing) against the failing stretches found on ``n_grid`` points of every line
    (``roots="all"``), paired; then the build's stopping rule (batches of ``lines`` until the
    cov is at most ``target_cov``, at most ``max_lines``) replayed on resamples of the same
    line probabilities (no new calls): its mean against the pool's.
    """
    import importlib
    lsm = importlib.import_module("cw_ros.reliability.line_sampling")
    from cw_ros.reliability.variables import limit_state_in_standard_space
    vehicle = load_catalogue(default_vehicle_directory(), [name])[name]
    preset = dynamic.preset_for(vehicle, "default")
    st = preset["settings"]
    ls = dynamic.make_limit_state(vehicle.kind, _model(vehicle), u0, v0_kmh / 3.6,
                                  math.radians(alpha_deg), condition, ROUGHNESS, st)
    d = ls.variables.dim
    a = np.eye(d)[0]
    G = limit_state_in_standard_space(ls, ls.variables)
    u = np.random.default_rng(99).standard_normal((n, d))
    up = u - np.outer(u @ a, a)

    def F(lines, c):
        return G(up[lines] + np.multiply.outer(c, a))

    p1, root, _, _, beyond, never, always = lsm._single_roots(F, n, 0.0, 0.0, 8.0, st.xtol,
                                                              20)
    multi = np.flatnonzero(lsm._multiple_crossings(F, n, root, beyond, never, always, 8.0,
                                                   st.check_points, st.xtol))
    pb = p1.copy()
    if multi.size:
        pb[multi] = lsm._all_roots(lambda j, c: F(multi[j], c), multi.size, 8.0, 17,
                                   st.xtol)[0]
    pf = lsm._all_roots(F, n, 8.0, n_grid, 1e-3)[0]
    diff = pf - pb
    print(f"{name} u0 {u0:g}, {v0_kmh:g} km/h, {alpha_deg:g} deg, {condition}: {n} lines "
          f"along the axis: build's roots {pb.mean():.3e} (cov "
          f"{pb.std(ddof=1) / math.sqrt(n) / pb.mean():.2f}), {n_grid}-point scan "
          f"{pf.mean():.3e}, paired difference {diff.mean():.1e} +- "
          f"{diff.std(ddof=1) / math.sqrt(n):.1e}, second crossings flagged {multi.size}, "
          f"{ls.n_calls} calls")
    rng = np.random.default_rng(5)
    est = []
    for _ in range(20000):
        p = np.empty(0)
        while p.size < st.max_lines:
            p = np.r_[p, rng.choice(pb, st.lines)]
            if p.std(ddof=1) / math.sqrt(p.size) <= st.target_cov * p.mean():
                break
        est.append(p.mean())
    print(f"  stopping rule replayed on resampled lines: mean {np.mean(est):.3e}, ratio to "
          f"the pool {np.mean(est) / pb.mean():.3f}")


def replicates_line(row):
    """Mean of the replicate estimates (standard error) against crude MC's estimate."""
    reps = row.get("replicates", [])
    p = np.array([r["pf"] for r in reps])
    s = row["summary"]
    methods = sorted({r["method"] for r in reps})
    return (f"{row['class']:<18} u0 {row['u0']:4.0f} a_w {row['alpha']:3.0f}: {p.size} "
            f"replicates mean {p.mean():.2e} "
            f"+- {p.std(ddof=1) / math.sqrt(p.size):.1e} (min {p.min():.1e}, max {p.max():.1e}, "
            f"{np.count_nonzero(p < s['p_mc'])} below MC; methods {', '.join(methods)}; "
            f"{np.mean([r['n_calls'] for r in reps]):.0f} calls) | MC {s['p_mc']:.2e} "
            f"+- {s['p_mc'] * s['cov_mc']:.1e} | ratio {p.mean() / s['p_mc']:.2f}")


def table(store):
    head = (f"{'class':<18} {'u0':>4} {'v0':>4} {'a_w':>4} {'cond':<8} {'method':<18} "
            f"{'P build':>8} {'cov':>5} {'95 % interval':>19} {'calls':>6} | {'P MC':>8} "
            f"{'Wilson 95 %':>19} {'k/N':>11} | {'ratio':>5} {'z':>5}")
    lines = [head, "-" * len(head)]
    for key, row in sorted(store["rows"].items(), key=lambda kv: (
            CLASSES.index(kv[1]["class"]), kv[1]["column"], -kv[1]["u0"])):
        s = row["summary"]
        lines.append(
            f"{row['class']:<18} {row['u0']:4.0f} {row['v0']:4.0f} {row['alpha']:4.0f} "
            f"{row['condition']:<8} {row['method'][:18]:<18} {s['p_build']:8.2e} "
            f"{s['cov_build']:5.2f} [{s['ci_build'][0]:8.2e},{s['ci_build'][1]:8.2e}] "
            f"{s['calls_build']:6d} | {s['p_mc']:8.2e} [{s['ci_mc'][0]:8.2e},"
            f"{s['ci_mc'][1]:8.2e}] {s['k_mc']:4d}/{s['n_mc']:<6d} | {s['ratio']:5.2f} "
            f"{s['z']:5.1f}")
    rows = list(store["rows"].values())
    if rows:
        z = [r["summary"]["z"] for r in rows]
        lr = [math.log(r["summary"]["ratio"]) for r in rows]
        lines.append(f"{len(rows)} points: geometric-mean ratio {math.exp(np.mean(lr)):.2f}, "
                     f"pooled z (sum z / sqrt n) {np.sum(z) / math.sqrt(len(z)):.1f}, "
                     f"intervals overlapping {sum(r['summary']['overlap'] for r in rows)}")
    reps = [replicates_line(row) for _, row in sorted(store["rows"].items())
            if row.get("replicates")]
    if reps:
        z = [replicates_z(row) for row in rows if row.get("replicates")]
        lines += ["", "the build's method repeated with other seeds (--replicates):"] + reps
        lines.append(f"pooled z of the replicate means {np.sum(z) / math.sqrt(len(z)):.1f}")
    return "\n".join(lines)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--classes", nargs="+", default=list(CLASSES), choices=CLASSES)
    p.add_argument("--columns", type=int, default=1, choices=(1, 2))
    p.add_argument("--curves", action="store_true",
                   help="rail: the curve columns (COLUMNS['rail_curve']) instead of straight")
    p.add_argument("--cov", type=float, default=0.1, help="crude MC target cov (default 0.1)")
    p.add_argument("--max-samples", type=int, default=50_000)
    p.add_argument("--out", type=Path, default=ROOT / "out" / "validate")
    p.add_argument("--table", action="store_true", help="print the stored results only")
    p.add_argument("--replicates", type=int, default=0,
                   help="with this many more seeds, repeat the build's estimate at each "
                        "stored point (the estimator's mean against crude MC)")
    p.add_argument("--check-lines", nargs=6, metavar=("CLASS", "V0_KMH", "ALPHA_DEG", "COND",
                                                      "U0", "N"),
                   help="the per-line roots and the stopping rule at one point "
                        "(check_lines), e.g. train 160 30 straight 20 300")
    args = p.parse_args(argv)
    if args.check_lines:
        c, v, a, cond, u, n = args.check_lines
        return check_lines(c, float(v), float(a), cond, float(u), int(n))
    args.out.mkdir(parents=True, exist_ok=True)
    if args.table:
        return print(table(stored(args.out, args.classes)))
    (args.out / "columns").mkdir(exist_ok=True)
    catalogue = load_catalogue(default_vehicle_directory(), args.classes)
    for name in args.classes:
        vehicle = catalogue[name]
        path = args.out / f"results_{name}.json"
        store = json.loads(path.read_text()) if path.exists() else {"points": {}, "rows": {}}
        store["path"] = str(path)
        preset = dynamic.preset_for(vehicle, "default")
        model = _model(vehicle)
        kind = "rail_curve" if args.curves and vehicle.kind == "rail" else vehicle.kind
        for col, spec in enumerate(COLUMNS[kind][:args.columns]):
            index = column_index(preset, *spec)
            points, cpu = build_column(vehicle, preset, index, args.out / "columns")
            calls = sum(r["n_calls"] for r in points.values())
            print(f"{name} column {spec}: " + (f"CPU {cpu:.0f} s, " if cpu else "")
                  + f"{calls} calls; P_G by u0: " + " ".join(
                      f"{preset['mean_speed'][i]:g}:{points[i]['pf']:.1e}"
                      for i in sorted(points) if 1e-6 < points[i]["pf"] < 1.0), flush=True)
            for iu in pick_points(points):
                b = points[iu]
                key = f"{name}/{index}/{iu}"
                if args.replicates:
                    if key not in store["rows"]:
                        continue
                    row = store["rows"][key]
                    reps = row.setdefault("replicates", [])
                    if len(reps) < args.replicates:
                        reps += replicate(vehicle, model, preset, index, iu, points,
                                          args.replicates - len(reps), MC_SEED + 1 + len(reps))
                        save(store)
                    print(replicates_line(row), flush=True)
                    continue
                n = min(args.max_samples,
                        math.ceil((1.0 - b["pf"]) / (b["pf"] * args.cov ** 2) / CHUNK) * CHUNK)
                mc = crude_mc(vehicle, model, preset, index, iu, n, store, key)
                store["rows"][key] = {
                    **{k: v for k, v in store["rows"].get(key, {}).items()
                       if k == "replicates"},
                    "class": name, "column": col, "u0": float(preset["mean_speed"][iu]),
                    "v0": spec[0], "alpha": spec[1], "condition": spec[2],
                    "method": b["method"], "lines": b["lines"],
                    "direction_source": b["direction_source"],
                    "multiple_crossings": b["multiple_crossings"],
                    "summary": summary(b, mc), "mc_cpu_s": mc["cpu_s"]}
                save(store)
                s = store["rows"][key]["summary"]
                print(f"  u0 {preset['mean_speed'][iu]:g}: build {b['method']} {s['p_build']:.2e}"
                      f" (cov {s['cov_build']:.2f}, {b['n_calls']} calls) | MC {s['p_mc']:.2e} "
                      f"({s['k_mc']}/{s['n_mc']}, CPU {mc['cpu_s']:.0f} s) | ratio "
                      f"{s['ratio']:.2f}, z {s['z']:.1f}", flush=True)
    print(table(stored(args.out, args.classes)))


if __name__ == "__main__":
    main()
