"""Sections of a crossing: the wind along the way and the journey probability (eq. 5.18-5.20).

A site file with ``sections`` describes the crossing as consecutive sections (a bend, a
fenced part, an embankment and a viaduct), each with its own bearing, height of the running
surface above the terrain, roughness length, shelter and the anemometers that represent it.
This module turns the valid anemometers' statistics into one raw level per vehicle class;
the engine (:mod:`cw_ros.warning.engine`) adds the hold time and the fail-safe rules as for a
site without sections.

Model and assumptions (per section; a section with a wind fence over ``shelter_fraction`` of
its length is split into a sheltered and an open part, each evaluated like a section):

- **Wind at the section.**  Each representing anemometer's mean is carried to the section's
  position with the log law (eq. 2.4, :func:`cw_ros.wind.profile.convert_height`), in heights
  above the terrain: the anemometer stands ``height`` above the running surface of the section
  that contains its position (the nearest end section if it is off the crossing); the target
  is the same height above the section's running surface.  The deck or embankment is assumed
  not to disturb the approach flow (no speed-up over an embankment; neutral stability,
  homogeneous terrain per roughness).  A section with its own ``roughness_length`` gets the
  wind in equilibrium with its terrain under the same wind aloft: up with the anemometer's
  roughness to the blending height ``BLENDING_HEIGHT`` and down with the section's
  (equilibrium on both sides, no internal boundary layer modelled; valid below the blending
  height).  The risk policy then converts that mean to the surface's reference height, applies
  the part's shelter factor and the turbulence adjustment exactly as for one anemometer.
- **Two anemometers** represent a section by distance weighting: at the part's midpoint
  ``x`` the mean is ``w1 u1' + w2 u2'`` with ``w1 = (x2 - x) / (x2 - x1)`` clipped to [0, 1]
  (linear interpolation by position, constant beyond the outer anemometer), the carried-over
  means ``u'``; the direction is the weighted circular mean; the gust rate N+, the turbulence
  intensity and the gust factor are the larger of the two (the conservative side).
- **Angle** from the section's own bearing (two-way: the worse carriageway).
- **Threshold schemes** (section 7.4.1) are defined on the operator's sensors: they see the
  (weighted) statistics without height, roughness or shelter transfer, and the worst section
  decides.
- **Decision** (``section_decision``).  ``worst_section``: the class's raw level is the highest
  over the parts, as the worst anemometer decides on a site without sections.  ``journey``: the
  probability of a failure during one crossing at the class's reference speed v, with the
  failure rate ``lambda_i = N+_i P_G,i`` of each part (eq. 5.18/5.19) over its time
  ``L_i / v`` (eq. 5.20), ``P_J = 1 - exp(-sum_i lambda_i L_i / v)``, mapped onto the same
  thresholds (advisory, restricted); its speed limit is the highest whole km/h from
  ``min_speed`` to v at which ``P_J`` (which depends on the speed through both P_G and the
  time spent) stays below the restricted threshold, CLOSED if there is none.  In both modes
  the journey probability is reported, and the speed limit and the reason name the section
  that limits.  ``critical_wind_speed`` is that of the deciding part, as the anemometer mean
  (its reach divided by the transfer factor), in ``worst_section`` mode; NaN in ``journey``
  mode (the journey's threshold crossing has no single anemometer).
- **Sensor loss.**  A section that lost any of its anemometers (stale, silent, invalid) is
  *covered*: its wind is the highest carried-over mean of every valid anemometer within
  ``max_cover_distance`` of the section (its own remaining one included) times
  ``cover_factor`` (>= 1, default 1.2), and it is flagged ``DEGRADED`` in the reason and in
  ``Decision.degraded``.  Only when a section has no valid anemometer within that distance is
  the class fail-safe.  While a section is covered the engine never lowers the class's level
  (no evidence lowers it, as in a fail-safe).

``cover_factor`` 1.2 is an estimate (estimate: true), not from the dissertation: two sensors
of one crossing of about 1 km in open terrain differ in their 10-min means by the sampling
error of the mean (about ``I sqrt(2 T_L / T)``, 4 % at I = 0.2, T_L = 12 s, T = 600 s) plus
the exposure differences the sections describe; 20 % covers a covered sensor that had read
up to 20 % more than its neighbour, beyond which a site calibration
(:mod:`cw_ros.wind.site_calibration`) should set the factor.  ``max_cover_distance`` 1000 m
(default): about the span over which the 10-min means of a storm are coherent in open
terrain (estimate: the along-wind integral scale of u' is of the order of 100-300 m at 10 m
(eq. 2.35 family), and 10-min means average over several kilometres of flow).
"""

import math
from dataclasses import dataclass, replace

import numpy as np

from cw_ros.messages import ADVISORY, CLOSED, NONE, RESTRICTED
from cw_ros.warning.policies import Inputs, RiskPolicy, fold_angle, make_policy
from cw_ros.wind.profile import convert_height
from cw_ros.wind.statistics import QUALITY_DEGRADED, QUALITY_OK, WindSnapshot, wind_angle

# Blending height (m) above which the wind no longer depends on the local roughness:
# Wieringa (1986), "Roughness-dependent geographical interpolation of surface wind speed
# averages", Q. J. R. Meteorol. Soc. 112:867-889, uses 60 m for his "potential wind" transfer
# between terrains (cited from memory: the paper is not among the project's references, so
# unverified).  Estimate (estimate: true): the blending height grows with the patch size.
BLENDING_HEIGHT = 60.0

_SNAPSHOT_FIELDS = tuple(WindSnapshot.__dataclass_fields__)


@dataclass(frozen=True)
class Part:
    """A stretch of one section with one shelter factor: the unit evaluated."""

    section: object     # cw_ros.warning.site.Section
    label: str          # section id, with "/fenced" or "/open" when the section is split
    start: float
    length: float
    shelter_factor: float

    @property
    def middle(self):
        """Midpoint of the part along the crossing, m."""
        return self.start + 0.5 * self.length


@dataclass(frozen=True)
class SectionResult:
    """The raw answer for one class over the whole crossing (before hysteresis)."""

    level: int
    fail_safe: bool
    reason: str
    failure_probability: float = math.nan
    failure_probability_upper: float = math.nan
    failure_rate: float = math.nan       # sum lambda_i L_i / L, 1/s (length-weighted mean)
    speed_limit: float = math.nan
    journey_probability: float = math.nan
    degraded: tuple = ()                 # labels of covered sections
    reach: object = None                 # level -> anemometer mean reaching it (or None)
    parts: tuple = ()                    # (label, raw level, P_G decided on, speed limit, u0)
    snapshot: object = None              # a real snapshot of the deciding part
    wind_angle: float = math.nan         # unfolded alpha_w of the deciding part


def parts(site):
    """The parts of ``site``'s sections, in order along the crossing."""
    out = []
    for s in site.sections:
        fenced = s.length * s.shelter_fraction
        if s.shelter_factor == 1.0 or s.shelter_fraction == 1.0 or fenced == 0.0:
            factor = s.shelter_factor if s.shelter_fraction > 0 else 1.0
            out.append(Part(s, s.id, s.start, s.length, factor))
        else:
            # the fence is put at the start of the section: for weighting between two
            # anemometers the order matters a little; the site file can split the section
            # into two sections where the fence's place is known
            out.append(Part(s, f"{s.id}/fenced", s.start, fenced, s.shelter_factor))
            out.append(Part(s, f"{s.id}/open", s.start + fenced, s.length - fenced, 1.0))
    return tuple(out)


def base_height(site, position):
    """Height (m) above the terrain of the running surface at ``position`` along the crossing."""
    for s in site.sections:
        if s.start <= position <= s.end:
            return s.height
    first, last = site.sections[0], site.sections[-1]
    return first.height if position < first.start else last.height


def transfer(site, anemometer, section, height):
    """Factor carrying ``anemometer``'s mean to ``height`` above ``section``'s running surface.

    Log law over the terrain (eq. 2.4), see the module docstring; through the blending height
    when the section has its own roughness length.
    """
    z_from = base_height(site, anemometer.position) + anemometer.height
    z_to = section.height + height
    z0 = anemometer.roughness_length
    if section.roughness_length is None or section.roughness_length == z0:
        return convert_height(1.0, z_from, z_to, z0)
    aloft = convert_height(1.0, z_from, BLENDING_HEIGHT, z0)
    return aloft * convert_height(1.0, BLENDING_HEIGHT, z_to, section.roughness_length)


def section_angles(site, section, direction):
    """Folded ``alpha_w`` per carriageway on ``section``, and the unfolded one (as the engine)."""
    if not math.isfinite(direction):
        return (), math.nan
    alpha = float(wind_angle(direction, section.bearing))
    folded = [float(fold_angle(alpha))]
    if site.two_way:
        other = float(fold_angle(-folded[0]))
        if other != folded[0]:
            folded.append(other)
    return tuple(folded), alpha


def _circular_mean(directions, weights):
    if not all(math.isfinite(d) for d in directions):
        return math.nan   # unknown direction: the policy takes the worst angle
    x = sum(w * math.sin(d) for d, w in zip(directions, weights))
    y = sum(w * math.cos(d) for d, w in zip(directions, weights))
    return math.atan2(x, y) % (2.0 * math.pi)


def _max_finite(values):
    finite = [v for v in values if math.isfinite(v)]
    return max(finite) if finite else math.nan


class SectionModel:
    """Evaluates one site's sections for the decision engine (see the module docstring)."""

    def __init__(self, site, policy):
        self.site = site
        self.parts = parts(site)
        self.transfers = policy.name == "risk" or isinstance(policy, RiskPolicy)
        by_id = {a.id: a for a in site.anemometers}
        self.anemometers = by_id
        # one policy per shelter factor: the risk policy reads it from the site
        self._policies = {}
        for p in self.parts:
            if p.shelter_factor not in self._policies:
                self._policies[p.shelter_factor] = (
                    policy if p.shelter_factor == site.shelter_factor
                    else make_policy(policy.name, replace(site, shelter_factor=p.shelter_factor)))
        self._cache = {}
        self._winds = {}

    # ---------------------------------------------------------------- wind at a part
    def _sources(self, part, valid):
        """(anemometers, weights, covered) representing ``part`` now, or None if none left."""
        own = [self.anemometers[i] for i in part.section.anemometers]
        alive = [a for a in own if a.id in valid]
        if len(alive) == len(own):
            if len(own) == 1:
                return own, (1.0,), False
            a1, a2 = own
            w1 = min(1.0, max(0.0, (a2.position - part.middle) / (a2.position - a1.position)))
            return own, (w1, 1.0 - w1), False
        s = part.section
        near = [self.anemometers[i] for i in valid
                if max(0.0, s.start - self.anemometers[i].position,
                       self.anemometers[i].position - s.end) <= self.site.max_cover_distance]
        return (near, None, True) if near else None

    def _snapshot(self, part, anems, weights, covered, valid):
        """The section's statistics as one anemometer's (a virtual snapshot and anemometer)."""
        height = anems[0].height
        snaps = [valid[a.id] for a in anems]
        factors = [transfer(self.site, a, part.section, height) if self.transfers else 1.0
                   for a in anems]
        means = [f * float(s.mean_speed) for f, s in zip(factors, snaps)]
        gusts = [f * float(s.max_gust) for f, s in zip(factors, snaps)]
        if covered:
            k = max(range(len(anems)), key=lambda j: means[j])
            weights = [1.0 if j == k else 0.0 for j in range(len(anems))]
        mean = sum(w * m for w, m in zip(weights, means))
        gust = sum(w * g for w, g in zip(weights, gusts))
        scale = sum(w * f for w, f in zip(weights, factors))
        if covered:
            mean, gust, scale = (x * self.site.cover_factor for x in (mean, gust, scale))
        used = [s for w, s in zip(weights, snaps) if w > 0] or snaps
        z0 = part.section.roughness_length if self.transfers and \
            part.section.roughness_length is not None else anems[0].roughness_length
        # measured I ~ 1 / ln(z / z0): carried to the virtual anemometer's height and z0
        ti = _max_finite([float(getattr(s, "turbulence_intensity", math.nan))
                          * math.log(a.height / a.roughness_length) / math.log(height / z0)
                          for a, s, w in zip(anems, snaps, weights) if w > 0])
        values = {f: getattr(used[0], f, math.nan) for f in _SNAPSHOT_FIELDS}
        values.update(
            mean_speed=mean, max_gust=gust, turbulence_intensity=ti,
            gust_factor=_max_finite([float(getattr(s, "gust_factor", math.nan))
                                     for s in used]),
            gust_rate=_max_finite([float(getattr(s, "gust_rate", math.nan)) for s in used]),
            mean_direction=_circular_mean([float(s.mean_direction) for s in used],
                                          [w for w in weights if w > 0] or [1.0] * len(used)),
            quality=QUALITY_DEGRADED if covered or any(int(s.quality) != QUALITY_OK
                                                       for s in used) else QUALITY_OK,
            stamp=min(float(s.stamp) for s in used))
        values["wind_angle"] = math.nan
        base = anems[0]
        virtual = replace(base, id=part.label, height=height, roughness_length=z0)
        nearest = max(zip(weights, snaps), key=lambda ws: ws[0])[1]
        return WindSnapshot(**values), virtual, scale, nearest

    # ---------------------------------------------------------------- one class
    def evaluate(self, c, surface, road_condition, valid):
        """Raw result for class ``c`` from ``valid`` (anemometer id -> snapshot)."""
        site = self.site
        assessed = []   # (part, assessment, scale, real snapshot, alpha, covered)
        degraded, notes, idents = [], [], []
        for part in self.parts:
            src = self._sources(part, valid)
            if src is None:
                return SectionResult(CLOSED, True,
                                     f"section {part.label}: no valid anemometer within "
                                     f"max_cover_distance {site.max_cover_distance:g} m")
            anems, weights, covered = src
            key = (part.label, c.name)
            # the inputs themselves (not their id(): a freed snapshot's id is reused), compared
            # by identity as the engine's own cache does
            ident = (*(valid[a.id] for a in anems), covered, road_condition, surface)
            hit = self._cache.get(key)
            if hit is None or not _same(hit[0], ident):
                # the part's wind does not depend on the class: built once per inputs
                wind = self._winds.get(part.label)
                if wind is None or not _same(wind[0], ident[:-2]):
                    snap, virtual, scale, nearest = self._snapshot(part, anems, weights,
                                                                   covered, valid)
                    angles, alpha = section_angles(site, part.section, snap.mean_direction)
                    wind = (ident[:-2], (snap, virtual, scale, nearest, angles, alpha))
                    self._winds[part.label] = wind
                snap, virtual, scale, nearest, angles, alpha = wind[1]
                inputs = Inputs(c.name, c.reference_speed, virtual, snap, angles,
                                road_condition, surface)
                a = self._policies[part.shelter_factor].assess(inputs)
                hit = (ident, (a, scale, nearest, alpha, inputs, anems))
                self._cache[key] = hit
            a, scale, nearest, alpha, inputs, anems = hit[1]
            idents.append(hit[0])
            if a.fail_safe:
                return SectionResult(CLOSED, True, f"section {part.label}: {a.reason}")
            if covered:
                degraded.append(part.label)
                notes.append(f"{part.label} covered by {'/'.join(x.id for x in anems)} "
                             f"x{site.cover_factor:g} (its anemometers: "
                             f"{', '.join(part.section.anemometers)})")
            assessed.append((part, a, scale, nearest, alpha, inputs))
        v = c.reference_speed
        length = sum(p.length for p, *_ in assessed)
        exposure = sum(a.failure_rate * p.length for p, a, *_ in assessed)
        journey = -math.expm1(-exposure / v)                          # eq. 5.20
        worst = max(assessed, key=lambda x: (x[1].level, _finite_or(x[1].severity)))
        part, a, scale, nearest, alpha, _ = worst
        restricted = [x for x in assessed if x[1].level == RESTRICTED]
        limiting = min(restricted, key=lambda x: x[1].speed_limit) if restricted else None
        journey_mode = site.section_decision == "journey" and self.transfers
        if journey_mode:
            # the speed scan re-assesses every part at each speed: cached per inputs
            key = ("journey", c.name)
            ident = tuple(idents)
            hit = self._cache.get(key)
            if hit is None or not _same(hit[0], ident):
                hit = (ident, self._journey_level(c, journey, assessed))
                self._cache[key] = hit
            level, limit, limiting_label = hit[1]
            reach = None
        else:
            level = a.level
            limit = limiting[1].speed_limit if limiting is not None and level == RESTRICTED \
                else math.nan
            limiting_label = limiting[0].label if limiting is not None else None
            reach = _Reach(a.reach, scale)
        reason = f"section {part.label}: {a.reason}"
        reason += (f"; journey over {len(assessed)} parts ({length:g} m at "
                   f"{v * 3.6:.0f} km/h): P {journey:.2e} (eq. 5.20), decided on "
                   f"{'the journey' if journey_mode else 'the worst section'}")
        if level == RESTRICTED and limiting_label is not None:
            reason += f"; limit {limit * 3.6:.0f} km/h set by section {limiting_label}"
        if degraded:
            reason += "; DEGRADED " + ", ".join(notes)
        return SectionResult(
            level, False, reason, a.failure_probability, a.failure_probability_upper,
            failure_rate=exposure / length, speed_limit=limit,
            journey_probability=journey, degraded=tuple(degraded), snapshot=nearest,
            wind_angle=alpha, reach=reach,
            parts=tuple((p.label, x.level, x.severity, x.speed_limit, i.snapshot.mean_speed)
                        for p, x, _, _, _, i in assessed))

    def _journey_level(self, c, journey, assessed):
        """Level and speed limit from the journey probability (module docstring)."""
        th = self.site.thresholds
        if journey < th.advisory:
            return NONE, math.nan, None
        if journey < th.restricted:
            return ADVISORY, math.nan, None
        v_ref = c.reference_speed
        # whole km/h from the reference speed down to min_speed
        kmh = np.arange(math.floor(v_ref * 3.6 + 1e-9), 0, -1.0)
        speeds = kmh[kmh / 3.6 >= th.min_speed - 1e-12] / 3.6
        if speeds.size == 0:
            return CLOSED, math.nan, None
        # lambda_i(v) = N+ P_G(u0_i, v, alpha_i) as the risk policy assesses it (the same u0,
        # angles, bound and N+), for all speeds in one batch per part
        exposure = np.zeros(speeds.size)
        shares = []
        for part, a, _, _, _, inputs in assessed:
            policy = self._policies[part.shelter_factor]
            u0, _ = policy._to_surface_speed(inputs, inputs.surface)
            angles = np.asarray(inputs.wind_angles or inputs.surface.wind_angle, dtype=float)
            p, pu = inputs.surface.probability(u0, speeds[:, None], angles[None, :],
                                               inputs.road_condition)
            decide = (pu if self.site.use_upper_bound else p).max(axis=1)
            gust_rate = float(getattr(inputs.snapshot, "gust_rate", math.nan))
            if not (math.isfinite(gust_rate) and gust_rate >= 0):
                gust_rate = self.site.fallback_gust_rate
            share = gust_rate * decide * part.length
            shares.append((part, share))
            exposure += share
        p_journey = -np.expm1(-exposure / speeds)                        # eq. 5.20 at each v
        ok = np.flatnonzero(p_journey < th.restricted)
        if ok.size == 0:
            return CLOSED, math.nan, None
        i = int(ok[0])   # the highest speed that keeps P_J below the threshold
        best = (float(speeds[i]), max(shares, key=lambda x: x[1][i])[0].label)
        return RESTRICTED, min(best[0], v_ref), best[1]


class _Reach:
    """The deciding part's winds reaching levels 0..3, as the anemometer's mean."""

    __slots__ = ("_reach", "_scale")

    def __init__(self, reach, scale):
        self._reach, self._scale = reach, scale

    def __getitem__(self, level):
        u = self._reach[level]
        return u / self._scale if math.isfinite(u) and self._scale > 0 else math.nan


def _same(a, b):
    """Whether two cache keys hold the very same inputs (identity, element by element)."""
    if len(a) != len(b):
        return False
    return all(x is y or (isinstance(x, tuple) and isinstance(y, tuple) and _same(x, y))
               or (isinstance(x, (bool, str)) and x == y) for x, y in zip(a, b))


def _finite_or(x, default=-math.inf):
    return x if math.isfinite(x) else default
