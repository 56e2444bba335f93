"""Surfaces by simulation: P_G per grid point with the dynamic road models (chapters 5 and 7).

Each grid point ``(u0, v0, alpha_w, condition)`` is one limit state
(``cw_ros.surfaces.limit_state.GustLimitState``) and one reliability estimate:

1. **Direction.**  At the first point of a column (the largest ``u0`` of a ``(v0, alpha_w,
   condition)`` line) the important direction is, by default, the gust amplitude's axis: the
   dissertation's Morris ranking puts ``A`` first (figures 6.26-6.29), and a full FORM search
   for the car at 20 m/s, 60 km/h, dry (7200 calls, 100 s, not converged) ended at
   ``u_A = 2.9`` of ``|u*| = 3.1``.  ``Settings.direction`` selects a presample
   (``presample_direction``) or a short FORM search (eq. 5.10-5.11) instead; both were worse
   at the car's 22 m/s point with 20 samples or 2 steps (they pointed along the coefficient
   factors).  Line sampling is unbiased for any direction; the direction only sets its
   variance, which the reported cov shows.  FORM alone is never
   reported as the estimate: the failure domain is a union of modes (eq. 5.6) and FORM has no
   error estimate (``cw_ros.reliability.form``).
2. **Line sampling** (eq. 5.15-5.16) along it, in batches of ``Settings.lines`` until the
   coefficient of variation is at most ``Settings.target_cov`` or ``Settings.max_lines`` are
   used.  **Adaptive** (``Settings.adapt_direction``, ``Settings.adapt_rule`` "plane"): after
   each batch a hyperplane is fitted through the crossings found along the current direction
   (``plane_normal``, total least squares) and the direction turns to its normal when that is
   more than 3 deg away; the next batch starts its secant search at the plane's distance from
   the origin.  For a linear limit state the normal is the design direction and every later
   line gives the exact answer; for a curved one it is the mean normal where the lines meet
   the limit state.  When the turn is more than 20 deg, the lines so far are a **pilot** and
   are left out of the estimate (each batch is unbiased given its direction, which depends
   only on earlier batches; pooled along a direction that far off, the heavy-tailed pilot
   lines would dominate the variance).  Why: along the amplitude axis alone the line
   probabilities are heavy-tailed where the coefficient factors matter, and the estimate
   can stop at its target cov while it is low -- the dynamic train, straight track,
   +1 m/s^2, 16 m/s, 160 km/h: 80 lines gave 3.0e-4 at cov 0.20 against 6.4e-4 +- 4.5 % by
   importance sampling at the FORM design point; with the plane 7.1e-4, 6.3e-4, 6.0e-4 (cov
   0.05-0.10, about 470 calls each, seeds 1-3).  The previous rule (de Angelis, Patelli &
   Beer 2015, Structural Safety 52, 170-182: turn to the nearest crossing found, lines
   pooled; ``adapt_rule`` "nearest") gave 1.7e-3 (subset simulation), 5.7e-4, 6.0e-4 there,
   and on a concave paraboloid 50 deg off the axis (a test) 0.35-1.12 x the closed form with
   6 of 10 seeds handed over, against 0.50-1.17 x, all by line sampling, in 44 % of the calls:
   in 7 dimensions every crossing is at least |u_perp| (about 2.4) from the origin, so the
   nearest one is a noisy direction.  Only while the estimate so far is below
   ``Settings.adapt_below`` (1e-2): above it the amplitude axis is good enough.
   Every line is also checked on ``Settings.check_points`` points for a second crossing
   (``line_sampling(check_points=...)``); such lines are solved with all their roots.
3. **Hand-over.**  If more than ``HANDOVER_FRACTION`` of the lines cross more than once (the
   direction does not describe the domain) or the target cov is not reached, the point is
   estimated by **subset simulation** (eq. 5.17, ``Settings.subset_samples`` per level) instead,
   and the metadata says so per point.

Sharing along ``u0`` (P_G grows with ``u0``): a column runs from the largest ``u0`` down; each
point starts from its upper neighbour's direction (no FORM) and starts the secant search at
that neighbour's generalised index (``line_sampling(start=...)``).  Once a point's estimate
falls below ``SKIP_BELOW``, the smaller ``u0`` of the column are not simulated: they get that
point's estimate and bound (P_G is monotone in ``u0``, so that is an upper value; marked
``monotone bound`` per point).  ``bench/bench_surface_build.py`` measures the saving.

Cheaper points (measured in ``bench/bench_surface_build.py``):

- **Screen where P_G = 1.**  Where the upper neighbour's estimate is 1 (or at a column's first
  point), the first batch's lines are first evaluated on line sampling's check grid only
  (``_screen``); if every line fails on all of it, line sampling would return 1, and so does
  the screen at ``lines x check_points`` short calls (records stop at the first failure)
  instead of the root searches.  Marked ``line_sampling (grid fails)`` per point.
- **Bisection of the run of P_G = 1** (``Settings.bisect``).  A column's largest ``u0``
  are often all at P_G = 1 (12 of 25 for the car with light trailer at 60 km/h, 30 deg, wet).
  Below a point at 1 the screen is tried by bisection instead of at every point: the lowest
  ``u0`` it finds at 1 and the ones probed get the screen's record, the points between them
  are 1 by monotonicity in ``u0`` (what ``enforce_monotone`` would make of them anyway;
  marked ``SATURATED``), and the column goes on point by point below the lowest.  Each probe
  draws its column's lines, so a record does not depend on the order of the probes, and the
  points below the run are the same as point by point (tested).  For that column, 12 points
  at 1 take 4 probes at 1 and 2 that stop at their near end, instead of 12 probes.
- **Relaxed cov far below the warning levels.**  Below ``Settings.relaxed_below`` (1e-4, 50 x
  below the advisory level) the target cov is ``Settings.relaxed_cov`` -- only where the upper
  neighbour's upper bound is below ``RELAXED_GUARD`` (1e-3), so that monotonicity in ``u0``
  bounds the point below the levels whatever its own estimate says (a first batch along a
  poor direction can be low by 100 x at cov 0.4: the oblique test, seed 9).  An estimate below
  ``PROBABILITY_FLOOR`` (no line, or hardly one, crossed) is taken under the same guard only,
  and otherwise handed to subset simulation; the estimate's cov
  (and so its upper bound) is stored per point and the worst one in the metadata.  Each
  line's crossing is found to ``xtol`` 1e-2 (3 % on its probability at c = 3, a tenth of
  the target cov's spread).
- **Short records** (``GustLimitState(fast=True)``): each sample ends ``SETTLE`` s after its
  own gust and at its first failure.

Options of the limit state (``Settings``): rail (``RailGustLimitState``: straight track and the
R = 2000 m curve with 100 mm cant, wind from the inner or outer side, as conditions), the
vehicle's acceleration or braking (``acceleration``, section 6.1.1), a site-calibrated gust
amplitude (``gust_model``, section 7.2) and the constrained gust on NONAR turbulence
(``turbulence``).

Common random numbers along ``u0``: every point of a column draws from the column's seed, so the
same lines are used at every ``u0`` and each line starts its secant search at its own root of
the upper neighbour (the root moves little between neighbouring ``u0``).

Determinism: every point's random numbers come from its column's seed,
``SeedSequence([seed, crc32(class), i_v, i_a, i_c])``, and a column's only input from
other points is its upper neighbour's direction, index and roots, which the progress files store
exactly (JSON floats round-trip), so the result is the same for any number of workers and
after any interruption.  Progress: one JSON file per column in ``<out>.progress/``, rewritten
atomically after every finished point; a rerun continues from the last finished point.
"""

import dataclasses
import datetime
import json
import math
import warnings
import zlib
from pathlib import Path

import numpy as np
from scipy import stats

from cw_ros.files import write_atomic
from cw_ros.reliability.form import form
from cw_ros.reliability.line_sampling import line_sampling
from cw_ros.reliability.result import generalised_beta
from cw_ros.reliability.subset_simulation import subset_simulation
from cw_ros.surfaces.limit_state import (RAIL_TRACKS, GustLimitState,
                                         RailGustLimitState)
from cw_ros.surfaces.recording import SampleRecorder
from cw_ros.surfaces.scheduling import run_columns
from cw_ros.vehicles.road_vehicle import FRICTION

# per kind, so that a change of one kernel does not retire the other's surfaces.  Rail 0.2:
# wind from the outer side loads its own side (0.1 read the leeward wheels there); subset
# simulation stops at the floor.  Road 0.3: the integration step by the rule of
# cw_ros.vehicles.integration_step (0.2 ran 2 ms at every speed, unstable with the driver below
# about 40 km/h) and the braked standing vehicle at v0 = 0 (0.2: driving at 1 m/s).  The car
# with trailer's held form came after the truck, the van and the car were built with 0.3 (the
# bus in part); it changes no number of theirs, nor of a driving combination (bit for bit),
# and no trailer was built before it, so the road model stays 0.3.
MODEL_VERSIONS = {"road": "0.3", "rail": "0.2"}
HANDOVER_FRACTION = 0.3   # lines with several crossings above which subset simulation takes over
SKIP_BELOW = 1e-10        # P_G below which smaller u0 are bounded by monotonicity (module notes)
PROBABILITY_FLOOR = 1e-12
#: relative spread of g over a subset level's samples within which g counts as one value (the
#: wind along the road: the kernels' arithmetic leaves the same margin 1 ulp apart, 0.2 and
#: 0.19999999999999998, found on the staged car with trailer; exact equality took those
#: points for a stagnated subset simulation with the zero-failure bound 3 / N = 1.5e-2)
G_CONSTANT_RTOL = 1e-9
SATURATED = "monotone bound (P_G = 1 below)"   # a point between two screened at P_G = 1
# |dg/dc| assumed for a warm start on the neighbour's roots: it only places the secant's second
# point (g / slope beyond the first); an estimate, about the combined g's fall per unit of c
# near the crossings of the car and the truck (0.45 over c = 0..2.5 for the car at 24 m/s)
WARM_SLOPE = 0.2
EARLY_HANDOVER = 2.0      # projected cov / target above which line sampling stops early
LINE_C_MAX = 8.0          # line_sampling's default search range |c| <= c_max
# adaptive lines ("plane"): the fitted normal turns the direction when it is more than 3 deg
# off, and the lines so far are dropped from the estimate as a pilot when it is more than 20
# deg off (for a linear limit state one line's cov at beta 2.5 is 0.25 at 5 deg, 1.2 at 20 deg,
# 4.9 at 50 deg: Phi(-(beta - t sin th) / cos th), t standard normal)
TURN_COS = math.cos(math.radians(3.0))
RESET_COS = math.cos(math.radians(20.0))
# the upper neighbour's upper bound below which a point may use the relaxed cov target: a
# fifth of the lowest warning level (advisory 5e-3, cw_ros.warning.policies)
RELAXED_GUARD = 1e-3


@dataclasses.dataclass(frozen=True)
class Settings:
    """Method settings of a dynamic build (recorded in the surface metadata)."""

    lines: int = 20              # lines per batch
    max_lines: int = 80
    target_cov: float = 0.2      # on P_G; 0.2 gives a 95 % interval of about x/ 1.5
    check_points: int = 7        # per line, for second crossings
    direction: str = "amplitude"  # or "presample", "form" (module notes, step 1)
    form_iterations: int = 4
    presample: int = 20          # standard normal samples for the direction (presample_direction)
    form_halvings: int = 2       # Armijo trials per step (each costs d+1 simulations)
    # on each line's crossing: pf_i off by about c xtol relative, 3 % at c = 3 (a tenth of
    # target_cov)
    xtol: float = 1e-2
    form_fd_step: float = 0.05   # standard-normal units; the simulation is smooth at that scale
    subset_samples: int = 200    # per level
    confidence: float = 0.95     # one-sided upper bound
    share: bool = True           # direction and bracket from the upper neighbour
    # below this P_G the target cov is ``relaxed_cov``: 1e-4 is 50 x below the lowest warning
    # level (advisory 5e-3, section 7.4.2, cw_ros.warning.policies); there an estimate only has
    # to show how far below the levels it is, and its upper bound carries its cov (estimate)
    relaxed_below: float = 1e-4
    relaxed_cov: float = 1.0
    screen: bool = True          # first batch's lines at their near end first (module notes)
    bisect: bool = True          # bisect a column's run of P_G = 1 (module notes)
    adapt_direction: bool = True  # adaptive line sampling (module notes, step 2) ...
    adapt_below: float = 1e-2    # ... while the estimate so far is below this ...
    adapt_rule: str = "plane"    # ... turning to the crossings' normal (or "nearest")
    acceleration: float = 0.0    # a_c in m/s^2 from the gust's onset (section 6.1.1; limit_state)
    # a site gust model (section 7.2, `crosswind site calibrate`), its JSON text, for the gust
    # amplitude instead of eq. 2.74 (empty: eq. 2.74); the text keeps a build's key exact
    gust_model: str = ""
    # the constrained gust on NONAR turbulence (eq. 2.50-2.55, 2.59) instead of the 1-cos gust,
    # the turbulence as one standard normal per wind sample (limit_state module notes)
    turbulence: bool = False

    def check(self):
        """Validate; returns self."""
        if self.direction not in ("amplitude", "presample", "form"):
            raise ValueError(f"direction must be amplitude, presample or form, got "
                             f"{self.direction!r}")
        if self.lines < 2 or self.max_lines < self.lines:
            raise ValueError(f"lines must be >= 2 and <= max_lines, got {self.lines}, "
                             f"{self.max_lines}")
        if not 0.0 < self.target_cov < 1.0:
            raise ValueError(f"target_cov must be in (0, 1), got {self.target_cov!r}")
        if not (0.0 <= self.relaxed_below < 1.0 and self.relaxed_cov >= self.target_cov):
            raise ValueError(f"relaxed_below must be in [0, 1) and relaxed_cov >= target_cov, "
                             f"got {self.relaxed_below!r}, {self.relaxed_cov!r}")
        if self.adapt_rule not in ("plane", "nearest"):
            raise ValueError(f"adapt_rule must be 'plane' or 'nearest', got "
                             f"{self.adapt_rule!r}")
        if not 0.0 < self.adapt_below <= 1.0:
            raise ValueError(f"adapt_below must be in (0, 1], got {self.adapt_below!r}")
        if not 0.5 < self.confidence < 1.0:
            raise ValueError(f"confidence must be in (0.5, 1), got {self.confidence!r}")
        if not (math.isfinite(self.acceleration) and abs(self.acceleration) <= 5.0):
            raise ValueError(f"acceleration must be in [-5, 5] m/s^2, got {self.acceleration!r}")
        if self.subset_samples % 10 or self.subset_samples < 20:
            raise ValueError(f"subset_samples must be a multiple of 10 and >= 20, got "
                             f"{self.subset_samples}")
        return self


# Presets: the grid and the settings.  ``ci`` is sized for the test suite (a few seconds to a
# minute per class on 2 cores); ``default`` is the shipped grid: u0 and alpha_w as the
# quasi-static surfaces, v0 every 20 km/h (10 km/h there).  Measured on the quasi-static
# surfaces (the critical wind at P 5e-3, 1e-2, 2e-2 of every class at the 10-km/h nodes from
# the 20-km/h grid against the full one): at most 0.45 m/s off, 95 % within 0.03 m/s; u0 every
# 4 m/s would be up to 0.6 m/s off and too high on average (+0.15 m/s: log P is concave in
# u0), alpha_w every 30 deg up to 30 m/s off: both kept.
PRESETS = {
    "ci": dict(mean_speed=np.array([18.0, 30.0]), vehicle_speed=np.array([60.0, 100.0]) / 3.6,
               wind_angle=np.deg2rad([0.0, 30.0]), conditions=("dry", "wet"),
               settings=Settings(lines=6, max_lines=6, target_cov=0.9, check_points=3,
                                 presample=12, subset_samples=50)),
    "default": dict(mean_speed=np.arange(2.0, 50.0 + 1e-9, 2.0),
                    vehicle_speed=np.r_[np.arange(0.0, 120.0 + 1e-9, 20.0), 130.0] / 3.6,
                    wind_angle=np.deg2rad(np.arange(-90.0, 90.0 + 1e-9, 15.0)),
                    conditions=("dry", "wet"), settings=Settings()),
}


# Rail: the quasi-static train grid (0-300 km/h) and the three track cases (RAIL_TRACKS)
RAIL_PRESETS = {
    "ci": dict(mean_speed=np.array([22.0, 34.0]), vehicle_speed=np.array([120.0, 200.0]) / 3.6,
               wind_angle=np.deg2rad([0.0, 30.0]), conditions=tuple(RAIL_TRACKS),
               settings=PRESETS["ci"]["settings"]),
    "default": dict(mean_speed=np.arange(2.0, 50.0 + 1e-9, 2.0),
                    vehicle_speed=np.arange(0.0, 300.0 + 1e-9, 20.0) / 3.6,
                    wind_angle=np.deg2rad(np.arange(-90.0, 90.0 + 1e-9, 15.0)),
                    conditions=tuple(RAIL_TRACKS), settings=Settings()),
}


def model_version(kind):
    """The dynamic model's version for a vehicle kind (``MODEL_VERSIONS``)."""
    return MODEL_VERSIONS[kind]


def preset_for(vehicle, name):
    """The grid and settings of preset ``name`` for a catalogue vehicle (road or rail)."""
    presets = RAIL_PRESETS if vehicle.kind == "rail" else PRESETS
    if name not in presets:
        raise ValueError(f"unknown preset {name!r}; known: {', '.join(presets)}")
    return presets[name]


def make_limit_state(kind, model, u0, v0, alpha, condition, roughness_length, settings,
                     amplitude=None):
    """The limit state of one grid point: road (``GustLimitState``) or rail."""
    if kind == "rail":
        return RailGustLimitState(model, u0, v0, alpha, condition, roughness_length,
                                  acceleration=settings.acceleration, amplitude=amplitude,
                                  turbulence=settings.turbulence)
    return GustLimitState(model, u0, v0, alpha, FRICTION[condition], roughness_length,
                          amplitude=amplitude, turbulence=settings.turbulence,
                          acceleration=settings.acceleration)


def site_amplitudes(settings, vehicle_class, mean_speed, roughness_length):
    """Per-u0 amplitude distributions of ``settings.gust_model`` and their record.

    ``(None, eq. 2.74 record)`` without one.  The site model's speeds are converted from the
    class's reference height to the site's (``cw_ros.surfaces.build``, as the quasi-static
    build does).
    """
    from cw_ros.aero.coefficients import coefficients_for
    from cw_ros.surfaces.build import _site_amplitudes
    from cw_ros.wind.site_calibration import parse_site_model
    if not settings.gust_model:
        return [None] * len(mean_speed), {"kind": "half-normal", "equations": "2.74-2.76"}
    model = parse_site_model(json.loads(settings.gust_model))
    z = coefficients_for(vehicle_class).reference_height
    return _site_amplitudes(model, mean_speed, z, roughness_length)


def point_seed(seed, vehicle_class, index):
    """The seed sequence of a column (index (i_v, i_a, i_c)) or of any other index tuple."""
    return np.random.SeedSequence([int(seed), zlib.crc32(vehicle_class.encode())]
                                  + [int(i) for i in index])


def _upper(pf, cov, confidence):
    """One-sided lognormal upper bound ``pf exp(z s)``, ``s^2 = ln(1 + cov^2)``, clipped."""
    if pf <= 0.0:
        return 1.0 if not math.isfinite(cov) else 0.0
    if not math.isfinite(cov):
        return 1.0
    z = stats.norm.isf(1.0 - confidence)
    return float(min(1.0, pf * math.exp(z * math.sqrt(math.log1p(cov * cov)))))


def presample_direction(limit_state, rng, n):
    """Important direction from ``n`` standard normal samples.

    The mean of the fifth closest to failure (lowest ``g``), normalised.

    The direction of the mean of (near-)failure samples is the choice of Koutsourelakis,
    Pradlwarter & Schueller (2004, section 4); with few or no failures among ``n`` the samples
    of lowest ``g`` stand in for them.  Measured here against a short FORM search (2 iHL-RF
    steps): FORM pointed along the coefficient factors at the car's 22 m/s point, the
    presample along the gust amplitude; line sampling is unbiased either way, only its
    variance depends on the direction.
    """
    from cw_ros.reliability.variables import limit_state_in_standard_space
    G = limit_state_in_standard_space(limit_state, limit_state.variables)
    u = rng.standard_normal((int(n), limit_state.variables.dim))
    g = G(u)
    k = max(2, int(n) // 5)
    mean = u[np.argsort(g, kind="stable")[:k]].mean(axis=0)
    norm = float(np.linalg.norm(mean))
    if not np.isfinite(norm) or norm == 0.0:
        return np.eye(u.shape[1])[0], "amplitude axis"
    return mean / norm, "presample"


def _screen(ls, rng, settings, direction):
    """The first batch's lines on line sampling's check grid; a record if all fail there.

    Line sampling's first action is to draw its ``settings.lines`` lines from ``rng``; a copy
    of ``rng`` draws the same lines here.  Each is evaluated at its near end ``c = -c_max``
    (for the amplitude axis: the gust amplitude at zero, the mean wind alone) and, if every
    one fails there, on the rest of the ``check_points`` grid of ``[-c_max, c_max]`` that
    line sampling checks for second crossings.  If every line fails on its whole grid, line
    sampling would find no crossing and no safe point: each line's probability is
    ``1 - Phi(-c_max) = 1`` and so is the estimate, returned here without the root searches
    (with ``fast`` records failing samples stop early, so these calls are short).  Otherwise
    None, and ``rng`` is untouched.
    """
    import copy

    from cw_ros.reliability.variables import limit_state_in_standard_space
    probe = copy.deepcopy(rng)
    a = np.asarray(direction, dtype=float)
    a = a / np.linalg.norm(a)
    u = probe.standard_normal((settings.lines, ls.variables.dim))
    u_perp = u - np.outer(u @ a, a)
    G = limit_state_in_standard_space(ls, ls.variables)
    if not np.all(G(u_perp - LINE_C_MAX * a) <= 0.0):
        return None
    grid = np.linspace(-LINE_C_MAX, LINE_C_MAX, max(int(settings.check_points), 2))[1:]
    points = (u_perp[:, None, :] + grid[None, :, None] * a).reshape(-1, a.size)
    if not np.all(G(points) <= 0.0):
        return None
    rng.bit_generator.state = probe.bit_generator.state   # as line sampling would leave it
    return {"pf": 1.0, "cov": 0.0, "upper": 1.0, "method": "line_sampling (grid fails)",
            "lines": settings.lines, "multiple_crossings": 0,
            "beta": float(generalised_beta(1.0 - 1e-16)), "slope": 0.0,
            "roots": [[None] * settings.lines]}


def plane_normal(points):
    """The hyperplane ``n . u = b`` through crossings of the limit state: ``(n, b)`` or None.

    ``points`` are crossings in standard normal space.  Total least squares: ``n`` is the
    right singular vector of the centred points with the smallest singular value, oriented
    away from the origin (``b >= 0``: the origin is safe).  For a linear limit state
    ``b - n . u`` every crossing lies on the plane, so the fit is exact from ``d + 1`` points
    in general position; for a curved one it is the mean normal over where the lines meet it.
    Needs more than ``d + 2`` points (None otherwise: with the turbulence variables, hundreds
    of dimensions, the direction never turns).  ``b`` is clipped to ``LINE_C_MAX``.
    """
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[0] <= points.shape[1] + 2:
        return None
    centre = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - centre, full_matrices=False)
    normal = vt[-1] if float(vt[-1] @ centre) >= 0.0 else -vt[-1]
    return normal, float(min(normal @ centre, LINE_C_MAX))


def estimate_point(limit_state, rng, settings, neighbour=None):
    """P_G of one grid point (module notes, steps 1-3).

    Parameters
    ----------
    limit_state : GustLimitState
    rng : numpy.random.Generator
    settings : Settings
    neighbour : dict, optional
        The upper neighbour's record (``direction``, ``beta``, ``slope``) to share.

    Returns
    -------
    dict
        JSON-ready record: ``pf``, ``cov``, ``upper``, ``method``, ``n_calls``, ``lines``,
        ``multiple_crossings``, ``direction``, ``beta``, ``slope``, ``direction_source``.
    """
    ls = limit_state
    variables = ls.variables
    calls0 = ls.n_calls
    start = None
    if neighbour is not None and settings.share:
        direction = np.array(neighbour["direction"], dtype=float)
        start = (neighbour["beta"], neighbour["slope"])
        source = "upper neighbour"
    elif settings.direction == "amplitude":
        direction, source = np.eye(variables.dim)[0], "amplitude axis"
    elif settings.direction == "form":
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)   # a short search, not converged
            try:
                design = form(ls, variables, max_iter=settings.form_iterations,
                              fd_step=settings.form_fd_step,
                              max_halvings=settings.form_halvings)
                direction, source = design.alpha, "FORM"
                start = (design.beta, design.details["gradient_norm"])
            except ValueError:   # a flat g at the start: fall back on the amplitude axis
                direction, source = np.eye(variables.dim)[0], "amplitude axis"
    else:
        direction, source = presample_direction(ls, rng, settings.presample)
    # the screen can only succeed where the upper neighbour (larger u0) was at 1 (monotone)
    if settings.screen and (neighbour is None or neighbour["pf"] >= 1.0):
        screened = _screen(ls, rng, settings, direction)
        if screened is not None:
            return dict(screened, n_calls=int(ls.n_calls - calls0),
                        direction=[float(v) for v in direction], direction_source=source)
    p_lines, multi, n_lines, roots = [], 0, 0, []
    pf, cov = 0.0, float("inf")
    previous = (neighbour or {}).get("roots") if settings.share else None

    # the relaxed target only where monotonicity in u0 already bounds the point far below the
    # levels: its upper neighbour's upper bound below RELAXED_GUARD (an estimate of its own
    # could be low by far more than its cov says, module notes)
    guarded = neighbour is not None and settings.share and neighbour["upper"] < RELAXED_GUARD

    def target(pf):
        if guarded and pf < settings.relaxed_below:
            return settings.relaxed_cov
        return settings.target_cov

    nearest = math.inf      # distance of the nearest crossing found (adapt_rule "nearest")
    surface = []            # the crossings of the lines along the current direction ("plane")
    adapted = False
    pilot = 0               # lines of batches along a direction turned away from ("plane")
    batch_direction = []    # the direction each batch ran along
    for batch in range(settings.max_lines // settings.lines):
        if previous is not None and batch < len(previous) and previous[batch] is not None \
                and not adapted:
            # the same lines as the upper neighbour (common random numbers along the column):
            # start each line at its own root there; lines without one start at 0
            start = (np.array([0.0 if c is None else c for c in previous[batch]]),
                     WARM_SLOPE)
        r = line_sampling(ls, variables, settings.lines, rng, direction=direction,
                          start=start, check_points=settings.check_points,
                          xtol=settings.xtol)
        batch_direction.append(direction)
        roots.append([None if not np.isfinite(c) else float(c) for c in r.details["roots"]])
        p_lines.append(r.details["line_probabilities"])
        multi += r.details["lines_multiple_crossings"]
        n_lines += settings.lines
        crossing = r.details["crossings"]
        surface.append(crossing[np.all(np.isfinite(crossing), axis=1)])
        p = np.concatenate(p_lines)
        if settings.adapt_direction and float(p.mean()) < settings.adapt_below:
            if settings.adapt_rule == "nearest":
                norm = np.linalg.norm(crossing, axis=1)
                norm = np.where(np.isfinite(norm) & (norm > 0.0), norm, np.inf)
                k = int(np.argmin(norm))
                if norm[k] < nearest:
                    nearest = float(norm[k])
                    direction, start = crossing[k] / norm[k], (nearest, WARM_SLOPE)
                    adapted = True
            else:
                turned = plane_normal(np.concatenate(surface))
                cosine = float(np.dot(turned[0], direction)) if turned else 1.0
                if cosine < TURN_COS:
                    direction, start = turned[0], (turned[1], WARM_SLOPE)
                    adapted = True
                if cosine < RESET_COS:
                    # the lines so far were a pilot far off the limit state's normal: the
                    # estimate is made of lines along the new direction from here on
                    # (conditionally unbiased given it; module notes)
                    pilot += p.size
                    p_lines, surface = [], []
            if adapted and "adaptive" not in source:
                source += ", adaptive"
            if not p_lines:
                continue
        pf = float(p.mean())
        cov = float(p.std(ddof=1) / math.sqrt(p.size) / pf) if pf > 0.0 else float("inf")
        if cov <= target(pf) or pf < PROBABILITY_FLOOR:
            break
        # cov falls as 1/sqrt(lines): hand over at once where even max_lines would leave it
        # above EARLY_HANDOVER x the target (the methods are unbiased either way; this only
        # saves the lines that would be discarded)
        if cov * math.sqrt((n_lines - pilot) / (settings.max_lines - pilot)) \
                > EARLY_HANDOVER * target(pf):
            break
        if multi > HANDOVER_FRACTION * n_lines:
            break
    # no lines along the final direction (its last batch turned it), or an estimate below the
    # floor (no line or hardly one crossed): no evidence that P_G is small unless the direction
    # is right, so taken only where monotonicity bounds the point (as the relaxed target);
    # otherwise subset simulation, which needs no direction
    unfounded = not p_lines or (pf < PROBABILITY_FLOOR and not guarded)
    # the roots a lower neighbour can start from: batches run along the final direction
    roots = [r if np.array_equal(d, direction) else None
             for r, d in zip(roots, batch_direction)]
    method = "line_sampling"
    upper = None
    if (multi > HANDOVER_FRACTION * n_lines or unfounded
            or (cov > target(pf) and pf >= PROBABILITY_FLOOR)):
        pf, cov, method, upper = _subset_estimate(ls, rng, settings)
    if upper is None:
        upper = _upper(pf, cov, settings.confidence)
    if pf <= 0.0 and neighbour is not None and settings.share:
        # no failure seen here: the bound from this point's own samples is weak (1 from line
        # sampling, the zero-failure bound from subset simulation), while P_G grows with u0, so
        # the upper neighbour's bound holds too (only here: the minimum of two bounds covers
        # less than either, so it is not taken where this point has evidence of its own)
        upper = min(upper, neighbour["upper"])
    beta = generalised_beta(min(max(pf, PROBABILITY_FLOOR), 1.0 - 1e-16))
    slope = start[1] if start is not None and np.ndim(start[0]) == 0 else 0.0
    return {"pf": pf, "cov": cov if math.isfinite(cov) else None,
            "upper": upper, "method": method,
            "n_calls": int(ls.n_calls - calls0), "lines": n_lines,
            "multiple_crossings": int(multi), "direction": [float(v) for v in direction],
            "beta": float(beta), "slope": float(slope), "direction_source": source,
            "roots": roots}


def _subset_estimate(ls, rng, settings):
    """``(pf, cov, method, upper)`` by subset simulation; ``upper`` None unless pf is 0.

    Without a failing sample the estimate is 0 and its cov undefined; the bound is then that
    of zero failures among the last level's ``N`` samples, ``-ln(1 - confidence) / N`` (3 / N
    at 95 %), times the probability of the levels reached -- unless ``g`` took one value on
    every sample of that level (to ``G_CONSTANT_RTOL``, the kernels' rounding): the limit
    state does not depend on its inputs there (the wind along the road, ``alpha_w = +-90
    deg``, has no cross component, so no side force, rolling or yawing moment: ``g`` is the
    same 0.2 for every input), and P_G = 0 exactly.
    """
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", RuntimeWarning)
        # no level beyond the one that bounds P_G below the floor: the surface keeps nothing
        # smaller (at a column's top point that never fails, 11-12 levels instead of 20,
        # about 2 000 of 4 200 calls at N = 200)
        s = subset_simulation(ls, ls.variables, settings.subset_samples, rng,
                              confidence=settings.confidence, stop_below=PROBABILITY_FLOOR,
                              return_samples=True)
    pf, cov = float(s.pf), float(s.cov)
    if pf > 0.0:
        upper = None
    elif np.ptp(s.g_values) <= G_CONSTANT_RTOL * abs(s.g_values[0]) and s.g_values[0] > 0.0:
        return 0.0, float("inf"), "subset_simulation (g constant)", 0.0
    else:
        reached = float(np.prod(s.details["level_probabilities"]))
        upper = min(1.0, reached * -math.log1p(-settings.confidence) / s.g_values.size)
    for w in caught:
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return pf, cov, "subset_simulation", upper


def _atomic_json(path, obj):
    write_atomic(path, lambda fh: json.dump(obj, fh, allow_nan=False, sort_keys=True),
                 binary=False)


def _column(job, on_point=None):
    """Run one column (all u0 at one v0, alpha_w, condition), from the largest u0 down.

    ``on_point(iu)`` is called after each newly finished point (progress reports).
    """
    (vehicle_path, vehicle_class, mean_speed, v0, alpha, condition, index, seed, settings,
     roughness_length, progress_path, max_points, threads) = job
    if threads:
        import numba
        numba.set_num_threads(threads)
    from cw_ros.vehicles.catalogue import load_vehicle
    from cw_ros.vehicles.rail_vehicle import RailVehicle
    from cw_ros.vehicles.ranking import load_model
    settings = Settings(**settings)
    progress_path = Path(progress_path)
    done = {}
    if progress_path.exists():
        try:
            record = json.loads(progress_path.read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise ValueError(f"{progress_path}: unreadable progress file ({exc}); delete it "
                             "to recompute this column") from None
        if record.get("key") != job_key(job):
            raise ValueError(f"{progress_path}: written by a build with other settings; "
                             "delete the progress folder or use the same options")
        done = {int(k): v for k, v in record["points"].items()}
    vehicle = load_vehicle(vehicle_path)
    model = RailVehicle.from_vehicle(vehicle) if vehicle.kind == "rail" else load_model(vehicle)
    iv, ia, ic = index
    amplitudes, _ = site_amplitudes(settings, vehicle_class, mean_speed, roughness_length)
    neighbour = None
    new_points = 0

    def point(iu):
        ls = make_limit_state(vehicle.kind, model, mean_speed[iu], v0, alpha, condition,
                              roughness_length, settings, amplitudes[iu])
        # the column's seed: the same lines at every u0 (common random numbers, so the roots
        # of the upper neighbour are brackets here)
        rng = np.random.default_rng(point_seed(seed, vehicle_class, (iv, ia, ic)))
        ls = SampleRecorder(ls)   # the build log's samples; changes no value
        return ls, rng

    def save(finished):
        nonlocal new_points
        new_points += len(finished)
        _atomic_json(progress_path, {"key": job_key(job),
                                     "points": {str(k): v for k, v in done.items()}})
        if on_point is not None:
            for iu in finished:
                on_point(iu)

    iu = len(mean_speed) - 1
    while iu >= 0:
        if iu in done:
            neighbour = done[iu]
            iu -= 1
            continue
        if max_points is not None and new_points >= max_points:
            return False
        if settings.share and settings.screen and settings.bisect \
                and neighbour is not None and neighbour["pf"] >= 1.0:
            # the upper neighbour is at P_G = 1: bisect for the lowest u0 the screen finds
            # at 1 (module notes); the points between are 1 by monotonicity in u0
            lowest, probes = _saturated_bisection(iu, neighbour, point, settings)
            if lowest <= iu:
                for j in range(iu, lowest - 1, -1):
                    done[j] = probes.get(j) or dict(probes[min(k for k in probes if k < j)],
                                                    method=SATURATED, n_calls=0, lines=0,
                                                    multiple_crossings=0, samples=None)
                save(range(iu, lowest - 1, -1))
                neighbour = done[lowest]
                iu = lowest - 1
                continue
        if settings.share and neighbour is not None and neighbour["pf"] < SKIP_BELOW:
            rec = dict(neighbour, method="monotone bound", n_calls=0, lines=0,
                       multiple_crossings=0, samples=None)
        else:
            ls, rng = point(iu)
            rec = estimate_point(ls, rng, settings, neighbour)
            rec["samples"] = ls.record()
        done[iu] = rec
        neighbour = rec
        save([iu])
        iu -= 1
    return True


def _saturated_bisection(top, neighbour, point, settings):
    """The lowest index in ``[0, top]`` whose screen finds P_G = 1, by bisection.

    ``point(i)`` gives the (recording) limit state and the column's generator at index ``i``.

    ``neighbour`` (index ``top + 1``) is at P_G = 1.  Returns ``(lowest, probes)``: ``lowest``
    is ``top + 1`` when the screen at ``top`` does not find 1; ``probes`` maps each probed
    index that the screen found at 1 to its record (what :func:`estimate_point` returns there
    with a P_G = 1 upper neighbour).  Every probe draws its column's lines, so a probe's record
    does not depend on the order of the probes.
    """
    probes = {}
    lo, hi = -1, top + 1          # hi: lowest index known at 1 (top + 1, the neighbour)
    # probe top first: in most columns P_G = 1 ends within a few points of the neighbour
    trial = top
    while hi - lo > 1:
        ls, rng = point(trial)
        calls0 = ls.n_calls
        direction = np.array(neighbour["direction"], dtype=float)
        rec = _screen(ls, rng, settings, direction)
        if rec is None:
            lo = trial
        else:
            probes[trial] = dict(rec, n_calls=int(ls.n_calls - calls0),
                                 direction=[float(v) for v in direction],
                                 direction_source="upper neighbour", samples=ls.record())
            hi = trial
        if lo == top:
            break
        trial = (lo + hi) // 2
    return hi, probes


def column_job(vehicle, mean_speed, v0, alpha, condition, index, seed, settings,
               roughness_length, progress_path, max_points=None, threads=0):
    """The job tuple of one column for ``_column``.

    Picklable: the workers re-read the vehicle from ``vehicle.path``; ``settings`` as
    ``dataclasses.asdict(Settings)``.
    """
    return (str(vehicle.path), vehicle.vehicle_class, [float(u) for u in mean_speed],
            float(v0), float(alpha), condition, tuple(int(i) for i in index), int(seed),
            settings, float(roughness_length), str(progress_path), max_points, threads)


def column_records(progress_path, n):
    """The ``n`` point records of a finished column's progress file, in u0 order."""
    points = json.loads(Path(progress_path).read_text())["points"]
    return [points[str(iu)] for iu in range(n)]


def column_values(records):
    """``(estimate, bound)`` of a column's points as a surface stores them.

    The estimate floored at ``PROBABILITY_FLOOR``, the bound at least the estimate, both at
    most 1; the monotone enforcement along u0 comes after (``surface.enforce_monotone``).
    """
    p = np.array([min(max(r["pf"], PROBABILITY_FLOOR), 1.0) for r in records])
    up = np.array([min(max(r["upper"], q), 1.0) for r, q in zip(records, p)])
    return p, up


def rebuild_column(surface, index, work_dir):
    """Rebuild one column ``(i_v, i_a, i_c)`` of a dynamic surface as its build made it.

    With the settings, seed and roughness its metadata record, through ``_column``: what a
    full build gives there.

    Returns ``(estimate, bound, records)``: the values as the builder stores them, monotone
    along u0 (``surface.enforce_monotone``), and the column's point records.
    """
    from cw_ros.surfaces.surface import enforce_monotone
    from cw_ros.vehicles.catalogue import default_vehicle_directory, load_catalogue
    meta = surface.metadata
    name = surface.vehicle_class
    vehicle = load_catalogue(default_vehicle_directory(), [name])[name]
    iv, ia, ic = index
    progress = Path(work_dir) / f"v{iv}_a{ia}_c{ic}.json"
    _column(column_job(vehicle, surface.mean_speed, surface.vehicle_speed[iv],
                       surface.wind_angle[ia], surface.conditions[ic], index, meta["seed"],
                       meta["samples"]["settings"], meta["roughness_length"], progress))
    records = column_records(progress, surface.mean_speed.size)
    p, up, _ = enforce_monotone(*column_values(records))
    return p, up, records


def job_key(job):
    """What a column's result depends on (checked when resuming)."""
    (vehicle_path, vehicle_class, mean_speed, v0, alpha, condition, index, seed, settings,
     roughness_length) = job[:10]
    return json.dumps([vehicle_class, list(map(float, mean_speed)), float(v0), float(alpha),
                       condition, list(index), int(seed), settings, float(roughness_length),
                       MODEL_VERSIONS, Path(vehicle_path).read_text()], sort_keys=True)


def build_dynamic_surface(vehicle, out_path, mean_speed, vehicle_speed, wind_angle,
                          conditions=None, settings=None, seed=20150101,
                          roughness_length=0.05, workers=1, max_points=None, preset=None,
                          scheduler=None, on_progress=None):
    """Build the P_G surface of one road class by simulation (module notes).

    Parameters
    ----------
    vehicle : cw_ros.vehicles.catalogue.Vehicle
        A road class (``vehicle.path`` is re-read in the workers).
    out_path : path
        The surface file to be written; the progress folder is ``<out_path>.progress``.
    mean_speed, vehicle_speed, wind_angle : array_like
        Grid axes (m/s at the class's reference height, m/s, rad), each >= 2 values.
    conditions : sequence of str, optional
        Road conditions (``road_vehicle.FRICTION``; default dry, wet) or, for rail, track
        cases (``limit_state.RAIL_TRACKS``; default all three).
    settings : Settings
    seed : int
    roughness_length : float
        ``z0`` in m (eq. 2.76).
    workers : int
        Processes (1: in this process).  The result does not depend on it.
    max_points : int, optional
        Stop each column after this many new points and return None (for tests of resuming).
    scheduler : str or distributed.Client, optional
        Run the columns on a Dask cluster (``cw_ros.surfaces.scheduling``); the result does
        not depend on it.
    on_progress : callable, optional
        ``on_progress(done, total, point)`` (``scheduling.run_columns``).

    Returns
    -------
    Surface or None
        None when stopped by ``max_points`` (progress kept).
    """
    from cw_ros.surfaces.surface import Surface, enforce_monotone

    rail = vehicle.kind == "rail"
    known = RAIL_TRACKS if rail else FRICTION
    if conditions is None:
        conditions = tuple(RAIL_TRACKS) if rail else ("dry", "wet")
    settings = (settings or Settings()).check()
    _, gust_meta = site_amplitudes(settings, vehicle.vehicle_class, mean_speed,
                                   roughness_length)
    unknown = [c for c in conditions if c not in known]
    if unknown:
        raise ValueError(f"unknown {'track case' if rail else 'road condition'} {unknown[0]!r}"
                         f" for {vehicle.vehicle_class}; known: {', '.join(known)}")
    u0 = np.asarray(mean_speed, dtype=float)
    v0 = np.asarray(vehicle_speed, dtype=float)
    alpha = np.asarray(wind_angle, dtype=float)
    workers = int(workers)
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    out_path = Path(out_path)
    progress = Path(str(out_path) + ".progress")
    progress.mkdir(parents=True, exist_ok=True)
    conditions = tuple(conditions)
    sdict = dataclasses.asdict(settings)
    threads = 1 if workers > 1 or scheduler is not None else 0
    jobs = [column_job(vehicle, u0, v, a, c, (iv, ia, ic), seed, sdict, roughness_length,
                       progress / f"v{iv}_a{ia}_c{ic}.json", max_points, threads)
            for iv, v in enumerate(v0) for ia, a in enumerate(alpha)
            for ic, c in enumerate(conditions)]
    finished = run_columns(jobs, _column, workers, scheduler, on_progress)
    if not all(finished):
        return None
    shape = (u0.size, v0.size, alpha.size, len(conditions))
    p = np.empty(shape)
    up = np.empty(shape)
    methods, calls, multi, worst_cov = {}, 0, 0, 0.0
    for j in jobs:
        iv, ia, ic = j[6]
        records = column_records(j[10], u0.size)
        p[:, iv, ia, ic], up[:, iv, ia, ic] = column_values(records)
        for rec in records:
            methods[rec["method"]] = methods.get(rec["method"], 0) + 1
            calls += rec["n_calls"]
            multi += rec["multiple_crossings"]
            if rec["cov"] is not None and rec["method"] != "monotone bound":
                worst_cov = max(worst_cov, rec["cov"])
    p_m, up_m, report = enforce_monotone(p, up)
    metadata = {
        "model": "dynamic",
        "model_version": model_version(vehicle.kind),
        "method": "per grid point: line sampling along the direction of Settings.direction "
                  "with a second-crossing check, subset simulation on hand-over, a screen on "
                  "the check grid where every line fails (P_G = 1), a column's run of P_G = 1 "
                  "bisected ('monotone bound (P_G = 1 below)' between screened points), "
                  "adaptive directions below Settings.adapt_below, points below "
                  f"{SKIP_BELOW:g} bounding the smaller u0 by monotonicity ('monotone "
                  "bound'), cov target relaxed below Settings.relaxed_below (cw_ros.surfaces."
                  "dynamic); limit state cw_ros.surfaces.limit_state (1-cos gust, eq. 2.57, "
                  "amplitude eq. 2.74-2.76, duration eq. 2.77-2.79, coefficient factors, "
                  + ("rail_vehicle, eq. 5.5; track cases RAIL_TRACKS, speed v0 + a_c (t - "
                     "t_gust), section 6.1.1)" if rail else
                     "eq. 5.6; records end 3 s after each sample's gust or at its failure; "
                     "speed v0 + a_c (t - t_gust))"),
        "methods_used": methods,
        "gust_model": gust_meta,
        "vehicle_class": vehicle.vehicle_class,
        "preset": preset,
        "samples": {"limit_state_calls": int(calls), "settings": sdict},
        "lines_multiple_crossings": int(multi),
        "max_cov": float(worst_cov),
        "seed": int(seed),
        "seed_sequence": "[seed, crc32(class), i_v, i_a, i_c] per column along u0",
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "confidence_level": settings.confidence,
        "confidence_bounds": "one-sided lognormal upper bound from the estimate's cov",
        "u0_height": "the class's reference height (reference_height), as the dissertation's "
                     "model applies u0 at the vehicle (cw_ros.vehicles.road_vehicle)",
        "reference_height": float(_coefficients(vehicle).reference_height),
        "roughness_length": float(roughness_length),
        "above_range_probability": 1.0,
        "probability_floor": PROBABILITY_FLOOR,
        "vehicle_speed_floor": 0.0 if rail else 1.0,
        **({} if rail else {
            "standing": "v0 below the floor: the braked standing vehicle (road_vehicle, "
                        "Standing vehicle: held by its tyres until an axle slides, no "
                        "driver; car_trailer, Standing: the axles' split by the tyres' "
                        "lateral compliance)",
            "integration_step": "RK4, road_vehicle.integration_step at each point's slowest "
                                "speed (cw_ros.vehicles.integration_step: 2 ms where stable, "
                                "2 ms / k below)"}),
        "units": {"mean_speed": "m/s", "vehicle_speed": "m/s", "wind_angle": "rad",
                  "reference_height": "m", "roughness_length": "m"},
        "out_of_grid": "u0 above: above_range_probability; u0 below: value at the smallest u0;"
                       " v0 or alpha_w outside: maximum over that axis",
        "parameters": {"vehicle": vehicle.as_dict(),
                       "coefficients": _coefficients(vehicle).as_dict(),
                       **({"tracks": {c: dict(zip(("curvature", "cant", "wind_side"),
                                                  RAIL_TRACKS[c])) for c in conditions},
                           "acceleration": settings.acceleration} if rail else
                          {"friction": {c: FRICTION[c] for c in conditions},
                           "acceleration": settings.acceleration})},
        "monotone_enforced": {"applied": bool(report["cells"] or report["upper_cells"]),
                              **report},
    }
    return Surface(vehicle.vehicle_class, u0, v0, alpha, conditions, p_m, up_m, metadata)


def _coefficients(vehicle):
    from cw_ros.aero.coefficients import coefficients_for
    return coefficients_for(vehicle.vehicle_class)
