"""Decision policies: one anemometer's statistics to a raw warning level per vehicle class.

A policy only maps statistics to a *raw* level (plus the numbers behind it); the engine
(:mod:`cw_ros.warning.engine`) adds everything else the same way for every policy: the worst
anemometer, the hold time before a level falls, and the fail-safe rules.

``risk`` (the default) is the reliability-based scheme of section 7.4.2; the others are the
published threshold schemes of section 7.4.1 and operators' rules, for comparison and for
sites that must apply them.  Every scheme's wording is mapped to the vehicle classes and levels
in an explicit table below (``SCHEMES``); where the wording needs interpretation the entry says
how it was read.  A class that a scheme does not cover (a road scheme and ``train``, a rail
rule and road vehicles) is assessed fail-safe, never silently as safe.

Levels: 0 NONE, 1 ADVISORY, 2 RESTRICTED (with a speed limit), 3 CLOSED.

Published schemes as implemented (m/s; ">" above, ">=" from; classes: car, van, bus, truck,
car_trailer = ct, car_light_trailer = clt, train)::

    scheme          statistic  rule                                         -> classes: level
    baker           gust       > 17.5                                       -> car: ADVISORY;
                                                                               van bus truck ct clt:
                                                                               RESTRICTED 10 m/s
                               > 22.5                                       -> all road: CLOSED
    us_three_level  gust       > 15.6 dry / 13.4 other                      -> all road: ADVISORY
                               > 20.1 dry / 17.9 other                      -> ct clt: CLOSED
                               > 26.8 dry / 20.1 other                      -> truck van bus: CLOSED
                               >= 31.3 dry / 24.6 other                     -> all road: CLOSED
    wyoming         mean       > 13.4                                       -> all road: ADVISORY
                               > 17.9                                       -> van ct clt: CLOSED
                               > 20.1                                       -> truck bus: CLOSED
    great_belt      mean       >= 15                                        -> van ct clt: CLOSED;
                                                                               car bus truck:
                                                                               RESTRICTED 80 km/h
                               > 20                                         -> car bus truck:
                                                                               RESTRICTED 50 km/h
                               >= 25                                        -> all road: CLOSED
    jr_east         gust       >= 20                                        -> train: RESTRICTED
                                                                               25 km/h
                               >= 25                                        -> train: CLOSED
"""

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from cw_ros.messages import ADVISORY, CLOSED, NONE, RESTRICTED
from cw_ros.wind.profile import convert_height, turbulence_intensity

ROAD_CLASSES = ("car", "van", "bus", "truck", "car_trailer", "car_light_trailer")
VEHICLE_CLASSES = ROAD_CLASSES + ("train",)

# Peak factor g relating the peak gust to the mean, u_peak = u0 (1 + g I): used only to carry a
# site's turbulence over to a surface computed for smoother terrain.  Estimate: peak factors of a
# 3-s gust in a 10-min record are about 3-3.5 (a gust factor of 1.5-1.8 at I = 0.17-0.23,
# cf. g_f = 1.8 of ref. [34], section 2.4.1); the smaller value is used because the adjustment
# is only ever applied upwards.
PEAK_FACTOR = 3.0


@dataclass(frozen=True)
class Inputs:
    """What a policy sees for one (vehicle class, anemometer) pair.

    ``wind_angles`` holds the folded ``alpha_w`` of each carriageway (one or two values), or is
    empty when the wind direction is unknown.  ``surface`` may be None.  Speeds in m/s.
    """

    vehicle_class: str
    reference_speed: float
    anemometer: object
    snapshot: object
    wind_angles: tuple
    road_condition: str
    surface: object


@dataclass(frozen=True)
class Assessment:
    """A policy's raw answer for one class at one anemometer (fields as in ``VehicleWarning``)."""

    level: int
    failure_probability: float = math.nan
    failure_probability_upper: float = math.nan
    failure_rate: float = math.nan
    speed_limit: float = math.nan
    reason: str = ""
    fail_safe: bool = False
    wind_angle: float = math.nan
    # what the level was decided on, for ranking anemometers of equal level: P_G (risk) or the
    # scheme's statistic in m/s (threshold schemes); comparable within one policy only
    severity: float = math.nan
    # anemometer mean (m/s) at which the class reaches level 0..3 (the engine reads the one
    # above the published level, of the deciding anemometer: ``critical_wind_speed``)
    reach: tuple = (math.nan,) * 4


class Raw(NamedTuple):
    """What a policy's level rests on (``Assessment`` without the reason text and reach).

    ``severity`` and ``speed_limit`` as in :class:`Assessment` (NaN when fail-safe);
    ``detail``: the fail-safe reason, or the policy's own numbers for ``assess``.
    """

    level: int
    fail_safe: bool
    severity: float
    speed_limit: float
    detail: object


class LazyReach:
    """The winds at which a class reaches levels 0..3, each computed on first use."""

    __slots__ = ("_compute", "_values")

    def __init__(self, compute):
        self._compute, self._values = compute, {}

    def __getitem__(self, level):
        if level not in self._values:
            self._values[level] = self._compute(level)
        return self._values[level]

    def __len__(self):
        return 4

    def __iter__(self):
        return (self[i] for i in range(4))


def fold_angle(alpha):
    """Fold ``alpha_w`` into ``[-pi/2, pi/2]`` (vehicles are left-right symmetric, contract)."""
    alpha = np.asarray(alpha, dtype=float)
    return np.arctan2(np.sin(alpha), np.abs(np.cos(alpha)))


# ---------------------------------------------------------------------------- risk policy
class RiskPolicy:
    """Reliability-based levels from the P_G surfaces (section 7.4.2).

    For one class at one anemometer:

    1. ``u0`` at the surface's reference height: the anemometer's mean converted with the log
       law (eq. 2.4) over the anemometer's roughness length, times the site's shelter factor
       (wind fences, section 7.4).  If the site is more turbulent than the terrain the surface
       was computed for (measured turbulence intensity, scaled to the reference height as
       ``1 / ln(z / z0)``, or eq. 2.76 over the site's roughness, whichever is larger), ``u0``
       is raised so that the peak gust ``u0 (1 + g I)`` matches (``g = PEAK_FACTOR``); it is
       never lowered.
    2. ``P_G`` at that ``u0``, the class's reference speed, each carriageway's folded
       ``alpha_w`` (the worse one decides; the worst angle of the grid when the direction is
       unknown) and the road condition; the upper confidence bound decides unless the site
       says ``use_upper_bound: false``.
    3. Levels from ``P_G`` per gust (the "conditional failure probability" of section 7.4.2):
       below ``advisory`` (default 5e-3, the conservative safety level): NONE; from it:
       ADVISORY; from ``restricted`` (default 2e-2, the safety level): RESTRICTED with the
       speed limit at which ``P_G`` is back at the safety level (the text's "restricted to
       60 km/h when the mean wind achieves 15 m/s"); CLOSED when no speed of at least
       ``min_speed`` keeps ``P_G`` at the safety level.
    4. Failure rate ``lambda = N+ P_G`` (eq. 5.18, ``N+`` the measured zero up-crossing rate, or
       the site's ``fallback_gust_rate`` for averaged data) and the probability of a failure
       during one crossing of the exposed length at the reference speed,
       ``1 - exp(-lambda L / v)`` (eq. 5.20), reported in the reason.

    ``critical_wind_speed`` is the anemometer's mean (its own height, no shelter) at which the
    class reaches its next level, at the same angle, condition and speed.
    """

    name = "risk"
    needs_surface = True

    def __init__(self, site):
        self.site = site
        self._speed_cache = None   # (snapshot, anemometer, {surface terrain: (u0, factor)})

    def _to_surface_speed(self, inputs, surface):
        anem, snap = inputs.anemometer, inputs.snapshot
        z_ref = float(surface.metadata["reference_height"])
        z0_surface = float(surface.metadata["roughness_length"])
        u_ref = float(convert_height(snap.mean_speed, anem.height, z_ref, anem.roughness_length))
        u_ref *= self.site.shelter_factor
        i_site = turbulence_intensity(z_ref, anem.roughness_length)
        ti = getattr(snap, "turbulence_intensity", math.nan)
        if math.isfinite(ti) and ti > 0:
            # I ~ 1 / ln(z / z0): scale the measured value to the reference height
            i_site = max(i_site, ti * math.log(anem.height / anem.roughness_length)
                         / math.log(z_ref / anem.roughness_length))
        i_surface = turbulence_intensity(z_ref, z0_surface)
        factor = max(1.0, (1.0 + PEAK_FACTOR * i_site) / (1.0 + PEAK_FACTOR * i_surface))
        return u_ref * factor, factor

    def _surface_speed_of(self, inputs, surface):
        """:meth:`_to_surface_speed`, remembered for the last snapshot and anemometer.

        Every class of a site is assessed at the same snapshot in a row, and classes whose
        surfaces share a reference height and roughness share the conversion (a pure function
        of those inputs and the site, so the remembered value is the computed one).
        """
        key = (float(surface.metadata["reference_height"]),
               float(surface.metadata["roughness_length"]))
        cached = self._speed_cache
        if cached is None or cached[0] is not inputs.snapshot or \
                cached[1] is not inputs.anemometer:
            cached = self._speed_cache = (inputs.snapshot, inputs.anemometer, {})
        value = cached[2].get(key)
        if value is None:
            value = cached[2][key] = self._to_surface_speed(inputs, surface)
        return value

    def _to_anemometer_speed(self, u_surface, factor, inputs, surface):
        anem = inputs.anemometer
        z_ref = float(surface.metadata["reference_height"])
        u = u_surface / factor / self.site.shelter_factor
        return float(convert_height(u, z_ref, anem.height, anem.roughness_length))

    def raw(self, inputs):
        """The level alone: :class:`Raw` (level, fail-safe, severity, speed limit, detail).

        What :meth:`assess` decides on, without its reason text and reach; the batch
        analysis compares these between snapshots to skip evaluations that cannot change
        (:mod:`cw_ros.warning.skipping`).  ``detail`` carries what :meth:`assess` needs to
        finish the assessment (the fail-safe reason, or the interpolated numbers).
        """
        site, surface = self.site, inputs.surface
        if surface is None:
            return Raw(CLOSED, True, math.nan, math.nan,
                       f"no surface for class {inputs.vehicle_class}")
        cond = inputs.road_condition
        if cond not in surface.conditions:
            return Raw(CLOSED, True, math.nan, math.nan,
                       f"road condition {cond!r} not on the {inputs.vehicle_class} surface "
                       f"({', '.join(surface.conditions)})")
        u0, factor = self._surface_speed_of(inputs, surface)
        v_ref = inputs.reference_speed
        angles = inputs.wind_angles or tuple(surface.wind_angle.tolist())
        # point queries one by one: the surfaces' scalar path is ~10x faster than a tiny batch
        pairs = [surface.probability(u0, v_ref, float(a), cond) for a in angles]
        col = 1 if site.use_upper_bound else 0
        worst = 0   # np.argmax over the column: the first maximum, or the first NaN
        for i in range(1, len(pairs)):
            best = pairs[worst][col]
            if math.isnan(best):
                break
            if math.isnan(pairs[i][col]) or pairs[i][col] > best:
                worst = i
        alpha, p_g, p_up = angles[worst], float(pairs[worst][0]), float(pairs[worst][1])
        p_dec = p_up if site.use_upper_bound else p_g
        if not math.isfinite(p_dec):
            return Raw(CLOSED, True, math.nan, math.nan, "P_G not finite (invalid input)")
        upper = site.use_upper_bound
        th = site.thresholds
        speed_limit = math.nan
        if p_dec < th.advisory:
            level = NONE
        elif p_dec < th.restricted:
            level = ADVISORY
        else:
            v_max = surface.max_vehicle_speed(th.restricted, u0, alpha, cond, upper=upper)
            if math.isfinite(v_max) and v_max >= th.min_speed:
                level, speed_limit = RESTRICTED, min(v_max, v_ref)
            else:
                level = CLOSED
        return Raw(level, False, p_dec, speed_limit, (u0, factor, alpha, p_g, p_up))

    def assess(self, inputs):
        """Raw level of one class at one anemometer (see the class docstring)."""
        raw = self.raw(inputs)
        if raw.fail_safe:
            return Assessment(CLOSED, reason=raw.detail, fail_safe=True)
        site, surface, snap = self.site, inputs.surface, inputs.snapshot
        cond, v_ref = inputs.road_condition, inputs.reference_speed
        level, p_dec, speed_limit = raw.level, raw.severity, raw.speed_limit
        u0, factor, alpha, p_g, p_up = raw.detail
        upper = site.use_upper_bound
        th = site.thresholds
        # anemometer means at which the class reaches ADVISORY, RESTRICTED, CLOSED; computed
        # when asked for (the engine reads one of them, of the deciding anemometer only)
        def reach_level(target):
            if target == ADVISORY:
                u = surface.critical_wind_speed(th.advisory, v_ref, alpha, cond, upper=upper)
            elif target == RESTRICTED:
                u = surface.critical_wind_speed(th.restricted, v_ref, alpha, cond, upper=upper)
            elif target == CLOSED:
                slow = np.union1d(surface.vehicle_speed[surface.vehicle_speed <= th.min_speed],
                                  [th.min_speed])
                closing = [surface.critical_wind_speed(th.restricted, float(v), alpha, cond,
                                                       upper=upper) for v in slow]
                closing = [x for x in closing if math.isfinite(x)]
                u = min(closing) if closing else math.nan
            else:
                return math.nan
            return self._to_anemometer_speed(u, factor, inputs, surface) \
                if math.isfinite(u) else math.nan
        reach = LazyReach(reach_level)
        rate_source = "measured"
        gust_rate = getattr(snap, "gust_rate", math.nan)
        if not (math.isfinite(gust_rate) and gust_rate >= 0):
            gust_rate, rate_source = site.fallback_gust_rate, "fallback"
        rate = gust_rate * p_dec                                   # eq. 5.18
        crossing = -math.expm1(-rate * site.exposed_length / v_ref)  # eq. 5.20
        direction = "" if inputs.wind_angles else ", direction unknown: worst angle"
        reason = (f"risk: P_G {p_g:.2e} (upper {p_up:.2e}) at u0 {u0:.1f} m/s "
                  f"(z {surface.metadata['reference_height']:g} m, shelter "
                  f"{site.shelter_factor:g}, turbulence x{factor:.3f}), v0 {v_ref * 3.6:.0f} "
                  f"km/h, alpha_w {math.degrees(alpha):.0f} deg{direction}, {cond}; "
                  f"N+ {gust_rate:.3g}/s ({rate_source}); P per crossing {crossing:.2e}")
        if level == RESTRICTED:
            reason += f"; limit {speed_limit * 3.6:.0f} km/h keeps P_G <= {th.restricted:g}"
        elif level == CLOSED:
            reason += f"; no speed >= {th.min_speed * 3.6:.0f} km/h keeps P_G <= " \
                      f"{th.restricted:g}"
        return Assessment(level, p_g, p_up, rate, speed_limit, reason,
                          wind_angle=float(alpha), severity=p_dec, reach=reach)


# ---------------------------------------------------------------------------- threshold schemes
@dataclass(frozen=True)
class Step:
    """One rule of a threshold scheme: ``statistic`` beyond ``value`` sets ``level`` for classes.

    ``inclusive``: the rule applies from the value on (">="), else only above it (">").
    ``speed_limit`` in m/s for RESTRICTED steps.
    """

    value: float
    level: int
    classes: tuple
    inclusive: bool = False
    speed_limit: float = math.nan


def crosses(value, step):
    """Whether a measured ``value`` (m/s) sets ``step``: ``>=`` if inclusive, else ``>``.

    Compared in float32 on purpose, for both operands: the statistics cross the wire as float32
    (``cw_msgs/WindStatistics``), so a mean of exactly 20.1 m/s arrives as 20.1000004 and a
    double comparison with 20.1 would call it "above 20.1".  Rounding the threshold the same
    way makes a value that equals the threshold at the wire's resolution (about 1 part in
    1.7e7) count as *at* the threshold, live and in the batch analysis alike, and a running
    mean a few ulp off an exact sensor value (sums and subtractions in double) lands on the
    same side as the value itself.
    """
    v, t = np.float32(value), np.float32(step.value)
    return bool(v >= t) if step.inclusive else bool(v > t)


HIGH_SIDED = ("van", "bus", "truck", "car_trailer", "car_light_trailer")


@dataclass(frozen=True)
class Scheme:
    """A published threshold scheme: which statistic, which classes, which steps, its source."""

    name: str
    statistic: str          # "max_gust" or "mean_speed"
    covers: tuple
    steps: tuple
    source: str
    steps_icy: tuple = ()   # alternative steps for any road condition other than "dry"


SCHEMES = {
    # Baker (1987), dissertation section 7.4.1, ref. [9]: "At gust speeds above 17.5 m/s, the
    # vehicle speed for high-sided vehicles will be restricted to about 10 m/s and a warning
    # sign will be activated.  When the gust speed is above 22.5 m/s, a closure of the whole
    # traffic route is recommended."  Read as: high-sided = vans, buses, trucks and cars with
    # trailers (the group of section 7.4.2); the warning sign makes cars ADVISORY.
    "baker": Scheme(
        "baker", "max_gust", ROAD_CLASSES,
        (Step(17.5, ADVISORY, ("car",)),
         Step(17.5, RESTRICTED, HIGH_SIDED, speed_limit=10.0),
         Step(22.5, CLOSED, ROAD_CLASSES)),
        "C. Baker (1987), dissertation section 7.4.1, ref. [9]"),
    # Three-level US scheme, dissertation section 7.4.1, ref. [143], gusts, dry / icy road:
    # warning above 15.6 / 13.4 m/s; closed to cars with trailers above 20.1 / 17.9; to trucks
    # and cars with heavier trailers above 26.8 / 20.1 ("limit values" after "above"); fully
    # closed "when a gust speed achieves 31.3 m/s [...] and 24.6 m/s", read as from (>=).
    # Read as: "trucks" includes the other high-sided classes van and bus; both trailer classes
    # close at the first closure step.  The icy values are used for every condition other than
    # "dry" (wet, icy, snow): the scheme gives no wet values and the lower ones are the safe side.
    "us_three_level": Scheme(
        "us_three_level", "max_gust", ROAD_CLASSES,
        (Step(15.6, ADVISORY, ROAD_CLASSES),
         Step(20.1, CLOSED, ("car_trailer", "car_light_trailer")),
         Step(26.8, CLOSED, ("truck", "van", "bus")),
         Step(31.3, CLOSED, ROAD_CLASSES, inclusive=True)),
        "dissertation section 7.4.1, ref. [143]",
        steps_icy=(Step(13.4, ADVISORY, ROAD_CLASSES),
                   Step(17.9, CLOSED, ("car_trailer", "car_light_trailer")),
                   Step(20.1, CLOSED, ("truck", "van", "bus")),
                   Step(24.6, CLOSED, ROAD_CLASSES, inclusive=True))),
    # Wyoming ITS, dissertation section 7.4.1, refs. [215], [61], mean wind: warning above
    # 13.4 m/s; closed to light high-profile trucks above 17.9; to all large trucks above 20.1.
    # Read as: light high-profile = vans and both trailer classes; large trucks = trucks and
    # buses; cars keep the warning (the scheme never closes the road to them).
    "wyoming": Scheme(
        "wyoming", "mean_speed", ROAD_CLASSES,
        (Step(13.4, ADVISORY, ROAD_CLASSES),
         Step(17.9, CLOSED, ("van", "car_trailer", "car_light_trailer")),
         Step(20.1, CLOSED, ("truck", "bus"))),
        "dissertation section 7.4.1, refs. [215], [61]"),
    # Great Belt bridge (DK), Sund & Baelt statements reported by the Danish press 2018-2023
    # (see the project's references notes): wind-sensitive vehicles (trailers, caravans, vans,
    # towed units < 10 t) banned from 15 m/s, others advised 80 km/h from 15 m/s and 50 km/h
    # above 20 m/s, all traffic closed at 25 m/s.  The sources do not say mean or gust; the
    # mean wind is assumed (unverified).
    "great_belt": Scheme(
        "great_belt", "mean_speed", ROAD_CLASSES,
        (Step(15.0, CLOSED, ("van", "car_trailer", "car_light_trailer"), inclusive=True),
         Step(15.0, RESTRICTED, ("car", "bus", "truck"), inclusive=True,
              speed_limit=80.0 / 3.6),
         Step(20.0, RESTRICTED, ("car", "bus", "truck"), speed_limit=50.0 / 3.6),
         Step(25.0, CLOSED, ROAD_CLASSES, inclusive=True)),
        "Sund & Baelt (Great Belt), press reports 2018-2023"),
    # JR East, conventional lines, press release 2006-11-07: instantaneous wind (gust) of
    # 20 m/s: speed limit 25 km/h; 25 m/s: service suspended.
    "jr_east": Scheme(
        "jr_east", "max_gust", ("train",),
        (Step(20.0, RESTRICTED, ("train",), inclusive=True, speed_limit=25.0 / 3.6),
         Step(25.0, CLOSED, ("train",), inclusive=True)),
        "JR East press release 2006-11-07"),
}


class ThresholdPolicy:
    """A published threshold scheme applied to the anemometer's measured statistic.

    The statistic is taken as measured at the anemometer (the schemes are defined on the
    operator's own sensors); neither the shelter factor nor a height conversion is applied.
    ``P_G`` and the failure rate are reported from the surface when there is one (for
    comparison), but do not affect the level.  ``critical_wind_speed`` is the next step's
    threshold, converted from a gust to a mean with the current gust factor for gust schemes.
    """

    needs_surface = False

    def __init__(self, site, scheme):
        self.site = site
        self.scheme = scheme
        self.name = scheme.name

    def raw(self, inputs):
        """The level alone: :class:`Raw`, as :meth:`RiskPolicy.raw` (severity: the statistic)."""
        scheme, snap, cls = self.scheme, inputs.snapshot, inputs.vehicle_class
        if cls not in scheme.covers:
            return Raw(CLOSED, True, math.nan, math.nan,
                       f"{scheme.name}: scheme does not cover class {cls}")
        value = float(getattr(snap, scheme.statistic))
        if not math.isfinite(value):
            return Raw(CLOSED, True, math.nan, math.nan,
                       f"{scheme.name}: {scheme.statistic} not available")
        icy = bool(scheme.steps_icy) and inputs.road_condition != "dry"
        steps = [s for s in (scheme.steps_icy if icy else scheme.steps) if cls in s.classes]
        level, limit = NONE, math.nan
        for s in steps:
            hit = crosses(value, s)
            if hit and s.level >= level:
                level = s.level
                limit = s.speed_limit if s.level == RESTRICTED else math.nan
        return Raw(level, False, value, limit, (icy, steps))

    def assess(self, inputs):
        """Raw level of one class at one anemometer from the scheme's table."""
        scheme, snap = self.scheme, inputs.snapshot
        raw = self.raw(inputs)
        if raw.fail_safe:
            return Assessment(CLOSED, fail_safe=True, reason=raw.detail)
        level, value, limit = raw.level, raw.severity, raw.speed_limit
        icy, steps = raw.detail
        # the statistic's value from which each level applies, as a mean wind
        to_mean = 1.0
        if scheme.statistic == "max_gust":
            gf = float(getattr(snap, "gust_factor", math.nan))
            to_mean = 1.0 / gf if math.isfinite(gf) and gf > 0 else math.nan
        reach = (math.nan,) + tuple(min((s.value for s in steps if s.level >= lvl),
                                        default=math.nan) * to_mean for lvl in (1, 2, 3))
        p = pu = rate = math.nan
        surface = inputs.surface
        if surface is not None and inputs.road_condition in surface.conditions:
            risk = RiskPolicy(self.site).assess(inputs)
            p, pu, rate = (risk.failure_probability, risk.failure_probability_upper,
                           risk.failure_rate)
        table = "icy" if icy else "dry"
        reason = (f"{scheme.name} ({table} values): {scheme.statistic} {value:.1f} m/s; "
                  f"source: {scheme.source}")
        return Assessment(level, p, pu, rate, limit, reason, severity=value, reach=reach)


POLICY_NAMES = ("risk",) + tuple(SCHEMES)


def make_policy(name, site):
    """The policy called ``name`` (``risk`` or a key of ``SCHEMES``) for ``site``."""
    if name == "risk":
        return RiskPolicy(site)
    if name in SCHEMES:
        return ThresholdPolicy(site, SCHEMES[name])
    raise ValueError(f"policy: unknown policy {name!r}; known: {', '.join(POLICY_NAMES)}")
