"""``crosswind surfaces build|show|plot|critical|fidelity``: build, inspect, tabulate surfaces.

``build --model quasi-static [--vehicles DIR] [--classes ...] [--out DIR] [--samples N] [--seed
S]`` writes ``<out>/<class>.npz`` for each class (atomically; default out
``config/surfaces/quasi_static``: the shipped defaults in ``config/surfaces`` are the dynamic
model's); the grid options exist so that a test can build a tiny surface. ``build --model
dynamic [--classes ...] [--preset ci|default] [--workers N | --scheduler ADDRESS] [--seed S]
[--acceleration A] [--gust-model MODEL.json] [--turbulence] [--log-dir DIR | --no-log]`` builds
road classes and the train (straight track and the R = 2000 m curve, wind from either side) by
simulation (``cw_ros.batch.generate``) on the preset's grid and settings, with a progress bar on
stderr, resumable from ``<out>/<class>.npz.progress/`` (removed once the surface is written) and
the same for any ``--workers`` or Dask cluster; each build's MCAP log goes to
``<out>/build_logs/<class>`` (``crosswind surfaces explain``). ``show FILE`` prints the axes (u0
in m/s, v0 in km/h, alpha_w in degrees), the metadata and a small table of P_G. ``plot FILES
--out DIR`` draws characteristic curves (``cw_ros.batch.curves``), ``critical FILES
--probabilities ...`` prints the critical-wind table (``cw_ros.batch.critical``) and
``fidelity`` writes the fidelity report (``cw_ros.batch.fidelity``).
"""

import json
import math
import shlex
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


def _nonnegative_float(text):
    value = float(text)
    if not (math.isfinite(value) and value >= 0.0):
        raise ValueError(f"must be finite and >= 0, got {text!r}")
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
                   help="dynamic model, road and rail: the vehicle's acceleration a_c in m/s^2 "
                        "from the gust's onset (section 6.1.1: +1, or -1 for braking; "
                        "default 0)")
    b.add_argument("--turbulence", action="store_true",
                   help="dynamic model: the constrained gust on NONAR turbulence (eq. 2.59) in "
                        "place of the 1-cos gust")
    b.add_argument("--workers", type=int, default=1,
                   help="dynamic model: worker processes (the result does not depend on it)")
    b.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="dynamic model: run the grid's columns on this Dask distributed "
                        "scheduler (e.g. tcp://host:8786) instead of local processes")
    b.add_argument("--log-dir", type=Path, default=None,
                   help="dynamic model: folder of the MCAP build logs, one per class "
                        "(default: <out>/build_logs)")
    b.add_argument("--no-log", action="store_true", help="dynamic model: no build log")
    b.add_argument("--no-progress", action="store_true",
                   help="dynamic model: no progress bar on stderr")
    b.add_argument("--vehicles", type=Path, default=None,
                   help="folder of <class>.yaml files (default: config/vehicles)")
    b.add_argument("--classes", nargs="+", choices=CLASS_NAMES, default=list(ROAD_CLASSES),
                   help="classes to build (default: the six road classes)")
    b.add_argument("--out", type=Path, default=None,
                   help="output folder (default: config/surfaces for the dynamic model, whose "
                        "files are the shipped defaults; config/surfaces/quasi_static for the "
                        "quasi-static one, so that it never overwrites them)")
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
    from cw_ros.commands import surfaces_explain
    surfaces_explain.register(sub)
    _register_tables(sub)
    parser.set_defaults(func=lambda args: (parser.print_help(), 2)[1])


def default_surface_files():
    """The shipped ``config/surfaces/*.npz`` of this source tree."""
    folder = Path(__file__).resolve().parents[2] / "config" / "surfaces"
    return sorted(folder.glob("*.npz"))


def _probability(text):
    import argparse
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and 0.0 < value <= 1.0):
        raise argparse.ArgumentTypeError(f"P_G level must be in (0, 1], got {text!r}")
    return value


def _register_tables(sub):
    """``plot``, ``critical`` and ``fidelity`` (issue 10, items 6 and 7)."""
    from cw_ros.warning.policies import POLICY_NAMES

    p = sub.add_parser("plot", help="PNG of P_G against u0 (characteristic curves, figures "
                                    "7.9-7.19)")
    p.add_argument("files", type=Path, nargs="*",
                   help="surface files (default: the shipped config/surfaces/*.npz)")
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--condition", default="dry")
    p.add_argument("--vehicle-speed-kmh", type=_positive_float, default=60.0)
    p.add_argument("--wind-angle-deg", type=float, default=0.0)
    p.add_argument("--policy", choices=POLICY_NAMES, default="risk",
                   help="whose threshold lines to draw")
    p.add_argument("--per-speed", action="store_true",
                   help="one PNG per class with a line per vehicle speed")
    p.set_defaults(func=run_plot)

    c = sub.add_parser("critical", help="critical mean wind per class, speed and condition at "
                                        "given P_G levels (section 7.4.2)")
    c.add_argument("files", type=Path, nargs="*",
                   help="surface files (default: the shipped config/surfaces/*.npz)")
    c.add_argument("--probabilities", type=_probability, nargs="+", default=None,
                   help="P_G levels (default 1e-3 5e-3 1e-2 2e-2)")
    c.add_argument("--vehicle-speeds-kmh", type=_nonnegative_float, nargs="+", default=None,
                   help="default 30 60 80 100 (and 120 160 200 for rail)")
    c.add_argument("--wind-angle-deg", type=float, default=0.0)
    c.add_argument("--conditions", nargs="+", default=None, help="default: all of each file")
    c.add_argument("--upper", action="store_true",
                   help="invert the upper confidence bound instead of the estimate")
    c.add_argument("--csv", type=Path, default=None, help="also write the table as CSV")
    c.add_argument("--markdown", type=Path, default=None, help="also write it as Markdown")
    c.set_defaults(func=run_critical)

    f = sub.add_parser("fidelity", help="the fidelity report: the project's numbers beside "
                                        "the dissertation's (docs/fidelity.md)")
    f.add_argument("--out", type=Path, default=Path("docs/fidelity.md"))
    f.add_argument("--figures", type=Path, default=None,
                   help="figure folder (default: figures/fidelity beside --out)")
    f.add_argument("--quick", action="store_true",
                   help="coarse grids and few samples (for the test suite)")
    f.add_argument("--surfaces", type=Path, default=None,
                   help="folder of the quasi-static surfaces (default: config/surfaces)")
    f.add_argument("--seed", type=int, default=20151214)
    f.set_defaults(func=run_fidelity)


def _load_all(files):
    files = list(files) or default_surface_files()
    if not files:
        raise ValueError("no surface files given and none in config/surfaces")
    return [load_surface(f) for f in files]


def run_plot(args):
    """Write the characteristic curves; returns the exit status."""
    from cw_ros.batch.curves import plot_curves
    surfaces = _load_all(args.files)
    paths = plot_curves(surfaces, args.out, condition=args.condition,
                        vehicle_speed=args.vehicle_speed_kmh / 3.6,
                        alpha_w=math.radians(args.wind_angle_deg), policy=args.policy,
                        per_speed=args.per_speed)
    for path in paths:
        print(path)
    return 0


def run_critical(args):
    """Print (and write) the critical-wind table; returns the exit status."""
    from cw_ros.batch import critical
    surfaces = _load_all(args.files)
    levels = tuple(args.probabilities or critical.DEFAULT_LEVELS)
    speeds = None if args.vehicle_speeds_kmh is None else [v / 3.6
                                                           for v in args.vehicle_speeds_kmh]
    rows = critical.critical_table(surfaces, levels, speeds,
                                   math.radians(args.wind_angle_deg), args.conditions,
                                   upper=args.upper)
    if not rows:
        raise ValueError(f"no rows: conditions {args.conditions} are on none of the surfaces")
    what = "upper confidence bound" if args.upper else "estimate"
    print(f"critical mean wind u0 (m/s at each surface's reference height) where P_G ({what}) "
          "reaches each level; '>u' never on the grid up to u, '<=u' already at its lowest u0.")
    print("published schemes (policies.py): A/R/C = from which value the class is at least "
          "advisory/restricted/closed; gust thresholds with their ~equivalent 10-min mean "
          "(1 + 3 I, an estimate)")
    print(critical.format_text(rows, levels))
    if args.csv is not None:
        critical.write_text_atomic(args.csv, critical.format_csv(rows, levels))
        print(f"CSV: {args.csv}")
    if args.markdown is not None:
        critical.write_text_atomic(args.markdown, critical.format_markdown(rows, levels) + "\n")
        print(f"Markdown: {args.markdown}")
    return 0


def run_fidelity(args):
    """Compute and write the fidelity report; returns the exit status."""
    from cw_ros.batch import fidelity
    figures = args.figures or args.out.parent / "figures" / "fidelity"
    report = fidelity.build_report(quick=args.quick, figures=figures,
                                   surfaces_dir=args.surfaces, seed=args.seed,
                                   out=args.out, progress=print)
    print(f"{args.out}: {len(report.items)} items, {report.seconds:.0f} s")
    return 0


def _grid(start, stop, step):
    n = int(math.floor((stop - start) / step + 1e-9))
    return start + step * np.arange(n + 1)


DEFAULT_OUT = Path("config/surfaces")   # the shipped defaults, built by simulation


def run_build(args):
    """Build and write the surfaces; returns the exit status."""
    if args.samples < 2:
        raise ValueError(f"--samples must be >= 2, got {args.samples}")
    directory = args.vehicles or default_vehicle_directory()
    catalogue = load_catalogue(directory, args.classes)
    if args.out is None:
        args.out = DEFAULT_OUT if args.model == "dynamic" else DEFAULT_OUT / "quasi_static"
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
    """``--model dynamic``: one surface per road class by simulation (``batch.generate``)."""
    from cw_ros.batch.generate import generate
    from cw_ros.commands.progress import ProgressBar

    if args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    gust_model = ""
    if args.gust_model is not None:
        from cw_ros.wind.site_calibration import load_site_model
        # checked, then carried as its canonical JSON text (the build's key, the metadata)
        gust_model = json.dumps(load_site_model(args.gust_model).to_json(), sort_keys=True,
                                allow_nan=False)
    settings = dict(acceleration=args.acceleration, gust_model=gust_model,
                    turbulence=args.turbulence)
    bar = None if args.no_progress else ProgressBar()

    def written(w):
        if bar is not None:
            bar.close()
        meta = w.metadata
        print(f"{w.vehicle_class:18s} -> {w.path}  {w.seconds:6.1f} s  "
              f"calls {meta['samples']['limit_state_calls']}  max cov {meta['max_cov']:.2g}  "
              f"methods {meta['methods_used']}  sha256 {w.sha256[:12]}"
              + (f"  log {w.log}" if w.log else ""), flush=True)

    generate(catalogue, args.out, preset=args.preset, seed=args.seed, workers=args.workers,
             scheduler=args.scheduler, roughness_length=args.roughness_length or 0.05,
             probability_dtype=np.float64 if args.float64 else np.float32,
             log_dir=None if args.no_log else (args.log_dir or args.out / "build_logs"),
             on_progress=None if bar is None else bar.update, on_written=written,
             settings=settings, provenance={"command": "crosswind " + shlex.join(args.argv),
                                            "workers": args.workers})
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
