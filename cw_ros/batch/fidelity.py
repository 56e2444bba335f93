"""The fidelity report: the project's numbers beside the dissertation's (issue 10, item 7).

``build_report`` computes every number it prints from the project's models at the time it runs
(nothing is copied from an earlier run) and writes ``docs/fidelity.md`` with its figures; the
dissertation's numbers are read from its text and cited with figure or table and line.  Two
project models are set beside the published values wherever affordable:

- **quasi-static**: the shipped surfaces (``config/surfaces``, Baker's 1986 analysis with the
  coefficient scatter, ``cw_ros.vehicles.quasi_static``) or the same model on a finer grid;
- **dynamic**: the limit state of ``cw_ros.surfaces.limit_state`` (1-cos gust with random
  amplitude and duration, coefficient factors, the road vehicle models with the driver of
  section 4.1.4) estimated by ``cw_ros.surfaces.dynamic.estimate_point`` at the few ``u0``
  needed to bracket a level (common random numbers across ``u0``), the critical wind then
  log-linear between the bracketing points; or, where only a ranking or an angle dependence is
  asked, the nominal-coefficient critical gust amplitude of ``cw_ros.vehicles.ranking``.

The order in which the classes rise in ``make demo``'s storm (``data/severe_storm``) comes from
the batch analysis of that bag (``cw_ros.batch.analyze``) with either surface set.

The rail items use the rigid quasi-static curve model (``quasi_static.rail_curve_unloading``)
as a limit state in standard normal space (``RailQuasiStaticLimitState``), with FORM, line
sampling and conditional Monte Carlo on it, and the multibody coach's static equilibrium for
the nominal coefficients.  Items the project cannot compute yet say "not computed" and why.

u0 convention: the project's surfaces define ``u0`` as the 10-min mean at the class's reference
height (``reference_height`` in each surface) over ``z0 = 0.05 m``; the dissertation never
states the height of its ``u0`` (project notes, *Dissertation slips*).  Where that matters the
report also gives the project's critical wind converted to 10 m by the log law (eq. 2.4), the
height a meteorological ``u0`` would have.
"""

import dataclasses
import datetime
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import optimize, stats

from cw_ros.batch.critical import critical_winds, write_text_atomic
from cw_ros.batch.curves import class_figure, save_figure, speed_figure
from cw_ros.reliability.form import form
from cw_ros.reliability.line_sampling import line_sampling
from cw_ros.reliability.sensitivity import morris
from cw_ros.reliability.variables import StochasticModel, half_normal, normal
from cw_ros.surfaces.build import build_quasi_static_surface
from cw_ros.surfaces.io import load_surface
from cw_ros.vehicles.catalogue import default_vehicle_directory, load_catalogue
from cw_ros.wind.profile import convert_height, turbulence_std

DISSERTATION = "X. Zhang, Crosswind stability of vehicles under nonstationary wind excitation, " \
               "KIT 2015 (plain text: shared/reference/zhang-2015-...txt; lines cited)"
Z0 = 0.05                    # m, the shipped surfaces' roughness length
V60, V30, V160 = 60.0 / 3.6, 30.0 / 3.6, 160.0 / 3.6
R_CURVE, CANT = 2000.0, 0.100   # table 6.1's curve (section 6.2.1, line 2505)
TABLE61_U0 = (12.0, 14.0, 16.0, 18.0, 20.0)
_ROOT = Path(__file__).resolve().parents[2]
SHIPPED = _ROOT / "config" / "surfaces"
STORM = _ROOT / "data" / "severe_storm"                   # what `make demo` replays
STORM_SITE = _ROOT / "config" / "sites" / "demo_viaduct.yaml"
# Table 6.1 (line 2516): P_f, its 98 % bounds, with track irregularity, with turbulence
TABLE61_PF = (9.41e-7, 1.34e-4, 2.55e-3, 1.86e-2, 5.53e-2)
TABLE61_IRR = (1.47e-6, 1.80e-4, 3.15e-3, 1.89e-2, 5.61e-2)
TABLE61_TURB = (2.42e-6, 3.20e-4, 5.30e-3, 3.33e-2, 1.36e-1)


def fmt(x):
    """The one way a number is printed in the report (so a test can find it again)."""
    if isinstance(x, int):
        return str(x)
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    if isinstance(x, float) and math.isinf(x):
        return "inf" if x > 0 else "-inf"
    x = float(x)
    if x == 0.0:
        return "0"
    if abs(x) < 0.01 or abs(x) >= 1e5:
        return f"{x:.2e}"
    return f"{x:.1f}" if abs(x) >= 1.0 else f"{x:.3f}"


@dataclass
class Item:
    """One comparison of the report."""

    key: str
    title: str
    source: str                      # figure/table and dissertation line
    published: str                   # what the dissertation says, with its numbers
    lines: list = field(default_factory=list)     # Markdown lines of the project's results
    numbers: dict = field(default_factory=dict)   # label -> value, each printed via fmt()
    why: str = ""                    # where and why the project differs
    summary: tuple = ("", "", "")    # (dissertation, project quasi-static, project dynamic)
    figures: list = field(default_factory=list)

    def num(self, label, value):
        """Record a computed number and return its printed form."""
        if isinstance(value, (bool, np.bool_)):
            value = int(value)
        self.numbers[label] = value if isinstance(value, int) else (
            float(value) if value is not None else math.nan)
        return fmt(self.numbers[label])


@dataclass
class Report:
    """The report: items, Markdown text, wall time (s)."""

    items: list
    markdown: str
    seconds: float
    quick: bool


@dataclass(frozen=True)
class Config:
    """Sample counts and grids; ``quick`` is sized for the test suite (module ``QUICK``)."""

    quick: bool
    seed: int
    dyn_settings: object
    dyn_max_points: int
    qs_samples: int
    angle_step_deg: float
    dyn_angles_deg: tuple
    ranking_classes: tuple
    rail_mc_samples: int
    rail_lines: int
    morris_trajectories: int
    dynamic_cases: tuple     # which (class, condition) dynamic critical winds to compute
    amplitude_step: float    # m/s, grid of gust amplitudes for the nominal critical amplitude


def _config(quick, seed):
    from cw_ros.surfaces.dynamic import Settings
    if quick:
        return Config(True, seed,
                      Settings(lines=4, max_lines=4, target_cov=0.99, check_points=3,
                               subset_samples=50),
                      2, 60, 15.0, (0.0, 30.0), ("car", "truck"), 400, 20, 3,
                      (("car", "dry"),), 0.5)
    return Config(False, seed, Settings(lines=10, max_lines=30, target_cov=0.3),
                  4, 1000, 5.0, (0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0),
                  ("car", "van", "bus", "truck", "car_trailer", "car_light_trailer"), 4000, 100,
                  20, (("car", "dry"), ("car", "wet"), ("car_light_trailer", "wet")), 0.1)


# ------------------------------------------------------------------------ dynamic helpers
def _lognormal_bounds(pf, cov, confidence=0.95):
    """Two-sided lognormal bounds of an estimate with coefficient of variation ``cov``."""
    if pf <= 0.0 or cov is None or not math.isfinite(cov):
        return 0.0, 1.0
    s = math.sqrt(math.log1p(cov * cov))
    z = stats.norm.isf(0.5 * (1.0 - confidence))
    return pf * math.exp(-z * s), min(1.0, pf * math.exp(z * s))


def _cross(points, level, which):
    """Log-linear crossing of ``level`` on sorted ``(u, values)`` (monotone); NaN if none."""
    u = np.array([p[0] for p in points])
    v = np.maximum.accumulate(np.maximum([p[1][which] for p in points], 1e-12))
    if v[-1] < level or v[0] > level:
        return math.nan
    j = int(np.argmax(v >= level))
    if j == 0:
        return float(u[0])
    t = (math.log(level) - math.log(v[j - 1])) / (math.log(v[j]) - math.log(v[j - 1]))
    return float(u[j - 1] + t * (u[j] - u[j - 1]))


def dynamic_critical(model, levels, v0, alpha_w, friction, u_start, cfg, code, step=2.0,
                     progress=None):
    """Critical mean winds of the dynamic limit state at P_G ``levels``.

    ``estimate_point`` at ``u_start`` and then in steps of ``step`` m/s up or down until every
    level is bracketed or ``cfg.dyn_max_points`` points are used; the same seed at every
    ``u0`` (common random numbers).  Returns ``(points, crit)``: points ``(u0, (pf, lower,
    upper), record)`` sorted by ``u0``; crit per level ``(u_crit, u_lo, u_hi)`` where
    ``u_lo``/``u_hi`` come from the upper/lower 95 % bounds (NaN where not bracketed).
    """
    from cw_ros.surfaces.dynamic import estimate_point
    from cw_ros.surfaces.limit_state import GustLimitState

    def at(u):
        ls = GustLimitState(model, u, v0, alpha_w, friction, Z0)
        rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, code]))
        t0 = time.perf_counter()
        rec = estimate_point(ls, rng, cfg.dyn_settings)
        lo, hi = _lognormal_bounds(rec["pf"], rec["cov"])
        if progress:
            progress(f"    dynamic u0 {u:g}: P_G {rec['pf']:.3g} (cov {rec['cov']}, "
                     f"{rec['method']}, {rec['n_calls']} calls, {time.perf_counter() - t0:.0f} s)")
        return (u, (rec["pf"], lo, hi), rec)

    pts = [at(float(u_start))]
    lo_level, hi_level = min(levels), max(levels)
    while len(pts) < cfg.dyn_max_points:
        pts.sort(key=lambda p: p[0])
        if pts[0][1][0] > lo_level and pts[0][0] - step > 0.0:
            pts.append(at(pts[0][0] - step))
        elif pts[-1][1][0] < hi_level and pts[-1][0] + step <= 60.0:
            pts.append(at(pts[-1][0] + step))
        else:
            break
    pts.sort(key=lambda p: p[0])
    crit = {lvl: (_cross(pts, lvl, 0), _cross(pts, lvl, 2), _cross(pts, lvl, 1))
            for lvl in levels}
    return pts, crit


# ------------------------------------------------------------------------ rail limit state
class RailQuasiStaticLimitState:
    """``g = 1 - (dQ/Q) / dQ_lim`` of the rigid rail vehicle under one gust (eq. 5.1, 5.5).

    Inputs: the gust amplitude ``A`` (half-normal, ``sigma_u'`` of eq. 2.76 at the
    coefficients' reference height over ``z0``: eq. 2.74) and one standard normal per
    coefficient factor (side force, lift, rolling moment; log-normal with mean 1 and the curve's
    CoV, side force and rolling moment correlated in log space, as
    ``CoefficientSet.sample_factors``).  The load is quasi-steady at ``u0 + A``
    (``rail_curve_unloading``: rigid body, track-plane accelerations of eq. 4.40-4.41).  No gust
    duration and no turbulence: a quasi-static model cannot see them.
    """

    def __init__(self, vehicle, u0, v0, curvature=0.0, cant=0.0, wind_side=1, alpha_w=0.0):
        from cw_ros.aero.coefficients import coefficients_for
        from cw_ros.vehicles import rail_vehicle as rv
        from cw_ros.vehicles.quasi_static import QuasiStaticModel
        self.coefficients = coefficients_for(vehicle.vehicle_class)
        self.model = QuasiStaticModel.from_vehicle(vehicle, self.coefficients)
        self.cg_height = rv.RailVehicle.from_vehicle(vehicle).cg_height
        self.u0, self.v0, self.alpha_w = float(u0), float(v0), float(alpha_w)
        self.curvature, self.cant, self.wind_side = curvature, cant, wind_side
        self.sigma = float(turbulence_std(self.u0, self.coefficients.reference_height, Z0))
        self.variables = StochasticModel([half_normal(self.sigma, name="A"),
                                          normal(0.0, 1.0, name="u_C_S"),
                                          normal(0.0, 1.0, name="u_C_L"),
                                          normal(0.0, 1.0, name="u_C_Mx")])

    def factors(self, z):
        """Factors (n, 3) from the three standard normals (n, 3)."""
        c = self.coefficients
        z = np.array(z, dtype=float)
        rho = c.side_roll_correlation
        z[:, 2] = rho * z[:, 0] + math.sqrt(1.0 - rho * rho) * z[:, 2]
        covs = np.array([c.side_force.cov, c.lift.cov, c.rolling_moment.cov])
        s = np.sqrt(np.log1p(covs * covs))
        return np.exp(z * s - 0.5 * s * s)

    def unloading(self, u, factors):
        """``dQ/Q`` at total wind ``u`` (n,) with factors (n, 3)."""
        from cw_ros.vehicles.quasi_static import rail_curve_unloading
        return rail_curve_unloading(u, self.v0, self.alpha_w, self.model, self.cg_height,
                                    self.curvature, self.cant, self.wind_side,
                                    factors=tuple(factors.T))

    def __call__(self, x):
        """``g`` of a batch of physical points (n, 4): failure where ``g <= 0``."""
        x = np.atleast_2d(np.asarray(x, dtype=float))
        dq = self.unloading(self.u0 + np.maximum(x[:, 0], 0.0), self.factors(x[:, 1:4]))
        return 1.0 - dq / self.model.unloading_limit

    def critical_total_wind(self, factors, u_max=120.0, du=0.25):
        """Total wind (n,) at which each factor sample first reaches ``dQ_lim``.

        ``dQ/Q`` on a grid of ``du`` m/s (one array call), then linear between the last safe
        and the first failing node; ``u_max`` where none fails (conservative, negligible).
        """
        grid = np.arange(0.0, u_max + du / 2, du)
        f = tuple(factors.T[:, :, None])
        from cw_ros.vehicles.quasi_static import rail_curve_unloading
        dq = rail_curve_unloading(grid[None, :], self.v0, self.alpha_w, self.model,
                                  self.cg_height, self.curvature, self.cant, self.wind_side,
                                  factors=f)
        margin = dq - self.model.unloading_limit
        over = margin >= 0.0
        first = np.argmax(over, axis=1)
        out = np.full(factors.shape[0], grid[-1])
        hit = over.any(axis=1)
        rows = np.nonzero(hit & (first > 0))[0]
        j = first[rows]
        m0, m1 = margin[rows, j - 1], margin[rows, j]
        out[rows] = grid[j - 1] + du * (-m0) / (m1 - m0)
        out[hit & (first == 0)] = 0.0
        return out

    def conditional_mc(self, n, rng):
        """P_G by conditional Monte Carlo over the factors (closed form over ``A``), and SE."""
        from cw_ros.wind.gust_parameters import normalised_amplitude
        f = self.factors(rng.standard_normal((int(n), 3)))
        u_crit = self.critical_total_wind(f)
        cond = normalised_amplitude().sf(np.maximum(u_crit - self.u0, 0.0) / self.sigma)
        return float(cond.mean()), float(cond.std(ddof=1) / math.sqrt(cond.size))


# ------------------------------------------------------------------------ the items
def _md_table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return out


def _u10(u, z):
    """``u`` at height ``z`` as the mean at 10 m over z0 (eq. 2.4)."""
    return float(convert_height(float(u), float(z), 10.0, Z0)) if math.isfinite(u) else math.nan


def _crit(surface, level, v0, condition, alpha=0.0):
    (c,) = critical_winds(surface, [level], v0, alpha, condition)
    return c.value


def item_car(surfaces, catalogue, cfg, progress, built=None):
    """Passenger car at 60 km/h, dry and wet (figures 7.8, 7.11).

    ``built``: the shipped surfaces built by simulation (``_built_surfaces``), read beside.
    """
    it = Item("car_60", "Passenger car at 60 km/h: critical mean wind, dry and wet",
              "figures 7.8 and 7.11; text lines 2658 (1e-2) and 2791 (5e-3)",
              "P_G = 1e-2 at v0 = 60 km/h near **28 m/s dry** and **21 m/s wet** (line 2658); "
              "the conservative level 5e-3 wet at about **20.5 m/s** (line 2791).")
    s = surfaces["car"]
    z = s.metadata["reference_height"]
    cases = (("dry", 1e-2, 28.0), ("wet", 1e-2, 21.0), ("wet", 5e-3, 20.5))
    rows = []
    dyn = _dynamic_for(it, "car", catalogue, cfg, progress,
                       {"dry": [1e-2], "wet": [5e-3, 1e-2]},
                       {c: _crit(s, 1e-2, V60, c) for c in ("dry", "wet")})
    car = (built or {}).get("car")
    for cond, level, published in cases:
        qs = _crit(s, level, V60, cond)
        d = dyn.get((cond, level))
        rows.append([cond, f"{level:g}", fmt(published),
                     it.num(f"qs {cond} {level:g}", qs),
                     it.num(f"qs {cond} {level:g} at 10 m", _u10(qs, z)),
                     _dyn_text(it, f"dyn {cond} {level:g}", d),
                     _dyn_text(it, f"dyn {cond} {level:g} at 10 m",
                               None if d is None else tuple(_u10(x, z) for x in d))]
                    + (_built_cells(it, car, f"surface {cond} {level:g}", level, V60, cond)
                       if car is not None else []))
    it.lines += _md_table(["road", "P_G", "dissertation u0 (m/s)",
                           f"quasi-static u0 (m/s, at {z:g} m)", "quasi-static at 10 m",
                           f"dynamic u0 (m/s, at {z:g} m) [95 % range]", "dynamic at 10 m"]
                          + (_built_headers(car) if car is not None else []), rows)
    between = []
    for (cond, level, published), row in zip(cases, rows):
        for model, key in (("quasi-static", f"qs {cond} {level:g}"),
                           ("dynamic", f"dyn {cond} {level:g}"),
                           ("shipped surface", f"surface {cond} {level:g}")):
            low, high = it.numbers.get(key, math.nan), it.numbers.get(key + " at 10 m", math.nan)
            if math.isfinite(low) and math.isfinite(high):
                between.append((f"{model} {cond} {level:g}", low <= published <= high))
    inside = [name for name, ok in between if ok]
    it.lines += ["", f"The published value lies between the project's value at {z:g} m and the "
                 f"same wind at 10 m for {len(inside)} of {len(between)} cases"
                 + (f" ({', '.join(inside)})" if inside else "")
                 + ": within that range the height convention alone decides the comparison."]
    it.lines.append("")
    it.lines += _dyn_points_lines(it)
    it.summary = ("1e-2: 28 dry, 21 wet", f"{rows[0][3]} dry, {rows[1][3]} wet",
                  f"{rows[0][5]} dry, {rows[1][5]} wet"
                  + (f"; shipped surface {rows[0][7]} dry, {rows[1][7]} wet" if car is not None
                     else ""))
    it.why = (f"The project's u0 is the mean at the car's reference height ({z:g} m); at 10 m "
              "the same wind reads higher (columns 'at 10 m'); the dissertation does not say "
              "at which height its u0 is.  The car's aerodynamic coefficients are estimates "
              "(cw_ros.aero.coefficients); its mass is table A.3's and the friction 0.9 / 0.5 of "
              "section 4.1; "
              "the quasi-static model has no driver and counts sideslip on the friction limit, "
              "the dynamic one uses a deterministic 1-cos gust (no turbulence) and the driver."
              + (_BUILT_WHY if car is not None else ""))
    return it


def _built_cells(it, surface, label, level, v0, condition):
    """The critical u0 of a shipped surface built by simulation, at its height and at 10 m."""
    u = _crit(surface, level, v0, condition)
    return [it.num(label, u),
            it.num(label + " at 10 m", _u10(u, surface.metadata["reference_height"]))]


def _built_headers(surface):
    z = surface.metadata["reference_height"]
    return [f"shipped surface (m/s, at {z:g} m)", "shipped surface at 10 m"]


_BUILT_WHY = ("  The shipped surface is the class's default file, built by simulation "
              "(`crosswind surfaces build --model dynamic`: the 1-cos gust with sampled "
              "amplitude and duration and the coefficients' scatter, section 5.3, line sampling "
              "or subset simulation per grid point, cw_ros.surfaces.dynamic), read at alpha_w "
              "= 0 on its estimate; the dynamic column beside it is this report's own few "
              "points of the same limit state with fewer samples.")


def _dyn_text(it, label, d):
    if d is None:
        return "not computed"
    u, lo, hi = d
    if not math.isfinite(u):
        return "not bracketed"
    return f"{it.num(label, u)} [{it.num(label + ' lo', lo)}, {it.num(label + ' hi', hi)}]"


def _dynamic_for(it, name, catalogue, cfg, progress, levels_by_cond, start_by_cond):
    """Run ``dynamic_critical`` for the configured cases of class ``name``; {(cond, lvl): ...}."""
    from cw_ros.vehicles.ranking import load_model
    from cw_ros.vehicles.road_vehicle import FRICTION
    out = {}
    it._dyn_points = []
    wanted = [c for c in levels_by_cond if (name, c) in cfg.dynamic_cases]
    if not wanted:
        return out
    model = load_model(catalogue[name])
    for k, cond in enumerate(wanted):
        start = start_by_cond[cond]
        start = 2.0 * round(start / 2.0) if math.isfinite(start) else 20.0
        progress(f"  dynamic {name} {cond}, from u0 = {start:g} m/s")
        pts, crit = dynamic_critical(model, levels_by_cond[cond], V60, 0.0, FRICTION[cond],
                                     start, cfg, 1000 + 10 * k + len(name), progress=progress)
        it._dyn_points.append((cond, pts))
        for lvl, c in crit.items():
            out[(cond, lvl)] = c
    return out


def _dyn_points_lines(it):
    pts = getattr(it, "_dyn_points", [])
    if not pts:
        return ["Dynamic limit state: not computed in this run (--quick computes only the car "
                "on a dry road)." if it.key != "car_60" else ""]
    lines = ["Dynamic limit state, the points behind the brackets (estimate_point: line "
             "sampling along the gust amplitude, subset simulation on hand-over; one seed for "
             "all u0 of a case):", ""]
    rows = []
    for cond, points in pts:
        for u, (pf, lo, hi), rec in points:
            rows.append([cond, fmt(u), it.num(f"point {cond} {u:g} pf", pf),
                         f"[{it.num(f'point {cond} {u:g} lo', lo)}, "
                         f"{it.num(f'point {cond} {u:g} hi', hi)}]",
                         rec["method"], str(rec["n_calls"])])
    return lines + _md_table(["road", "u0 (m/s)", "P_G", "95 % interval", "method",
                              "limit-state calls"], rows)


def item_trailer(surfaces, catalogue, cfg, progress, built=None):
    """Car with light trailer on a wet road at 60 km/h (figure 7.19)."""
    it = Item("clt_wet_60", "Car with light trailer, wet road, 60 km/h: the warning levels",
              "figure 7.19; text lines 2781 and 2789",
              "safety level P_G = **2e-2 at u0 = 15 m/s**, conservative level **5e-3 at "
              "13.5 m/s** (car with light trailer, wet road, 60 km/h, alpha_w = 0).")
    s = surfaces["car_light_trailer"]
    z = s.metadata["reference_height"]
    dyn = _dynamic_for(it, "car_light_trailer", catalogue, cfg, progress,
                       {"wet": [5e-3, 2e-2]}, {"wet": _crit(s, 2e-2, V60, "wet")})
    rows = []
    clt = (built or {}).get("car_light_trailer")
    for level, published in ((2e-2, 15.0), (5e-3, 13.5)):
        qs = _crit(s, level, V60, "wet")
        d = dyn.get(("wet", level))
        rows.append([f"{level:g}", fmt(published), it.num(f"qs {level:g}", qs),
                     it.num(f"qs {level:g} at 10 m", _u10(qs, z)),
                     _dyn_text(it, f"dyn {level:g}", d)]
                    + (_built_cells(it, clt, f"surface {level:g}", level, V60, "wet")
                       if clt is not None else []))
    it.lines += _md_table(["P_G", "dissertation u0 (m/s)", f"quasi-static (m/s, at {z:g} m)",
                           "quasi-static at 10 m", "dynamic [95 % range]"]
                          + (_built_headers(clt) if clt is not None else []), rows)
    it.lines.append("")
    it.lines += _dyn_points_lines(it)
    veh = catalogue["car_light_trailer"].parameters
    it.summary = ("2e-2: 15, 5e-3: 13.5", f"{rows[0][2]}, {rows[1][2]}",
                  f"{rows[0][4]}, {rows[1][4]}"
                  + (f"; shipped surface {rows[0][5]}, {rows[1][5]}" if clt is not None
                     else ""))
    it.why = (f"The quasi-static model checks the trailer alone ({fmt(veh['trailer_mass'])} kg, "
              "table A.5) with the hitch's restraint neglected, which is conservative; the "
              "trailer's coefficients are estimates.  Same u0 height caveat as the car."
              + (_BUILT_WHY if clt is not None else ""))
    return it


ORDER_CLASSES = ("car", "van", "bus", "truck", "car_trailer", "car_light_trailer")


def _orders(surfaces, it, prefix, at_10m=False):
    """Per case the classes by critical u0 at P_G = 1e-2 (most sensitive first), table rows.

    ``at_10m``: each u0 converted from its class's reference height to a 10-m anemometer
    (one wind for all classes) instead of compared at the reference heights.
    """
    def crit_of(name, v, cond, alpha=0.0):
        u = _crit(surfaces[name], 1e-2, v, cond, alpha)
        return _u10(u, surfaces[name].metadata["reference_height"]) if at_10m else u

    rows, orders = [], {}
    for cond, v, tag in ORDER_CASES:
        crit = {n: crit_of(n, v, cond) for n in ORDER_CLASSES}
        crit["truck 30deg"] = crit_of("truck", v, cond, math.radians(30.0))
        order = sorted(crit, key=lambda n: (crit[n] if math.isfinite(crit[n]) else 1e9))
        orders[tag] = order
        rows.append([f"{cond}, {v * 3.6:.0f} km/h",
                     ", ".join(f"{n} {it.num(f'{prefix} {tag} {n}', crit[n])}"
                               for n in order)])
    return rows, orders


ORDER_CASES = (("dry", V60, "dry60"), ("dry", V30, "dry30"), ("wet", V60, "wet60"))


def item_ordering(surfaces, catalogue, cfg, figures, progress, built=None):
    """Class ordering dry 60, dry 30, wet 60 km/h (figures 7.9, 7.10, 7.12)."""
    from cw_ros.vehicles.ranking import critical_amplitude, load_model, single_gust_probability
    it = Item("ordering", "The order of the classes, dry and wet",
              "figures 7.9, 7.10, 7.12; text lines 2656, 2682, 2773",
              "Dry, 60 km/h (line 2656): the truck (at alpha_w = 30 deg) and the car with light "
              "trailer are the most sensitive; the van is more sensitive than the bus and the "
              "car with large trailer; the car is far the least sensitive (line 2773).  Dry, "
              "30 km/h: the light trailer is above the truck at 30 deg.  Wet, 60 km/h (line "
              "2682): the light trailer is the most sensitive; the large trailer is above the "
              "truck and the bus.")
    rows, orders = _orders(surfaces, it, "qs")
    whole = built is not None and all(n in built for n in ORDER_CLASSES)
    for sets, name in ((surfaces, "classes"),) + (((built, "classes_built"),) if whole else ()):
        for cond, v, tag in ORDER_CASES:
            fig = class_figure([sets[n] for n in ORDER_CLASSES], cond, v, 0.0, "risk")
            path = Path(figures) / f"{name}_{tag}.png"
            save_figure(fig, path)
            it.figures.append(path)
    it.lines.append("Quasi-static surfaces: u0 (m/s, at each class's reference height) at which "
                    "P_G reaches 1e-2, alpha_w = 0 unless named, most sensitive first:")
    it.lines.append("")
    it.lines += _md_table(["case", "classes (critical u0 at P_G = 1e-2)"], rows)
    if whole:
        brows, borders = _orders(built, it, "surface")
        it.lines += ["", "The shipped surfaces, built by simulation (`crosswind surfaces build "
                     "--model dynamic`, the default files): the same, on their estimates:", ""]
        it.lines += _md_table(["case", "classes (critical u0 at P_G = 1e-2)"], brows)
        trows, torders = _orders(built, it, "surface at 10 m", at_10m=True)
        it.lines += ["", "The same converted to one 10-m anemometer (log law over z0 = 0.05 m): "
                     "one wind for every class, as a site's anemometer sees it:", ""]
        it.lines += _md_table(["case", "classes (critical u0 at 10 m, P_G = 1e-2)"], trows)
    # dynamic, nominal coefficients: P_G of one gust at u0 = 20 m/s
    progress("  dynamic ranking (nominal coefficients)")
    drows = []
    for cond, mu in (("dry", 0.9), ("wet", 0.5)):
        probs = {}
        for n in cfg.ranking_classes:
            model = load_model(catalogue[n])
            coeff = model.trailer.coefficients if n.endswith("trailer") else model.coefficients
            for label, alpha in ((n, 0.0),) + (((f"{n} 30deg", math.radians(30.0)),)
                                               if n == "truck" else ()):
                a_c, _ = critical_amplitude(model, 20.0, mu, V60, alpha,
                                            da=cfg.amplitude_step)
                probs[label] = single_gust_probability(a_c, 20.0, coeff.reference_height)
        order = sorted(probs, key=lambda n: -probs[n])
        drows.append([cond, ", ".join(f"{n} {it.num(f'dyn {cond} {n}', probs[n])}"
                                      for n in order)])
    it.lines += ["", "Dynamic models, nominal coefficients, 1-cos gust T = 4 s "
                 f"(cw_ros.vehicles.ranking, amplitudes every {cfg.amplitude_step:g} m/s): "
                 "P_G of one gust at u0 = 20 m/s, 60 km/h, most "
                 "sensitive first" + (" (--quick: car and truck only)" if cfg.quick else "")
                 + ":", ""]
    it.lines += _md_table(["road", "classes (P_G)"], drows)
    checks = _order_checks(orders)
    it.lines += ["", "The dissertation's statements checked on the quasi-static order:", ""]
    it.lines += [f"- {text}: **{'yes' if ok else 'no'}**" for text, ok in checks]
    agree = int(sum(ok for _, ok in checks))
    top = drows[0][1].split(", ")[:2]
    built_text = ""
    if whole:
        bchecks = _order_checks(borders)
        tchecks = _order_checks(torders)
        it.lines += ["", "The same statements on the shipped surfaces' order, at the reference "
                     "heights / at 10 m:", ""]
        it.lines += [f"- {text}: **{'yes' if ok else 'no'}** / **{'yes' if ok10 else 'no'}**"
                     for (text, ok), (_, ok10) in zip(bchecks, tchecks)]
        bagree = int(sum(ok for _, ok in bchecks))
        built_text = (f"shipped surfaces: {it.num('surface statements agreeing', bagree)} of "
                      f"{len(bchecks)} statements hold; ")
    it.summary = ("see statements", f"{it.num('statements agreeing', agree)} of {len(checks)} "
                  "statements hold",
                  built_text + "dry, u0 = 20 m/s: "
                  + ", ".join(t.rsplit(" ", 1)[0] for t in top) + " most sensitive")
    van = catalogue["van"].parameters
    d60 = orders["dry60"]
    why = []
    firsts = [d60[0]] + ([borders["dry60"][0]] if whole else [])
    lasts = [d60[-1]] + ([borders["dry60"][-1]] if whole else [])
    wheelbase = van['cg_to_front_axle'] + van['cg_to_rear_axle']
    if "van" in firsts:
        why.append("The van is the most sensitive class in the project"
                   + (" with both models" if firsts == ["van", "van"] else "")
                   + ", against the dissertation's truck and light trailer: table A.2 puts "
                   f"its centre of gravity {fmt(van['cg_to_front_axle'])} m behind the front "
                   f"axle of a {fmt(wheelbase)} m wheelbase, so the rear axle carries "
                   f"{fmt(van['cg_to_front_axle'] / wheelbase)} of its weight and its "
                   "windward wheel unloads first, and the van is unladen; its coefficients "
                   "are estimates.")
    if "bus" in lasts:
        why.append("The bus, with estimated coefficients, comes out the least sensitive class "
                   "(below the car), where the dissertation has the car far below all others"
                   + ("; on the shipped surfaces the two are within about 1 m/s at a 10-m "
                      "anemometer and swap with speed and level" if whole else "") + ".")
    why.append("The quasi-static model has no driver and no yaw dynamics; the dissertation's "
               "order comes from its dynamic models"
               + (", as the shipped surfaces' does (the 1-cos gust with sampled amplitude and "
                  "duration, no turbulence)" if whole else "") + ".  The classes' u0 are at "
               "their own reference heights (1.2 m for the light trailer, 1.5 m for the car, "
               "3 m for the van and the bus, 4 m for the truck), as the dissertation applies "
               "u0 at the vehicle without stating a height; at one 10-m anemometer the low "
               "classes read as less sensitive.")
    it.why = "  ".join(why)
    return it


def item_storm_order(qs_folder, built, progress):
    """The order in which the classes rise in ``make demo``'s storm (issue 10, item 5)."""
    from cw_ros.batch.analyze import analyze
    from cw_ros.messages import ADVISORY
    it = Item("storm_order", "The classes rising in the severe storm (`make demo`)",
              "figure 7.9; text lines 2656, 2773",
              "No storm is replayed; the order of the classes is that of figure 7.9 (dry, 60 "
              "km/h, alpha_w = 0): the truck and the car with light trailer are the most "
              "sensitive; the van is more sensitive than the bus and the car with large "
              "trailer (line 2656); the car is far the least sensitive (line 2773).")
    if not STORM.exists():
        it.lines.append(f"Not computed: {STORM} is not beside the package.")
        it.summary = ("truck and light trailer first, car last", "not computed",
                      "not computed")
        return it
    whole = built is not None and all(n in built for n in ORDER_CLASSES)
    # (label of its numbers, name in the table, surface folder)
    sets = [("quasi-static", "quasi-static", qs_folder)] + (
        [("surface", "shipped (by simulation)", SHIPPED)] if whole else [])
    results = {}
    for label, name, folder in sets:
        progress(f"  {STORM.name}, {name} surfaces")
        result = analyze(STORM, STORM_SITE, surfaces_dir=folder, plot=False)
        start = result.start
        first = {c: (math.inf if t is None else (t - start) / 60.0)
                 for c, t in result.first_reached(ADVISORY).items()}
        order = sorted(first, key=first.get)
        text = ", ".join(f"{c} {it.num(f'{label} {c} advised min', first[c])}"
                         if math.isfinite(first[c]) else f"{c} never" for c in order)
        results[label] = (first, order, text)
    it.lines.append(f"`{STORM.parent.name}/{STORM.name}` over the demo viaduct "
                    f"(`{STORM_SITE.name}`: cars, vans and buses assessed at 100 km/h, the "
                    "truck and both trailers at 80, dry road), analysed as `crosswind bags "
                    "analyze` does; the minute of the record at which each class is first "
                    "advised, once the start-up fail-safe is over, earliest first:")
    it.lines.append("")
    it.lines += _md_table(["surfaces", "classes (minute first advised)"],
                          [[name, results[label][2]] for label, name, _ in sets])

    def checks(first):
        def before(a, b):
            return first[a] < first[b]
        return [
            ("the truck and the light trailer before the bus, the car with a large trailer "
             "and the car", all(before(a, b) for a in ("truck", "car_light_trailer")
                                for b in ("bus", "car_trailer", "car"))),
            ("the van before the bus and the car with a large trailer",
             before("van", "bus") and before("van", "car_trailer")),
            ("the car last (or tied last)", all(first[c] <= first["car"] for c in first)),
        ]
    counts = {}
    it.lines += ["", "The dissertation's statements checked on the order in which the classes "
                 "rise" + (" (quasi-static / shipped):" if whole else ":"), ""]
    per_set = [checks(results[label][0]) for label, _, _ in sets]
    for k, (text, _) in enumerate(per_set[0]):
        it.lines.append(f"- {text}: " + " / ".join(
            f"**{'yes' if c[k][1] else 'no'}**" for c in per_set))
    for (label, _, _), c in zip(sets, per_set):
        counts[label] = it.num(f"{label} storm statements agreeing", int(sum(ok for _, ok in c)))
    it.summary = ("truck and light trailer first, car last",
                  f"{counts['quasi-static']} of 3 statements hold; first: "
                  f"{results['quasi-static'][1][0]}",
                  f"{counts['surface']} of 3 statements hold; first: {results['surface'][1][0]}"
                  if whole else "not computed (the shipped surfaces are not all dynamic)")
    it.why = ("The van rises first with both sets, as it is the most sensitive class of the "
              "project's own order at alpha_w = 0 (see [the order of the classes](#ordering)).  "
              "The site assesses the car and the bus at 100 km/h and the trailers at 80, where "
              "figure 7.9 compares every class at 60 km/h; and the storm's wind turns towards the "
              "deck's perpendicular as it rises, so each class is raised at the angle of that "
              "moment, not at alpha_w = 0.  The storm was made strong enough for every class "
              "to rise with the shipped surfaces (docs/engineer.md, *The severe storm*).")
    return it


def _order_checks(orders):
    def before(order, a, b):
        return order.index(a) < order.index(b)
    d60, d30, w60 = orders["dry60"], orders["dry30"], orders["wet60"]
    top2 = set(d60[:2])
    return [
        ("dry 60 km/h: truck (30 deg) and light trailer are the two most sensitive",
         top2 == {"truck 30deg", "car_light_trailer"}),
        ("dry 60 km/h: van above bus and car with large trailer",
         before(d60, "van", "bus") and before(d60, "van", "car_trailer")),
        ("dry 60 km/h: car the least sensitive", d60[-1] == "car"),
        ("dry 30 km/h: light trailer above truck at 30 deg",
         before(d30, "car_light_trailer", "truck 30deg")),
        ("wet 60 km/h: light trailer the most sensitive", w60[0] == "car_light_trailer"),
        ("wet 60 km/h: large trailer above truck and bus",
         before(w60, "car_trailer", "truck") and before(w60, "car_trailer", "bus")),
    ]


def item_truck_angle(catalogue, cfg, figures, progress, built=None):
    """Truck worst near alpha_w = 30 deg (figure 7.14), on a fine angle grid."""
    from cw_ros.vehicles.ranking import critical_amplitude, load_model, single_gust_probability
    it = Item("truck_angle", "The truck's worst wind angle",
              "figure 7.14; text lines 2656 and 2688",
              "The truck at 60 km/h on a dry road fails most often at **alpha_w = 30 deg** "
              "(\"much higher\" than at 0 deg, line 2656); at 60 deg much less (line 2702).")
    truck = catalogue["truck"]
    angles = np.arange(-90.0, 90.0 + 1e-9, cfg.angle_step_deg)
    progress(f"  truck quasi-static, {angles.size} angles")
    s = build_quasi_static_surface(truck, mean_speed=np.arange(10.0, 50.0 + 1e-9, 1.0),
                                   vehicle_speed=np.array([50.0, 60.0]) / 3.6,
                                   wind_angle=np.deg2rad(angles), n_samples=cfg.qs_samples,
                                   seed=cfg.seed, conditions=("dry",))
    crit = np.array([_crit(s, 1e-2, V60, "dry", math.radians(a)) for a in angles])
    worst = float(angles[int(np.nanargmin(crit))])
    it.lines.append(f"Quasi-static model ({cfg.qs_samples} coefficient samples, u0 every 1 m/s, "
                    f"alpha_w every {cfg.angle_step_deg:g} deg): u0 (m/s) at P_G = 1e-2, "
                    "60 km/h, dry; positive angles: wind from ahead:")
    it.lines.append("")
    pick = [a for a in angles if a >= 0.0]
    it.lines += _md_table(["alpha_w (deg)"] + [f"{a:.0f}" for a in pick],
                          [["u0 (m/s)"] + [it.num(f"qs {a:.0f}", crit[list(angles).index(a)])
                                           for a in pick]])
    it.lines += ["", f"Worst angle (smallest critical u0), quasi-static: "
                 f"**{it.num('qs worst angle', worst)} deg**."]
    # dynamic, nominal coefficients
    progress("  truck dynamic, nominal coefficients")
    model = load_model(truck)
    u0 = 20.0
    probs = []
    for a in cfg.dyn_angles_deg:
        a_c, _ = critical_amplitude(model, u0, 0.9, V60, math.radians(a),
                                    da=cfg.amplitude_step)
        probs.append(single_gust_probability(a_c, u0, model.coefficients.reference_height))
    dworst = float(cfg.dyn_angles_deg[int(np.argmax(probs))])
    it.lines += ["", f"Dynamic truck model, nominal coefficients, 1-cos gust T = 4 s, u0 = "
                 f"{u0:g} m/s, 60 km/h, dry: P_G of one gust per angle (critical amplitude on "
                 f"a {cfg.amplitude_step:g} m/s grid of amplitudes):", ""]
    it.lines += _md_table(["alpha_w (deg)"] + [f"{a:.0f}" for a in cfg.dyn_angles_deg],
                          [["P_G"] + [it.num(f"dyn {a:.0f}", p)
                                      for a, p in zip(cfg.dyn_angles_deg, probs)]])
    it.lines += ["", f"Worst angle, dynamic: **{it.num('dyn worst angle', dworst)} deg**."]
    truck_built = (built or {}).get("truck")
    bworst = None
    if truck_built is not None:
        on_grid = [a for a in np.degrees(truck_built.wind_angle) if a >= -1e-9]
        bcrit = [_crit(truck_built, 1e-2, V60, "dry", math.radians(a)) for a in on_grid]
        bworst = float(on_grid[int(np.nanargmin(bcrit))])
        it.lines += ["", "The shipped truck surface, built by simulation (its grid's angles), "
                     "u0 (m/s, at its reference height) at P_G = 1e-2, 60 km/h, dry:", ""]
        it.lines += _md_table(["alpha_w (deg)"] + [f"{a:.0f}" for a in on_grid],
                              [["u0 (m/s)"] + [it.num(f"surface {a:.0f}", c)
                                               for a, c in zip(on_grid, bcrit)]])
        it.lines += ["", "Worst angle, shipped surface: "
                     f"**{it.num('surface worst angle', bworst)} deg**."]
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    fig = Figure(figsize=(7, 4))
    ax = fig.add_subplot(1, 1, 1)
    ax.plot(angles, crit, marker=".", label="quasi-static: u0 at P_G = 1e-2")
    ax.set_xlabel("alpha_w (deg; + wind from ahead)")
    ax.set_ylabel("critical u0 (m/s)")
    ax.grid(alpha=0.3)
    ax2 = ax.twinx()
    ax2.semilogy(cfg.dyn_angles_deg, probs, "s-", color="C3",
                 label=f"dynamic nominal: P_G at u0 = {u0:g} m/s")
    ax2.set_ylabel("P_G (dynamic)")
    fig.legend(fontsize=8, loc="upper center")
    path = Path(figures) / "truck_angle.png"
    save_figure(fig, path)
    it.figures.append(path)
    grid = ", ".join(f"{a:g}" for a in cfg.dyn_angles_deg)
    it.summary = ("worst at 30 deg", f"worst at {fmt(worst)} deg",
                  f"worst at {fmt(dworst)} deg (of {grid})"
                  + (f"; shipped surface worst at {fmt(bworst)} deg" if bworst is not None
                     else ""))
    off = [m for m, w in (("quasi-static", worst), ("dynamic", dworst)) if w > 0.0]
    at30 = [m for m, w in (("quasi-static", worst), ("dynamic", dworst)) if w == 30.0]
    agree = (f"Off 0 deg with wind from ahead, as in the dissertation, in the "
             f"{' and the '.join(off)} model (quasi-static {fmt(worst)} deg, dynamic "
             f"{fmt(dworst)} deg; at 30 deg: {', '.join(at30) or 'neither'}).  ") if off else \
        "The project finds the worst angle at 0 deg, against the dissertation's 30 deg.  "
    it.why = (agree + "The quasi-static loads follow the relative wind: a wind from ahead "
              "raises the "
              "relative speed while it turns the yaw angle away from 90 deg, so the worst angle "
              "is where the truck's side-force and rolling-moment curves (estimates, "
              "cw_ros.aero.coefficients) times the relative dynamic pressure peak.  The "
              "dissertation's truck coefficients (figure B.1, after Cheli et al. 2011) were not "
              "available; where the project's worst angle differs, that is the first suspect.")
    return it


def item_mass_height(catalogue, cfg, progress):
    """Van mass 1900 vs 2400 kg and height (figures 7.17, 7.18)."""
    from cw_ros.aero.coefficients import coefficients_for
    from cw_ros.vehicles import quasi_static as qs
    from cw_ros.vehicles.ranking import critical_amplitude, load_model, single_gust_probability
    it = Item("mass_height", "Mass and height of the van",
              "figures 7.17 and 7.18; text line 2706",
              "The van's P_G \"decreases a lot\" from m = **1900 kg** (empty) to **2400 kg** "
              "(loaded); a lower van has a smaller risk (no heights given in the text).")
    van = catalogue["van"]
    coeff = coefficients_for("van")
    z = coeff.reference_height
    rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, 7]))
    factors = coeff.sample_factors(cfg.qs_samples, rng)
    u0 = np.arange(6.0, 30.0 + 1e-9, 0.5)
    base = qs.QuasiStaticModel.from_vehicle(van, coeff)
    height = van.parameters["height"]
    lower = 2.5   # m: an illustrative lower van (estimate; the text gives no heights)
    k = lower / height
    cases = [("m 1900 kg, h %s m" % fmt(height), base, factors),
             ("m 2400 kg, h %s m" % fmt(height), dataclasses.replace(base, mass=2400.0),
              factors),
             # a lower body: side area and side force scale with the height, the rolling
             # moment with area times lever (k^2); the lift (plan area) is unchanged
             (f"m 1900 kg, h {fmt(lower)} m", base, factors * np.array([k, 1.0, k * k]))]
    rows = []
    for label, model, f in cases:
        p = qs.conditional_failure_probability(u0, V60, 0.0, model, [0.9], f, z, Z0)[0]
        pg = p.mean(axis=1)
        pg = np.maximum.accumulate(pg)
        at16 = float(pg[list(u0).index(16.0)])
        c = _first(u0, pg, 1e-2)
        rows.append([label, it.num(f"qs {label} P_G at 16", at16), it.num(f"qs {label} u0", c)])
    it.lines.append(f"Quasi-static model, 60 km/h, dry, alpha_w = 0, {cfg.qs_samples} coefficient "
                    "samples (the same for every case):")
    it.lines.append("")
    it.lines += _md_table(["van", "P_G at u0 = 16 m/s", "u0 (m/s) at P_G = 1e-2"], rows)
    # dynamic, nominal coefficients: the mass
    progress("  van dynamic, nominal coefficients, two masses")
    drows = []
    for mass in (1900.0, 2400.0):
        params = dict(van.parameters)
        extra = mass - params["mass"]
        params["mass"] = mass
        params["sprung_mass"] = params["sprung_mass"] + extra   # the load is carried sprung
        veh = dataclasses.replace(van, parameters=params)
        model = load_model(veh)
        a_c, mode = critical_amplitude(model, 14.0, 0.9, V60, 0.0, da=cfg.amplitude_step)
        p = single_gust_probability(a_c, 14.0, z)
        drows.append([f"{mass:.0f} kg", it.num(f"dyn {mass:.0f} A_c", a_c), mode,
                      it.num(f"dyn {mass:.0f} P_G", p)])
    it.lines += ["", "Dynamic van model, nominal coefficients, u0 = 14 m/s, 60 km/h, dry "
                 "(the load added to the sprung mass at the same centre of gravity, an "
                 "estimate):", ""]
    it.lines += _md_table(["mass", "critical gust amplitude (m/s)", "first mode", "P_G"], drows)
    # dynamic, nominal coefficients: the height of the centre of gravity (figure 7.18)
    progress("  van dynamic, nominal coefficients, two centre-of-gravity heights")
    hrows = []
    h_cg = van.parameters["cg_height"]
    for label, h in (("nominal", h_cg), (f"lowered x {fmt(k)}", h_cg * k)):
        params = dict(van.parameters, cg_height=h)
        model = load_model(dataclasses.replace(van, parameters=params))
        a_c, mode = critical_amplitude(model, 14.0, 0.9, V60, 0.0, da=cfg.amplitude_step)
        p = single_gust_probability(a_c, 14.0, z)
        hrows.append([f"{fmt(h)} m ({label})", it.num(f"dyn h {h:.3f} A_c", a_c), mode,
                      it.num(f"dyn h {h:.3f} P_G", p)])
    it.lines += ["", "Dynamic van model, the centre of gravity lowered by the lower van's "
                 f"height ratio {fmt(lower)} / {fmt(height)} (an estimate: the text gives no "
                 "heights), the same aerodynamic coefficients, nominal, u0 = 14 m/s, 60 km/h, "
                 "dry:", ""]
    it.lines += _md_table(["centre of gravity height", "critical gust amplitude (m/s)",
                           "first mode", "P_G"], hrows)
    it.summary = ("heavier and lower: safer", f"1e-2 at {rows[0][2]} / {rows[1][2]} / "
                  f"{rows[2][2]} m/s", f"P_G {drows[0][3]} -> {drows[1][3]} (mass), "
                  f"{hrows[0][3]} -> {hrows[1][3]} (centre of gravity; 14 m/s)")
    it.why = ("Directions agree.  The lower van is an illustration (2.5 m against 3.0 m, an "
              "estimate) with loads scaled by the height; the dissertation does not give its "
              "heights in the text.  The dynamic height case lowers the centre of gravity "
              "only: the dynamic kernels take the coefficient set of the class, and scaling "
              "its area and lever arms consistently (including the yaw and pitch moments) is "
              "left out, so the dynamic case shows the mass-distribution part of a lower van, "
              "not its smaller side area.  That part is small: the aerodynamic rolling moment "
              "is about the road-level axis (cw_ros.aero.coefficients), so the height of the "
              "centre of gravity enters only through the roll compliance (m_s g h phi) and the "
              "lateral inertia; figure 7.18's lower van differs mainly in its shape, i.e. in "
              "its coefficients.")
    return it


def _first(u, p, level):
    if p[-1] < level:
        return math.nan
    j = int(np.argmax(p >= level))
    if j == 0:
        return float(u[0])
    t = (math.log(level) - math.log(max(p[j - 1], 1e-12))) / (
        math.log(p[j]) - math.log(max(p[j - 1], 1e-12)))
    return float(u[j - 1] + t * (u[j] - u[j - 1]))


def item_rail_form_ls(catalogue, cfg, figures, progress):
    """Rail: FORM against line sampling (figures 6.2, 6.19)."""
    it = Item("rail_form_ls", "Rail: FORM against line sampling",
              "figures 6.2 and 6.19; text lines 2335-2337 and 2485",
              "Without turbulence, FORM and line sampling \"match quite well\" on straight "
              "track with acceleration (figure 6.2, 160 km/h) and on the curve R = 2000 m, "
              "h_t = 100 mm with wind from the inner side (figure 6.19); values only in the "
              "figures (the curve's LS values are table 6.1's P_f).")
    train = catalogue["train"]
    rows = []
    series = {}
    for case, curvature, cant in (("straight", 0.0, 0.0), ("curve inner", 1.0 / R_CURVE, CANT)):
        for k, u0 in enumerate(TABLE61_U0 + (22.0, 24.0)):
            ls = RailQuasiStaticLimitState(train, u0, V160, curvature, cant, 1)
            try:
                f = form(ls, ls.variables, fd_step=1e-4)
                pf_form = float(f.pf)
            except (ValueError, RuntimeError):
                pf_form = math.nan
            rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, 61, k]))
            r = line_sampling(ls, ls.variables, cfg.rail_lines, rng)
            mc, se = ls.conditional_mc(cfg.rail_mc_samples, np.random.default_rng(
                np.random.SeedSequence([cfg.seed, 62, k])))
            tag = f"{case} {u0:g}"
            rows.append([case, fmt(u0), it.num(f"form {tag}", pf_form),
                         f"{it.num(f'ls {tag}', r.pf)} [{it.num(f'ls {tag} lo', r.ci[0])}, "
                         f"{it.num(f'ls {tag} hi', r.ci[1])}]",
                         f"{it.num(f'mc {tag}', mc)} +- {it.num(f'mc {tag} se', se)}"])
            series.setdefault(case, []).append((u0, pf_form, r.pf, mc))
    it.lines.append(f"Rigid quasi-static rail model (RailQuasiStaticLimitState: A and the three "
                    "coefficient factors), 160 km/h, alpha_w = 0, constant speed; line "
                    f"sampling with {cfg.rail_lines} lines (95 % interval), conditional Monte "
                    f"Carlo with {cfg.rail_mc_samples} factor samples (+- one standard error) "
                    "as the reference:")
    it.lines.append("")
    it.lines += _md_table(["track", "u0 (m/s)", "FORM", "line sampling [95 %]",
                           "conditional MC"], rows)
    ratios = [a / c for s in series.values() for _, a, _, c in s
              if math.isfinite(a) and c > 1e-9]
    worst = max(abs(math.log(r)) for r in ratios) if ratios else math.nan
    it.numbers["worst FORM/MC log ratio"] = worst
    it.lines += ["", f"Largest |ln(FORM / MC)| where MC > 1e-9: {fmt(worst)}."]
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    fig = Figure(figsize=(7, 4.5))
    ax = fig.add_subplot(1, 1, 1)
    for case, pts in series.items():
        u = [p[0] for p in pts]
        ax.semilogy(u, [p[1] for p in pts], "o-", label=f"{case}: FORM")
        ax.semilogy(u, [p[2] for p in pts], "x--", label=f"{case}: line sampling")
    ax.semilogy(TABLE61_U0, TABLE61_PF, "k^", label="table 6.1 P_f (curve, inner)")
    ax.set_xlabel("u0 (m/s, at 4.6 m)")
    ax.set_ylabel("P_G")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    path = Path(figures) / "rail_form_ls.png"
    save_figure(fig, path)
    it.figures.append(path)
    dyn = _rail_dynamic_form(it, catalogue, cfg, progress)
    it.summary = ("FORM = LS (figures)", f"max |ln(FORM/MC)| {fmt(worst)}", dyn)
    it.why = ("The project's rail limit state here is quasi-static and rigid, smooth in its "
              "four inputs, so FORM is expected to agree; it is constant speed (the "
              "dissertation's figure 6.2 is with acceleration: the dynamic table).  On the "
              "dynamic limit state FORM's error is that of a limit state curving away from "
              "the design point (the gust amplitude and the coefficient factors multiply); "
              "line sampling along the FORM direction is the reference there, the builder's "
              "line sampling (along A, stopped at its cov target) the surfaces' own estimate.")
    return it


# cases of FORM on the dynamic rail limit state: label, track case, a_c (m/s^2), u0 (m/s)
RAIL_DYNAMIC_FORM = (("straight, +1 m/s^2 (figure 6.2)", "straight", 1.0, (16.0, 20.0, 24.0)),
                     ("curve inner (figure 6.19)", "curve_inner", 0.0, (14.0, 16.0, 18.0)))


def _rail_dynamic_form(it, catalogue, cfg, progress):
    """FORM with a restart against line sampling on ``RailGustLimitState`` (figures 6.2, 6.19).

    Per case and ``u0``: ``form_restarts`` (two design points sought, restart from the mirror
    image; forward differences of 0.05 in standard space, the simulation being smooth at that
    scale), the builder's ``estimate_point`` (line sampling along ``A``, cov target of
    ``cfg.dyn_settings`` without the relaxation below 1e-4) and line sampling with
    ``cfg.rail_lines`` lines along the FORM direction (all crossings), the reference.  Under
    ``quick``: the straight case at one ``u0`` with at most 8 FORM iterations.  Returns the
    summary text.
    """
    import warnings

    from cw_ros.reliability.form import form_restarts
    from cw_ros.surfaces.dynamic import estimate_point
    from cw_ros.surfaces.limit_state import RailGustLimitState
    from cw_ros.vehicles.rail_vehicle import RailVehicle
    coach = RailVehicle.from_vehicle(catalogue["train"])
    settings = dataclasses.replace(cfg.dyn_settings, relaxed_below=0.0)
    cases = RAIL_DYNAMIC_FORM[:1] if cfg.quick else RAIL_DYNAMIC_FORM
    max_iter = 8 if cfg.quick else 25
    rows, ratios, seconds = [], [], 0
    for c, (label, track, a_c, u0s) in enumerate(cases):
        for k, u0 in enumerate(u0s[1:2] if cfg.quick else u0s):
            ls = RailGustLimitState(coach, u0, V160, 0.0, track, Z0, acceleration=a_c)
            t0 = time.perf_counter()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)   # reported in the table
                f = form_restarts(ls, ls.variables, fd_step=0.05, max_iter=max_iter,
                                  tol_g=1e-3, tol_u=1e-3)
            first = f.points[0]
            second = f.points[1] if len(f.points) > 1 else None
            seconds += int(second is not None and f.genuine[1])
            rec = estimate_point(ls, np.random.default_rng(np.random.SeedSequence(
                [cfg.seed, 67, c, k])), settings)
            ref = line_sampling(ls, ls.variables, cfg.rail_lines, np.random.default_rng(
                np.random.SeedSequence([cfg.seed, 68, c, k])), direction=first.alpha,
                roots="all", n_grid=9)
            tag = f"dyn {track} {u0:g}"
            if ref.pf > 0.0 and f.pf > 0.0:
                ratios.append(f.pf / ref.pf)
            x = first.design_point_x
            rows.append([label, fmt(u0), it.num(f"{tag} beta1", first.beta)
                         + ("" if first.converged else " (not converged)"),
                         f"A {fmt(float(x[0]))}, T {fmt(float(x[1]))}",
                         "none" if second is None else
                         (f"{it.num(f'{tag} beta2', second.beta)} "
                          + ("genuine" if f.genuine[1] else "not converged"
                             if not second.converged else "inside a bulge")),
                         it.num(f"{tag} form", f.pf),
                         f"{it.num(f'{tag} builder', rec['pf'])} (cov "
                         f"{it.num(f'{tag} builder cov', rec['cov'])})",
                         f"{it.num(f'{tag} ls', ref.pf)} [{it.num(f'{tag} ls lo', ref.ci[0])}, "
                         f"{it.num(f'{tag} ls hi', ref.ci[1])}]",
                         it.num(f"{tag} calls", int(f.n_calls))])
            if progress is not None:
                progress(f"    rail dynamic FORM {track} u0 {u0:g}: FORM {f.pf:.3g}, LS "
                         f"{ref.pf:.3g}, builder {rec['pf']:.3g} "
                         f"({time.perf_counter() - t0:.0f} s)")
    it.lines += ["", "Dynamic rail limit state (RailGustLimitState: the multibody coach, eq. "
                 "5.5, 1-cos gust with A and T, three coefficient factors; 160 km/h at the "
                 "gust's onset): FORM with a restart from the mirror image of the first design "
                 "point on the deflated limit state (cw_ros.reliability.form.form_restarts; "
                 f"at most {max_iter} iterations each), the union of the genuine points; the "
                 "builder's line sampling (estimate_point, cov target "
                 f"{settings.target_cov:g}, at most {settings.max_lines} lines); line sampling "
                 f"along the FORM direction ({cfg.rail_lines} lines, all crossings, 95 % "
                 "interval) as the reference"
                 + (" (--quick: one case, one u0)" if cfg.quick else "") + ":", ""]
    it.lines += _md_table(["case", "u0 (m/s)", "beta 1st", "1st design point", "2nd (restart)",
                           "FORM P_G", "builder LS", "LS along FORM [95 %]", "FORM calls"],
                          rows)
    worst = max(abs(math.log(r)) for r in ratios) if ratios else math.nan
    it.numbers["dyn worst FORM/LS log ratio"] = worst
    it.lines += ["", f"Largest |ln(FORM / LS along FORM)| on the dynamic limit state: "
                 f"{fmt(worst)}.  Genuine second design points found by the restart: "
                 f"{it.num('dyn genuine second points', seconds)} of {len(rows)} (a restart "
                 "that ends on the first point's bulge found none from the mirror image; the "
                 "rail limit state has one mode, eq. 5.5, so a second point would be a second "
                 "branch of it)."]
    return f"max |ln(FORM/LS)| {fmt(worst)}"


def item_rail_accel(catalogue, cfg, progress=None):
    """Rail: acceleration vs constant vs deceleration (figure 6.3), dynamic limit state."""
    from cw_ros.surfaces.dynamic import RailGustLimitState, estimate_point
    from cw_ros.vehicles.rail_vehicle import RailVehicle
    it = Item("rail_accel", "Rail: acceleration, constant speed, deceleration",
              "figure 6.3; text lines 2333 and 2343",
              "a_c = +-1 m/s^2 from 160 km/h: acceleration gives the highest P_G (higher "
              "relative wind), deceleration the lowest; values only in the figure.")
    coach = RailVehicle.from_vehicle(catalogue["train"])
    u0s = (24.0,) if cfg.quick else (20.0, 24.0, 28.0)
    rows, ordered = [], 0
    for k, u0 in enumerate(u0s):
        ps = {}
        for a in (1.0, 0.0, -1.0):
            ls = RailGustLimitState(coach, u0, V160, 0.0, "straight", acceleration=a)
            # the same lines for the three (common random numbers): the order is the model's
            rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, 64, k]))
            rec = estimate_point(ls, rng, cfg.dyn_settings)
            ps[a] = rec["pf"]
            if progress is not None:
                progress(f"  rail u0 {u0:g}, a {a:+g}: P_G {rec['pf']:.3g}")
        order = ps[1.0] > ps[0.0] > ps[-1.0]
        ordered += int(order)
        rows.append([fmt(u0), it.num(f"accelerating {u0:g}", ps[1.0]),
                     it.num(f"constant {u0:g}", ps[0.0]), it.num(f"braking {u0:g}", ps[-1.0]),
                     "AC > const > DE" if order else "other"])
    it.lines.append("Dynamic rail limit state (cw_ros.surfaces.limit_state.RailGustLimitState: "
                    "the multibody coach, eq. 5.5, straight track, 160 km/h at the gust's "
                    "onset, then +-1 m/s^2), estimate_point with the same lines for the three "
                    "cases:")
    it.lines.append("")
    it.lines += _md_table(["u0 (m/s)", "P_G accelerating", "P_G constant", "P_G braking",
                           "order"], rows)
    it.summary = ("AC > const > DE", "not computed (no speed change in the quasi-static model)",
                  f"AC > const > DE at {it.num('ordered count', ordered)} of {len(rows)} u0")
    it.why = ("The direction follows from the relative wind of the faster (or slower) train; "
              "the speed changes from the gust's onset on, an assumption (the text gives no "
              "time origin).")
    return it


def item_rail_sides(catalogue, cfg, progress=None):
    """Rail on the curve: wind from the inner against the outer side (figure 6.21)."""
    from cw_ros.surfaces.dynamic import RailGustLimitState, estimate_point
    from cw_ros.vehicles.rail_vehicle import RailVehicle
    it = Item("rail_sides", "Rail on the curve: wind from the inner and the outer side",
              "figure 6.21; text line 2493 (and the note near table 6.1, line 2505-2510)",
              "R = 2000 m, h_t = 100 mm: wind from the **inner side** (same direction as the "
              "unbalanced acceleration) increases the failure probability; values only in the "
              "figure.")
    train = catalogue["train"]
    rows = []
    for k, u0 in enumerate(TABLE61_U0 + (22.0, 24.0, 26.0)):
        ps = []
        for side in (1, -1):
            ls = RailQuasiStaticLimitState(train, u0, V160, 1.0 / R_CURVE, CANT, side)
            pf, _ = ls.conditional_mc(cfg.rail_mc_samples, np.random.default_rng(
                np.random.SeedSequence([cfg.seed, 63, k])))
            ps.append(pf)
        rows.append([fmt(u0), it.num(f"inner {u0:g}", ps[0]), it.num(f"outer {u0:g}", ps[1]),
                     "inner" if ps[0] > ps[1] else "outer"])
    it.lines.append(f"Rigid quasi-static rail model, 160 km/h, conditional Monte Carlo "
                    f"({cfg.rail_mc_samples} factor samples, the same for both sides):")
    it.lines.append("")
    it.lines += _md_table(["u0 (m/s)", "P_G inner", "P_G outer", "worse"], rows)
    n_inner = int(sum(r[3] == "inner" for r in rows))
    # the dynamic limit state, the same lines for both sides (common random numbers); 160
    # km/h (cant deficiency, a_y = +0.33 m/s^2) and, as a check of the sign, the standing
    # train (cant excess, a_y = -0.65 m/s^2), where the outer side must be the worse
    coach = RailVehicle.from_vehicle(catalogue["train"])
    cases = ((V160, 20.0), (0.0, 30.0)) if cfg.quick else \
        ((V160, 16.0), (V160, 20.0), (V160, 24.0), (0.0, 26.0), (0.0, 30.0))
    dyn, n_dyn = [], 0
    for k, (v0, u0) in enumerate(cases):
        ps = []
        for track in ("curve_inner", "curve_outer"):
            rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, 65, k]))
            ps.append(estimate_point(RailGustLimitState(coach, u0, v0, 0.0, track), rng,
                                     cfg.dyn_settings)["pf"])
            if progress is not None:
                progress(f"  rail {track} v0 {v0 * 3.6:g} km/h, u0 {u0:g}: P_G {ps[-1]:.3g}")
        worse = "inner" if ps[0] > ps[1] else "outer"
        expected = "inner" if v0 > 0 else "outer"
        n_dyn += int(worse == expected and v0 > 0)
        dyn.append([fmt(v0 * 3.6), fmt(u0), it.num(f"dynamic inner {v0:g} {u0:g}", ps[0]),
                    it.num(f"dynamic outer {v0:g} {u0:g}", ps[1]), worse])
    n_fast = sum(1 for v0, _ in cases if v0 > 0)
    it.lines += ["", "Dynamic limit state (cw_ros.surfaces.limit_state.RailGustLimitState, "
                 "multibody coach, eq. 5.5), estimate_point with the same lines for both "
                 "sides; 160 km/h (cant deficiency) and, as a check of the sign, the standing "
                 "train (cant excess, a_y = -0.65 m/s^2, where the outer side must be the "
                 "worse):", ""]
    it.lines += _md_table(["v0 (km/h)", "u0 (m/s)", "P_G inner", "P_G outer", "worse"], dyn)
    it.summary = ("inner worse", f"inner worse at {it.num('inner worse count', n_inner)} of "
                  f"{len(rows)} u0",
                  f"inner worse at {it.num('dynamic inner worse count', n_dyn)} of {n_fast} "
                  "u0 at 160 km/h")
    it.why = ("Agrees in direction: with cant deficiency (a_y > 0 at 160 km/h on this curve) "
              "the inner wheels are already unloaded, so wind pushing outwards adds to it; "
              "standing (cant excess) the outer side is the worse, as figure 4.28 implies. "
              "Text line 2497 names the sides the other way round (\"when a_y > 0, the wind "
              "coming from the outer side will increase the unbalanced force\"); the project "
              "follows figure 4.28, line 2493 and the conclusions (line 2817), which agree "
              "with each other. The dynamic model before version 0.2 read the leeward wheels "
              "for wind from the outer side and never failed there; this table is the check "
              "that would have shown it.")
    return it


def item_table61(catalogue, cfg, progress):
    """Table 6.1 with and without turbulence."""
    from cw_ros.aero.coefficients import coefficients_for
    from cw_ros.vehicles import rail_vehicle as rv
    from cw_ros.vehicles.track import track_plane_accelerations
    from cw_ros.wind.gust_parameters import normalised_amplitude
    it = Item("table61", "Table 6.1: the curve at 160 km/h, with and without turbulence",
              "table 6.1 (line 2516); text line 2505",
              "R = 2000 m, h_t = 100 mm, 160 km/h, wind from the inner side: P_f = "
              + ", ".join(f"{p:.2e}" for p in TABLE61_PF) + " at u0 = 12, 14, 16, 18, 20 m/s; "
              "with nonstationary turbulence P_f,turb = "
              + ", ".join(f"{p:.2e}" for p in TABLE61_TURB) + "; with track irregularity "
              "P_f,irr = " + ", ".join(f"{p:.2e}" for p in TABLE61_IRR) + ".")
    train = catalogue["train"]
    coeffs = coefficients_for("train")
    mbs = rv.RailVehicle.from_vehicle(train)
    a_y, a_z = track_plane_accelerations(V160, 1 / R_CURVE, CANT)

    def flexible_dq(u):
        exc = rv.excitation_from_wind(np.array([[u]]), V160, 0.0, coeffs, a_y=a_y, a_z=a_z)
        _, _, q_in = rv.static_equilibrium(mbs, *exc[0, 0, :3], a_y=float(a_y),
                                           a_z=float(a_z))
        return 1.0 - q_in / mbs.static_wheel_load

    limit = train.wheel_unloading_limit
    u_flex = optimize.brentq(lambda u: flexible_dq(u) - limit, 5.0, 60.0, xtol=1e-6)
    rows = []
    tail = normalised_amplitude().sf
    for k, u0 in enumerate(TABLE61_U0):
        ls = RailQuasiStaticLimitState(train, u0, V160, 1.0 / R_CURVE, CANT, 1)
        mc, se = ls.conditional_mc(cfg.rail_mc_samples, np.random.default_rng(
            np.random.SeedSequence([cfg.seed, 64])))
        p_flex = float(tail(max(u_flex - u0, 0.0) / ls.sigma))
        # the critical total wind that would give table 6.1's P_f under the project's gust
        # amplitude model (one critical wind, A half-normal with sigma_u' of eq. 2.76)
        implied = u0 + ls.sigma * float(normalised_amplitude().isf(TABLE61_PF[k]))
        rows.append([fmt(u0), f"{TABLE61_PF[k]:.2e}", it.num(f"rigid {u0:g}", mc),
                     it.num(f"flex {u0:g}", p_flex), it.num(f"implied {u0:g}", implied),
                     f"{TABLE61_TURB[k]:.2e}"])
    it.lines.append(f"Project: rigid quasi-static model with coefficient scatter (conditional MC, "
                    f"{cfg.rail_mc_samples} samples, one seed for all u0) and the multibody "
                    f"coach's static equilibrium with nominal coefficients (critical total wind "
                    f"{it.num('flex critical wind', u_flex)} m/s, suspension shift and roll "
                    "included), gust amplitude half-normal (eq. 2.74-2.76) at 4.6 m:")
    it.lines.append("")
    it.lines += _md_table(["u0 (m/s)", "table 6.1 P_f", "rigid + scatter", "flexible nominal",
                           "critical total wind implied by P_f (m/s)", "table 6.1 P_f,turb"],
                          rows)
    spread = [it.numbers[f"implied {u:g}"] for u in TABLE61_U0]
    it.lines += ["", "The implied column inverts table 6.1's P_f under the project's amplitude "
                 "model (P = 2 Phi(-(u_c - u0) / sigma_u'), eq. 2.74-2.76 at 4.6 m): one coach "
                 "with one critical wind would give one number; it runs from "
                 f"{fmt(min(spread))} to {fmt(max(spread))} m/s, so the dissertation's P_f "
                 "rises more slowly with u0 than any single-critical-wind model with this "
                 "sigma_u' can: the dissertation's scatter (gust amplitude, its coefficient "
                 "distributions) must be wider than the project's."]
    turb = _table61_turbulence(it, catalogue, cfg, progress)
    it.lines += ["", "With track irregularity: **not computed** in this report: "
                 "bench/compare_rail_table61.py estimates it on six track samples (too slow "
                 "for this report)."]
    it.summary = ("P_f 2.55e-3 at 16 m/s", f"{rows[2][2]} (rigid), {rows[2][3]} (flexible) "
                  "at 16 m/s", turb)
    it.why = ("The dissertation's coach (its multibody model in Adams, line 2481) is not "
              "reproduced exactly: the project's train coefficients are estimates and its "
              "multibody coach is a reduced model in the lateral-vertical-roll plane (body and "
              "one lumped running gear, cw_ros.vehicles.rail_vehicle); both the rigid and the "
              "flexible model use the quasi-steady load at the gust's peak, i.e. a long gust.")
    return it


def _table61_turbulence(it, catalogue, cfg, progress):
    """Table 6.1's case on the dynamic rail limit state without and with turbulence.

    ``RailGustLimitState`` on ``curve_inner`` at 160 km/h: the 1-cos gust (A, T, three
    coefficient factors) and the constrained gust on NONAR turbulence (``turbulence=True``:
    A, the factors and one standard normal per wind sample), both by subset simulation with
    ``cfg.dyn_settings.subset_samples`` per level (the same estimator for both; line sampling
    along ``A`` missed the failure domain in the 285 dimensions with turbulence at 12-14 m/s,
    P_G 0 and 3e-14 against 4e-8 and 6e-6 without).  Under ``quick``: u0 = 16 m/s only.
    Returns the summary text.
    """
    from cw_ros.reliability.subset_simulation import subset_simulation
    from cw_ros.surfaces.limit_state import RailGustLimitState
    from cw_ros.vehicles.rail_vehicle import RailVehicle
    coach = RailVehicle.from_vehicle(catalogue["train"])
    n_level = cfg.dyn_settings.subset_samples
    u0s = (16.0,) if cfg.quick else TABLE61_U0
    rows = []
    for u0 in u0s:
        k = TABLE61_U0.index(u0)
        ps = {}
        for turbulence in (False, True):
            ls = RailGustLimitState(coach, u0, V160, 0.0, "curve_inner", Z0,
                                    turbulence=turbulence)
            t0 = time.perf_counter()
            r = subset_simulation(ls, ls.variables, n_level, np.random.default_rng(
                np.random.SeedSequence([cfg.seed, 69, k, int(turbulence)])))
            rec = {"pf": r.pf, "cov": r.cov, "method": r.method, "n_calls": r.n_calls}
            ps[turbulence] = rec
            if progress is not None:
                progress(f"    table 6.1 dynamic u0 {u0:g}, turbulence {turbulence}: P_G "
                         f"{rec['pf']:.3g} (cov {rec['cov']:.3g}, {rec['n_calls']} calls, "
                         f"{time.perf_counter() - t0:.0f} s)")
        p0, p1 = ps[False]["pf"], ps[True]["pf"]
        ratio = p1 / p0 if p0 > 0.0 else math.nan
        rows.append([fmt(u0), f"{TABLE61_PF[k]:.2e}", f"{TABLE61_TURB[k]:.2e}",
                     fmt(TABLE61_TURB[k] / TABLE61_PF[k]),
                     f"{it.num(f'dyn {u0:g}', p0)} "
                     f"(cov {it.num(f'dyn {u0:g} cov', ps[False]['cov'])})",
                     f"{it.num(f'dyn turb {u0:g}', p1)} (cov "
                     f"{it.num(f'dyn turb {u0:g} cov', ps[True]['cov'])})",
                     it.num(f"dyn turb ratio {u0:g}", ratio)])
    it.lines += ["", "With turbulence, dynamic rail limit state (RailGustLimitState, curve "
                 f"inner, 160 km/h; subset simulation, {n_level} samples per level, p0 = 0.1): "
                 "the 1-cos gust against the constrained gust on NONAR turbulence (eq. 2.50-2.55, "
                 "2.59; one standard normal per wind sample)"
                 + (" (--quick: u0 = 16 m/s only)" if cfg.quick else "") + ":", ""]
    it.lines += _md_table(["u0 (m/s)", "table 6.1 P_f", "table 6.1 P_f,turb",
                           "dissertation ratio", "project 1-cos gust", "project turbulence",
                           "project ratio"], rows)
    r16 = it.numbers.get("dyn turb ratio 16", math.nan)
    return (f"turbulence / 1-cos {fmt(r16)} at 16 m/s (dissertation "
            f"{fmt(TABLE61_TURB[2] / TABLE61_PF[2])})")


def item_morris(catalogue, cfg, progress):
    """The Morris ranking A, C_Mx, T (figures 6.26-6.29)."""
    from cw_ros.surfaces.limit_state import GustLimitState
    from cw_ros.vehicles.ranking import load_model
    it = Item("morris", "Morris screening: A, C_Mx, T",
              "figures 6.26-6.29; text lines 2561-2563",
              "Curve, 160 km/h, u0 = 16 m/s, wind from the outer (6.26) and the inner side "
              "(6.27): the gust amplitude **A** is by far the most influential input, then "
              "**C_Mx** and the gust duration **T**.")
    train = catalogue["train"]
    rows = []
    for label, side in (("rail, outer side", -1), ("rail, inner side", 1)):
        ls = RailQuasiStaticLimitState(train, 16.0, V160, 1.0 / R_CURVE, CANT, side)
        r = morris(ls, ls.variables, cfg.morris_trajectories,
                   np.random.default_rng(np.random.SeedSequence([cfg.seed, 65, side + 1])))
        rows.append([label + " (quasi-static; no T in it)",
                     ", ".join(f"{n} {it.num(f'{label} {n}', r.mu_star[r.names.index(n)])}"
                               for n in r.ranking)])
    progress("  Morris on the dynamic truck limit state")
    truck = load_model(catalogue["truck"])
    ls = GustLimitState(truck, 20.0, V60, 0.0, 0.9, Z0)
    r = morris(ls, ls.variables, cfg.morris_trajectories,
               np.random.default_rng(np.random.SeedSequence([cfg.seed, 66])))
    rows.append(["road: truck, dynamic, 20 m/s, 60 km/h, dry",
                 ", ".join(f"{n} {it.num(f'truck {n}', r.mu_star[r.names.index(n)])}"
                           for n in r.ranking)])
    it.lines.append(f"Morris elementary effects (eq. 6.8-6.9) in standard normal space, "
                    f"{cfg.morris_trajectories} trajectories, 4 levels; inputs by mu* (mean "
                    "|effect|), most important first:")
    it.lines.append("")
    it.lines += _md_table(["limit state", "ranking (mu*)"], rows)
    first = [row[1].split(" ")[0] for row in rows]
    n_a = int(sum(f == "A" for f in first[:2]))
    it.summary = ("A >> C_Mx, T", f"A first in {it.num('A first count', n_a)} of 2 rail cases",
                  f"truck: {first[2]} first")
    it.why = ("The rail limit state the project can screen is quasi-static (no gust duration), "
              "so T cannot appear there; the dynamic road limit state carries T.  Where a "
              "wheel has lifted the dynamic g is flat but for a small term in A (SEVERITY, "
              "cw_ros.surfaces.limit_state), so effects there fall on A alone.  The dynamic rail "
              "limit state (RailGustLimitState, with A and T) is not screened in this report.  "
              "u_C_Mx is the rolling "
              "moment's own scatter after its correlation with the side force "
              "(side_roll_correlation, an estimate).")
    return it


# ------------------------------------------------------------------------ the report
def _surfaces(surfaces_dir):
    shipped = SHIPPED
    folder = Path(surfaces_dir) if surfaces_dir else shipped
    out, moved = {}, []
    for n in ORDER_CLASSES + ("train",):
        path = folder / f"{n}.npz"
        if not surfaces_dir and (shipped / "quasi_static" / f"{n}.npz").exists():
            # a class whose shipped default is the dynamic model (issue 10, item 5) keeps
            # its quasi-static surface in config/surfaces/quasi_static/
            path = shipped / "quasi_static" / f"{n}.npz"
            moved.append(n)
        out[n] = load_surface(path)
        if out[n].metadata.get("model") != "quasi-static":
            raise ValueError(f"{path}: the report compares the quasi-static surfaces, this one "
                             f"is {out[n].metadata.get('model')!r}; give --surfaces FOLDER of "
                             "quasi-static ones")
    return out, (folder, moved)


def _qs_folder(source):
    """The folder of the quasi-static road surfaces that ``_surfaces`` read."""
    folder, moved = source
    return folder / "quasi_static" if moved else folder


def _built_surfaces():
    """The shipped default surfaces built by simulation (issue 10, item 5), by class name."""
    shipped = SHIPPED
    out = {}
    for n in ORDER_CLASSES + ("train",):
        path = shipped / f"{n}.npz"
        if path.exists():
            s = load_surface(path)
            if s.metadata.get("model") == "dynamic":
                out[n] = s
    return out


def build_report(quick=False, figures="docs/figures/fidelity", surfaces_dir=None,
                 seed=20151214, out="docs/fidelity.md", progress=None):
    """Compute every item, write the Markdown to ``out`` (atomically) and the figures.

    Parameters
    ----------
    quick : bool
        Coarse grids and few samples (``_config``): minutes instead of tens of minutes.
    figures : path
        Folder of the PNG figures.
    surfaces_dir : path, optional
        Folder of the quasi-static surfaces (default ``config/surfaces/quasi_static`` for the
        classes whose shipped default is built by simulation).  The shipped surfaces built by
        simulation (``_built_surfaces``) are read beside them whatever this folder.
    seed : int
        Root seed of every random draw in the report.
    out : path or None
        Markdown file; None: not written.
    progress : callable, optional
        Called with one line of text per step.

    Returns
    -------
    Report
    """
    progress = progress or (lambda text: None)
    t0 = time.perf_counter()
    cfg = _config(quick, seed)
    figures = Path(figures)
    figures.mkdir(parents=True, exist_ok=True)
    surfaces, source = _surfaces(surfaces_dir)
    built = _built_surfaces()
    catalogue = load_catalogue(default_vehicle_directory(), ORDER_CLASSES + ("train",))
    steps = [("car", lambda: item_car(surfaces, catalogue, cfg, progress, built)),
             ("trailer", lambda: item_trailer(surfaces, catalogue, cfg, progress, built)),
             ("ordering", lambda: item_ordering(surfaces, catalogue, cfg, figures, progress,
                                                built)),
             ("storm order", lambda: item_storm_order(_qs_folder(source), built, progress)),
             ("truck angle", lambda: item_truck_angle(catalogue, cfg, figures, progress,
                                                      built)),
             ("mass and height", lambda: item_mass_height(catalogue, cfg, progress)),
             ("rail FORM/LS", lambda: item_rail_form_ls(catalogue, cfg, figures, progress)),
             ("rail acceleration", lambda: item_rail_accel(catalogue, cfg, progress)),
             ("rail sides", lambda: item_rail_sides(catalogue, cfg, progress)),
             ("table 6.1", lambda: item_table61(catalogue, cfg, progress)),
             ("Morris", lambda: item_morris(catalogue, cfg, progress))]
    items, timings = [], {}
    for name, fn in steps:
        t = time.perf_counter()
        progress(f"{name} ...")
        items.append(fn())
        timings[name] = time.perf_counter() - t
        progress(f"{name}: {timings[name]:.0f} s")
    # the car's characteristic curves per speed, dry and wet (figures 7.8, 7.11)
    for cond in ("dry", "wet"):
        path = figures / f"car_speeds_{cond}.png"
        save_figure(speed_figure(surfaces["car"], cond, [v / 3.6 for v in (30, 60, 80, 100,
                                                                             120)]), path)
        items[0].figures.append(path)
    seconds = time.perf_counter() - t0
    md = _markdown(items, cfg, source, seconds, timings, out, figures)
    if out is not None:
        write_text_atomic(out, md)
    return Report(items, md, seconds, quick)


def _markdown(items, cfg, source, seconds, timings, out, figures):
    base = Path(out).parent if out is not None else Path(".")
    folder, moved = source
    if moved and len(moved) == len(ORDER_CLASSES) + 1:
        where = (f"`{_rel(folder / 'quasi_static', base)}` (the shipped defaults in "
                 f"`{_rel(folder, base)}` are built by simulation)")
    else:
        where = f"`{_rel(folder, base)}`" + (
            f" ({', '.join(moved)}: `{_rel(folder / 'quasi_static', base)}`, the shipped "
            "default there being the dynamic model)" if moved else "")
    lines = ["# Fidelity report: the project's numbers beside the dissertation's", "",
             "Generated by `crosswind surfaces fidelity"
             + (" --quick" if cfg.quick else "") + f"` (`cw_ros.batch.fidelity`, seed "
             f"{cfg.seed}) on {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} "
             f"UTC in {seconds:.0f} s; every project number below was computed by that run.  "
             f"Dissertation: {DISSERTATION}.", "",
             f"Quasi-static surfaces: {where}.  Dynamic settings: "
             f"{dataclasses.asdict(cfg.dyn_settings)}, at most {cfg.dyn_max_points} u0 per "
             "case.  u0 is the 10-min mean at each class's reference height over z0 = "
             "0.05 m unless a column says 10 m (the dissertation does not state its height).",
             ""]
    if cfg.quick:
        lines += ["**--quick run**: coarse grids and few samples; the numbers show the "
                  "structure, not the project's best estimates.", ""]
    lines += ["## Summary", ""]
    lines += _md_table(["item", "source", "dissertation", "project quasi-static",
                        "project dynamic"],
                       [[f"[{it.title}](#{it.key})", it.source.split(";")[0], *it.summary]
                        for it in items])
    for it in items:
        lines += ["", f'<a id="{it.key}"></a>', "", f"## {it.title}", "",
                  f"*Dissertation* ({it.source}): {it.published}", ""]
        lines += [x for x in it.lines]
        for path in it.figures:
            lines += ["", f"![{Path(path).stem}]({_rel(path, base)})"]
        if it.why:
            lines += ["", f"*Where and why the project differs*: {it.why}"]
    lines += ["", "## Run time", ""]
    lines += _md_table(["item", "seconds"], [[k, f"{v:.0f}"] for k, v in timings.items()])
    return "\n".join(lines) + "\n"


def _rel(path, base):
    try:
        return os.path.relpath(Path(path).resolve(), Path(base).resolve())
    except ValueError:
        return str(path)
