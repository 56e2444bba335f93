"""``crosswind surfaces build|show``: build P_G surfaces from a vehicle model, inspect a file.

``build --model quasi-static [--vehicles DIR] [--classes ...] [--out DIR] [--samples N]
[--seed S]`` writes ``<out>/<class>.npz`` for each class (atomically); the grid options exist so
that a test can build a tiny surface.  ``build --model dynamic [--classes ...] [--preset ci|default]
[--workers N] [--seed S] [--acceleration A]`` builds road classes and the train (straight track
and the R = 2000 m curve, wind from either side) by simulation (``cw_ros.surfaces.dynamic``) on
the preset's grid and settings, resumable from ``<out>/<class>.npz.progress/`` (removed once the
surface is written) and the same for any ``--workers``.  ``show FILE`` prints the axes (u0 in
m/s, v0 in km/h, alpha_w in degrees), the metadata and a small table of P_G.
"""

import json
import math
import time
from pathlib import Path

import numpy as np

from cw_ros.surfaces import PROBABILITY_FLOOR
from cw_ros.surfaces import build as surface_build
from cw_ros.surfaces.io import load_surface, save_surface
from cw_ros.vehicles.catalogue import CLASS_NAMES, default_vehicle_directory, load_catalogue

ROAD_CLASSES = ("car", "van", "bus", "truck", "car_trailer", "car_light_trailer")
SHOW_LEVELS = (5e-3, 2e-2)   # conservative and safety levels of section 7.4.2


def _positive_float(text):
    value = float(text)
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f"must be finite and > 0, got {text!r}")
    return value


def register(subparsers):
    """Add the ``surfaces`` group to the ``crosswind`` parser."""
    parser = subparsers.add_parser("surfaces", help="build or inspect P_G surfaces")
    sub = parser.add_subparsers(dest="surfaces_command", metavar="ACTION")

    b = sub.add_parser("build", help="build surfaces for vehicle classes")
    b.add_argument("--model", default="quasi-static",
                   choices=sorted(surface_build.MODELS) + ["dynamic"])
    b.add_argument("--preset", choices=("ci", "default"), default="default",
                   help="dynamic model: grid and method settings (ci: a coarse grid with few "
                        "samples, for tests)")
    b.add_argument("--acceleration", type=float, default=0.0,
                   help="dynamic model, rail: the train's acceleration a_c in m/s^2 from the "
                        "gust's onset (section 6.1.1: +1, or -1 for braking; default 0)")
    b.add_argument("--turbulence", action="store_true",
                   help="dynamic model: the constrained gust on NONAR turbulence (eq. 2.59) in "
                        "place of the 1-cos gust")
    b.add_argument("--workers", type=int, default=1,
                   help="dynamic model: worker processes (the result does not depend on it)")
    b.add_argument("--vehicles", type=Path, default=None,
                   help="folder of <class>.yaml files (default: config/vehicles)")
    b.add_argument("--classes", nargs="+", choices=CLASS_NAMES, default=list(ROAD_CLASSES),
                   help="classes to build (default: the six road classes)")
    b.add_argument("--out", type=Path, default=Path("config/surfaces"),
                   help="output folder (default: config/surfaces)")
    b.add_argument("--samples", type=int, default=surface_build.DEFAULT_SAMPLES,
                   help="coefficient samples per class")
    b.add_argument("--seed", type=int, default=surface_build.DEFAULT_SEED)
    b.add_argument("--confidence", type=float, default=surface_build.DEFAULT_CONFIDENCE,
                   help="confidence level of the upper bound")
    b.add_argument("--roughness-length", type=_positive_float, default=None,
                   help="z0 in m defining u0 (default 0.05)")
    b.add_argument("--mean-speed-step", type=_positive_float, default=2.0,
                   help="u0 grid step in m/s (grid 2..50 m/s)")
    b.add_argument("--mean-speed-max", type=_positive_float, default=50.0)
    b.add_argument("--vehicle-speed-step-kmh", type=_positive_float, default=10.0,
                   help="v0 grid step in km/h (grid 0..max)")
    b.add_argument("--vehicle-speed-max-kmh", type=_positive_float, default=None,
                   help="top of the v0 grid in km/h (default 130 road, 300 rail)")
    b.add_argument("--wind-angle-step-deg", type=_positive_float, default=15.0,
                   help="alpha_w grid step in degrees (grid -90..90)")
    b.add_argument("--gust-model", type=Path, default=None, metavar="MODEL.json",
                   help="site gust model (crosswind site calibrate) in place of the "
                        "half-normal gust amplitudes of eq. 2.74")
    b.add_argument("--float64", action="store_true",
                   help="store probabilities as float64 (default float32, smaller files)")
    b.set_defaults(func=run_build)

    s = sub.add_parser("show", help="print a surface file's axes, metadata and a table")
    s.add_argument("file", type=Path)
    s.add_argument("--condition", default=None, help="condition to tabulate (default: all)")
    s.set_defaults(func=run_show)
    parser.set_defaults(func=lambda args: (parser.print_help(), 2)[1])


def _grid(start, stop, step):
    n = int(math.floor((stop - start) / step + 1e-9))
    return start + step * np.arange(n + 1)


def run_build(args):
    """Build and write the surfaces; returns the exit status."""
    if args.samples < 2:
        raise ValueError(f"--samples must be >= 2, got {args.samples}")
    directory = args.vehicles or default_vehicle_directory()
    catalogue = load_catalogue(directory, args.classes)
    args.out.mkdir(parents=True, exist_ok=True)
    if args.model == "dynamic":
        return _run_dynamic(args, catalogue)
    mean_speed = _grid(2.0, args.mean_speed_max, args.mean_speed_step)
    wind_angle = np.deg2rad(_grid(-90.0, 90.0, args.wind_angle_step_deg))
    options = dict(mean_speed=mean_speed, wind_angle=wind_angle, n_samples=args.samples,
                   seed=args.seed, confidence_level=args.confidence)
    if args.roughness_length is not None:
        options["roughness_length"] = args.roughness_length
    if args.gust_model is not None:
        from cw_ros.wind.site_calibration import load_site_model
        options["gust_model"] = load_site_model(args.gust_model)
    dtype = np.float64 if args.float64 else np.float32
    for name, vehicle in catalogue.items():
        top = args.vehicle_speed_max_kmh or (300.0 if vehicle.kind == "rail" else 130.0)
        vehicle_speed = _grid(0.0, top, args.vehicle_speed_step_kmh) / 3.6
        if mean_speed.size < 2 or vehicle_speed.size < 2 or wind_angle.size < 2:
            raise ValueError("the grid needs at least 2 values on every axis")
        start = time.perf_counter()
        surface = surface_build.build_surface(args.model, vehicle, vehicle_speed=vehicle_speed,
                                              **options)
        path = args.out / f"{name}.npz"
        save_surface(surface, path, probability_dtype=dtype)
        mono = surface.metadata["monotone_enforced"]
        print(f"{name:18s} -> {path}  {time.perf_counter() - start:6.1f} s  "
              f"max SE {surface.metadata['max_standard_error']:.2g}  "
              f"monotone fixes {mono.get('cells', 0)}")
    return 0


def _run_dynamic(args, catalogue):
    """``--model dynamic``: one surface per road class by simulation."""
    import shutil

    from cw_ros.surfaces import dynamic

    if args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    import dataclasses

    road = [n for n, v in catalogue.items() if v.kind == "road"]
    if args.acceleration != 0.0 and road:
        raise ValueError(f"--acceleration: rail only (section 6.1.1), got {', '.join(road)}")
    gust_model = ""
    if args.gust_model is not None:
        from cw_ros.wind.site_calibration import load_site_model
        # checked, then carried as its canonical JSON text (the build's key, the metadata)
        gust_model = json.dumps(load_site_model(args.gust_model).to_json(), sort_keys=True,
                                allow_nan=False)
    dtype = np.float64 if args.float64 else np.float32
    for name, vehicle in catalogue.items():
        preset = dynamic.preset_for(vehicle, args.preset)
        settings = dataclasses.replace(preset["settings"], acceleration=args.acceleration,
                                       gust_model=gust_model, turbulence=args.turbulence)
        start = time.perf_counter()
        path = args.out / f"{name}.npz"
        surface = dynamic.build_dynamic_surface(
            vehicle, path, preset["mean_speed"], preset["vehicle_speed"], preset["wind_angle"],
            preset["conditions"], settings, seed=args.seed,
            roughness_length=args.roughness_length or 0.05, workers=args.workers,
            preset=args.preset)
        save_surface(surface, path, probability_dtype=dtype)
        shutil.rmtree(str(path) + ".progress", ignore_errors=True)
        meta = surface.metadata
        print(f"{name:18s} -> {path}  {time.perf_counter() - start:6.1f} s  "
              f"calls {meta['samples']['limit_state_calls']}  max cov {meta['max_cov']:.2g}  "
              f"methods {meta['methods_used']}")
    return 0


def _fmt_p(p):
    if p >= 1.0:
        return "1"
    if p <= PROBABILITY_FLOOR * (1.0 + 1e-6):
        return "<=1e-12"     # at the floor of the log interpolation
    return f"{p:7.1e}"


def run_show(args):
    """Print a surface file; returns the exit status."""
    s = load_surface(args.file)
    print(f"{args.file}: vehicle class {s.vehicle_class}, conditions {', '.join(s.conditions)}")
    print(f"  u0 (m/s, 10-min mean at {s.metadata['reference_height']:g} m, "
          f"z0 {s.metadata['roughness_length']:g} m): "
          + " ".join(f"{x:g}" for x in s.mean_speed))
    print("  v0 (km/h): " + " ".join(f"{x * 3.6:.0f}" for x in s.vehicle_speed))
    print("  alpha_w (deg): " + " ".join(f"{math.degrees(x):.0f}" for x in s.wind_angle))
    print("  metadata:")
    shown = {k: v for k, v in s.metadata.items() if k != "parameters"}
    for line in json.dumps(shown, indent=2, sort_keys=True).splitlines():
        print("    " + line)
    if "parameters" in s.metadata:
        print("    parameters: " + ", ".join(sorted(s.metadata["parameters"])))
    conditions = s.conditions if args.condition is None else (args.condition,)
    speeds_kmh = [v for v in (30.0, 60.0, 80.0, 100.0)
                  if s.vehicle_speed[0] <= v / 3.6 <= s.vehicle_speed[-1]]
    for cond in conditions:
        s.condition_index(cond)
        print(f"\n  P_G at alpha_w = 0 deg, {cond}:")
        print("    u0 (m/s) " + "".join(f"  v0={v:3.0f} km/h" for v in speeds_kmh))
        for u in s.mean_speed[:: max(1, s.mean_speed.size // 12)]:
            row = [s.probability(u, v / 3.6, 0.0, cond)[0] for v in speeds_kmh]
            print(f"    {u:8.1f} " + "".join(f"  {_fmt_p(p):>13s}" for p in row))
        for level in SHOW_LEVELS:
            crit = [s.critical_wind_speed(level, v / 3.6, 0.0, cond) for v in speeds_kmh]
            print(f"    critical u0 at P_G={level:g} (m/s): "
                  + "  ".join(f"{v:.0f} km/h: {c:.1f}" for v, c in zip(speeds_kmh, crit)))
    return 0
