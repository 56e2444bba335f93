"""Decision engine: rolling statistics + surfaces + site to warning levels per vehicle class.

The machinery shared by every policy (:mod:`cw_ros.warning.policies` maps one anemometer's
statistics to a raw level):

- **Valid anemometers.**  An anemometer counts if its statistics are present, not STALE, no
  older than its ``stale_after`` at ``now`` (nor that far in the future), and have a finite,
  non-negative ``mean_speed``.  DEGRADED statistics are used and said so in the reason.  When
  some anemometers are invalid the rest decide and the reason names the missing ones.
- **The worst anemometer decides**: per class, the highest raw level over the valid
  anemometers (ties: the higher decision probability).
- **Hysteresis.**  A level rises at once.  It falls only after the raw level has stayed below
  it for ``hold_time`` seconds without interruption, and then to the highest raw level seen
  during that time; a warning that flaps is ignored by drivers (section 7.4), and a lull of a
  few minutes inside a storm is common.
- **Fail-safe.**  When no anemometer is valid, or the policy cannot assess a class at any valid
  anemometer (no surface, road condition not on the surface, a statistic the scheme needs is
  NaN, a class the scheme does not cover), the class is fail-safe: its level is held or raised
  to ``fail_safe_level``, never lowered.  Two levels are kept apart: the *wind level* (what the
  data said, with its hysteresis) and the fail-safe raise on top of it.  While fail-safe the
  wind level is frozen (no evidence lowers it) and its hold timer restarts.  When valid data
  returns, the raise stays until every valid anemometer has delivered full (not DEGRADED)
  statistics without interruption for ``fail_safe_recovery`` seconds (default 600 s, one
  averaging window), so a sensor that flaps between stale and valid keeps the raise; then the
  published level is the wind level again.  A level the wind raised before the outage (a storm
  closure) therefore still needs the full hold time of low wind to fall, whereas a raise caused
  only by missing data (e.g. at start-up) ends once the statistics are trustworthy -- a start-up
  in calm weather does not restrict traffic for a whole hold time.  ``Decision.fail_safe`` is
  true while any class is fail-safe or recovering from it.

- **Sections.**  A site with ``sections`` is decided by :mod:`cw_ros.warning.sections`
  instead of the worst anemometer (the wind carried to each section, the worst section or
  the journey probability of eq. 5.20, sections that lost their sensors covered by their
  neighbours and flagged DEGRADED); the hysteresis and fail-safe rules above are the same, and
  while a section is covered the level is never lowered.  A site without sections takes the
  code path described above, unchanged.

The wind angle is recomputed from each snapshot's ``mean_direction`` and the site's bearing
(the snapshot's own ``wind_angle`` is not used, so statistics computed without a bearing work
too).  The engine is deterministic: the same sequence of ``update(now, statistics)`` calls gives the
same decisions (no clock, no randomness), which the batch analysis of bags relies on.
"""

import math
from dataclasses import dataclass

from cw_ros.messages import CLOSED, LEVEL_NAMES, NONE, RESTRICTED
from cw_ros.warning.policies import Inputs, fold_angle, make_policy
from cw_ros.warning.sections import SectionModel
from cw_ros.wind.statistics import QUALITY_DEGRADED, QUALITY_OK, QUALITY_STALE, wind_angle


@dataclass(frozen=True)
class VehicleDecision:
    """The decision for one vehicle class; fields as in ``cw_msgs/VehicleWarning``.

    ``failure_probability`` is P_G per gust at the current wind and the class's reference
    speed, ``failure_rate`` is ``N+ P_G`` (1/s, eq. 5.18, with the probability the policy
    decides on), ``speed_limit`` (m/s) is set for RESTRICTED, ``critical_wind_speed`` (m/s)
    is the anemometer mean at which the class reaches its next level.  NaN where undefined.
    """

    vehicle_class: str
    level: int
    failure_probability: float
    failure_probability_upper: float
    failure_rate: float
    speed_limit: float
    critical_wind_speed: float
    reason: str
    fail_safe: bool = False   # this class is fail-safe or recovering (not on the wire)
    degraded: tuple = ()      # sections covered by neighbours (cw_ros.warning.sections)


@dataclass(frozen=True)
class Decision:
    """The warning state of a site; fields as in ``cw_msgs/WindWarning``, plus ``changed``.

    ``mean_speed``, ``max_gust`` and ``wind_angle`` are those of the anemometer that decided
    the highest level (``wind_angle`` unfolded, for the site's bearing).  ``changed``: the
    level or the fail-safe state of some class differs from the previous decision.
    """

    level: int
    fail_safe: bool
    policy: str
    mean_speed: float
    max_gust: float
    wind_angle: float
    vehicles: tuple
    changed: bool
    degraded: tuple = ()      # sections covered by neighbours, over all classes


class _ClassState:
    __slots__ = ("level", "below_since", "max_below", "speed_limit", "fail_safe", "published",
                 "raised", "valid_since")

    def __init__(self):
        self.published = None
        self.level = None          # wind level (with hysteresis); None before any valid data
        self.below_since = None
        self.max_below = NONE
        self.speed_limit = math.nan
        self.fail_safe = False
        self.raised = None         # fail-safe raise in force on top of the wind level, or None
        self.valid_since = None    # start of the uninterrupted full statistics since recovery


class DecisionEngine:
    """Warning levels per vehicle class of one site.

    Parameters
    ----------
    site : cw_ros.warning.site.Site
        The validated site.
    surfaces : dict
        Vehicle class name -> ``cw_ros.surfaces.Surface``; a site class without one is
        fail-safe under a policy that needs surfaces.
    policy : str or policy object, optional
        A name of ``cw_ros.warning.policies.POLICY_NAMES``; default: the site's ``policy``.

    Raises
    ------
    ValueError
        Unknown policy, or a surface of another class than its key.
    """

    def __init__(self, site, surfaces, policy=None):
        self.site = site
        self.surfaces = dict(surfaces)
        for name, surface in self.surfaces.items():
            if surface.vehicle_class != name:
                raise ValueError(f"surfaces[{name!r}]: surface of class "
                                 f"{surface.vehicle_class!r}")
        if policy is None:
            policy = site.policy
        self.policy = make_policy(policy, site) if isinstance(policy, str) else policy
        self.road_condition = site.road_condition
        self._states = {c.name: _ClassState() for c in site.classes}
        # per anemometer: (snapshot, road condition, {class: Assessment}) of its last snapshot.
        # A policy's assessment depends only on the snapshot, the condition and the surface,
        # not on the time, so an update re-assesses only the anemometers whose snapshot is new:
        # with 20 anemometers a burst of 20 statistics costs 20 x 6 assessments, not 20 x 120.
        self._assessed = {}
        self._sections = SectionModel(site, self.policy) if site.sections else None
        # per anemometer: (snapshot, angles) -- the angles depend on the snapshot's direction
        # and the site only, so they too are computed once per new snapshot, not per update
        self._angled = {}

    @property
    def policy_name(self):
        """Name of the policy that produces the levels."""
        return self.policy.name

    def set_road_condition(self, name):
        """Set the road condition (one of the site's ``road_conditions``)."""
        if name not in self.site.road_conditions:
            raise ValueError(f"road_condition: {name!r} is not one of the site's "
                             f"{', '.join(self.site.road_conditions)}")
        self.road_condition = name

    # ------------------------------------------------------------------------------------
    def _valid_anemometers(self, now, statistics):
        valid, notes = [], []
        for a in self.site.anemometers:
            s = statistics.get(a.id)
            if s is None:
                notes.append(f"{a.id}: no statistics")
                continue
            stamp = float(s.stamp)
            if int(s.quality) == QUALITY_STALE:
                notes.append(f"{a.id}: stale")
            elif not math.isfinite(stamp) or now - stamp > a.stale_after:
                notes.append(f"{a.id}: stale (last {now - stamp:.0f} s ago)")
            elif stamp - now > a.stale_after:
                notes.append(f"{a.id}: stamp {stamp - now:.0f} s in the future")
            elif not (math.isfinite(s.mean_speed) and s.mean_speed >= 0):
                notes.append(f"{a.id}: invalid mean_speed {s.mean_speed!r}")
            else:
                valid.append((a, s))
                if int(s.quality) == QUALITY_DEGRADED:
                    notes.append(f"{a.id}: degraded")
        return valid, notes

    def _angles(self, snapshot):
        direction = float(snapshot.mean_direction)
        if not math.isfinite(direction):
            return (), math.nan
        alpha = float(wind_angle(direction, self.site.bearing))
        folded = [float(fold_angle(alpha))]
        if self.site.two_way:
            other = float(fold_angle(-folded[0]))  # the opposite carriageway sees -alpha
            if other != folded[0]:
                folded.append(other)
        return tuple(folded), alpha

    def update(self, now, statistics):
        """Decide at time ``now`` (s) from ``statistics`` (anemometer id -> snapshot).

        The snapshots need only the attributes of ``cw_ros.wind.statistics.WindSnapshot``;
        ids not in the site are ignored.
        """
        now = float(now)
        valid, notes = self._valid_anemometers(now, statistics)
        angles = {}
        for a, s in valid:
            cached = self._angled.get(a.id)
            if cached is None or cached[0] is not s:
                cached = self._angled[a.id] = (s, self._angles(s))
            angles[a.id] = cached[1]
        vehicles, changed = [], False
        best = None  # ((level, mean), snapshot, alpha) of the deciding anemometer
        for c in self.site.classes:
            vehicle, candidate = self._decide_class(c, valid, angles, notes, now)
            state = self._states[c.name]
            if state.published != (vehicle.level, vehicle.fail_safe):
                changed = True
            state.published = (vehicle.level, vehicle.fail_safe)
            vehicles.append(vehicle)
            if candidate is not None and (best is None or candidate[0] > best[0]):
                best = candidate
        return self._decision(vehicles, changed, best)


    def _decide_class(self, c, valid, angles, notes, now):
        """One class: the raw level at the worst valid anemometer, hysteresis, fail-safe.

        Returns the :class:`VehicleDecision` and, when the wind decided it, the candidate
        ``((level, mean), snapshot, alpha)`` for the site's deciding anemometer (else None).
        """
        if self._sections is not None:
            return self._decide_class_sections(c, valid, notes, now)
        state = self._states[c.name]
        found = []
        for a, s in valid:
            found.append((self._assess(c, a, s, angles[a.id][0]), a, s))
        usable = [f for f in found if not f[0].fail_safe]
        if not usable:
            level, reason = self._held_fail_safe(
                state, found[0][0].reason if found else "no valid anemometer")
            return self._vehicle(c, state, level, True, reason, notes, (math.nan,) * 4), None
        raw, a, s = max(usable, key=lambda f: (f[0].level, _finite_or(f[0].severity)))
        level = self._hold(state, raw.level, now)
        if raw.level == RESTRICTED:
            state.speed_limit = raw.speed_limit
        reason = f"{a.id}: {raw.reason}" + self._hold_note(state, level, raw.level, now)
        fail_safe, level, reason = self._with_recovery(state, valid, now, level, reason)
        candidate = ((level, float(s.mean_speed)), s, angles[a.id][1])
        # the wind at which the class reaches the level above the one it shows
        critical = raw.reach[level + 1] if level < CLOSED else math.nan
        numbers = (raw.failure_probability, raw.failure_probability_upper,
                   raw.failure_rate, critical)
        return self._vehicle(c, state, level, fail_safe, reason, notes, numbers), candidate

    def _decide_class_sections(self, c, valid, notes, now):
        """As :meth:`_decide_class` on a site with sections (:mod:`cw_ros.warning.sections`).

        The same hysteresis and fail-safe rules; in addition, while a section is covered by
        its neighbours (DEGRADED) the level is never lowered: a dead sensor is no evidence.
        """
        state = self._states[c.name]
        r = self._sections.evaluate(c, self.surfaces.get(c.name), self.road_condition,
                                    {a.id: s for a, s in valid})
        if r.fail_safe:
            level, reason = self._held_fail_safe(state, r.reason)
            return self._vehicle(c, state, level, True, reason, notes, (math.nan,) * 4,
                                 r.degraded), None
        reason = r.reason
        if r.degraded and state.level is not None and r.level < state.level:
            level, state.below_since = state.level, None
            reason += (f"; held at {LEVEL_NAMES[level]} while a section is DEGRADED "
                       f"(raw {LEVEL_NAMES[r.level]})")
        else:
            level = self._hold(state, r.level, now)
            reason += self._hold_note(state, level, r.level, now)
        if r.level == RESTRICTED:
            state.speed_limit = r.speed_limit
        fail_safe, level, reason = self._with_recovery(state, valid, now, level, reason)
        candidate = ((level, float(r.snapshot.mean_speed)), r.snapshot, r.wind_angle)
        critical = r.reach[level + 1] if level < CLOSED and r.reach is not None \
            else math.nan
        numbers = (r.failure_probability, r.failure_probability_upper, r.failure_rate,
                   critical)
        return self._vehicle(c, state, level, fail_safe, reason, notes, numbers,
                             r.degraded), candidate

    # the parts both share ----------------------------------------------------------------
    def _hold_note(self, state, level, raw, now):
        """The reason's note while the hold time keeps ``level`` above the ``raw`` level."""
        if level > raw and state.below_since is not None:
            left = self.site.hold_time - (now - state.below_since)
            return (f"; held at {LEVEL_NAMES[level]} for {left:.0f} s more "
                    f"(raw {LEVEL_NAMES[raw]})")
        return ""

    def _with_recovery(self, state, valid, now, level, reason):
        """``(fail_safe, level, reason)`` with a fail-safe raise that is still recovering."""
        recovering = self._recovering(state, valid, now)
        if recovering is None:
            return False, level, reason
        if state.raised > level:
            level = state.raised
            reason = (f"FAIL-SAFE recovering: held at {LEVEL_NAMES[level]} until the "
                      f"statistics are full and valid for "
                      f"{self.site.fail_safe_recovery:.0f} s ({recovering:.0f} s "
                      f"more); {reason}")
        return True, level, reason

    def _held_fail_safe(self, state, why):
        """The fail-safe level (held or raised, never lowered) and its reason."""
        level = self._fail_safe(state)
        return level, f"FAIL-SAFE ({why}): held at {LEVEL_NAMES[level]}"

    def _vehicle(self, c, state, level, fail_safe, reason, notes, numbers, degraded=()):
        """The :class:`VehicleDecision` of class ``c``; keeps its speed limit and state."""
        if level < RESTRICTED:
            state.speed_limit = math.nan
        speed_limit = state.speed_limit if level == RESTRICTED else math.nan
        if notes:
            reason += "; " + "; ".join(notes)
        state.fail_safe = fail_safe
        p, pu, rate, critical = numbers
        return VehicleDecision(c.name, level, p, pu, rate, speed_limit, critical, reason,
                               fail_safe, degraded)

    def _assess(self, c, a, s, angles):
        """The policy's assessment of class ``c`` at anemometer ``a``, cached per snapshot."""
        cached = self._assessed.get(a.id)
        if cached is None or cached[0] is not s or cached[1] != self.road_condition:
            cached = (s, self.road_condition, {})
            self._assessed[a.id] = cached
        by_class = cached[2]
        surface = self.surfaces.get(c.name)
        hit = by_class.get(c.name)
        if hit is None or hit[0] is not surface:
            inputs = Inputs(c.name, c.reference_speed, a, s, angles, self.road_condition,
                            surface)
            hit = (surface, self.policy.assess(inputs))
            by_class[c.name] = hit
        return hit[1]

    def next_change(self, now, statistics):
        """The earliest time from ``now`` at which the same ``statistics`` can decide otherwise.

        ``now`` is the last update's time; ``inf``: never without new input.

        Between two updates with the same inputs only time moves, and only three things depend
        on it: a hold timer running out (``below_since + hold_time``), a fail-safe recovery
        completing (``valid_since + fail_safe_recovery``), and a valid anemometer's statistics
        ageing past its ``stale_after`` (or a future stamp coming within it).  An update at
        any time before the earliest of those repeats the last state exactly (every state
        change in :meth:`_hold`, :meth:`_fail_safe` and :meth:`_recovering` is idempotent), so
        a caller may skip it; :class:`cw_ros.warning.monitor.WarningMonitor` does.
        """
        times = [math.inf]
        for state in self._states.values():
            if state.below_since is not None:
                times.append(state.below_since + self.site.hold_time)
            if state.raised is not None and state.valid_since is not None:
                times.append(state.valid_since + self.site.fail_safe_recovery)
        for a in self.site.anemometers:
            s = statistics.get(a.id)
            if s is None or int(s.quality) == QUALITY_STALE or not math.isfinite(s.stamp):
                continue
            times += [float(s.stamp) + a.stale_after, float(s.stamp) - a.stale_after]
        # a time already past can change nothing more (an aged snapshot stays aged)
        return min(t for t in times if t >= now)

    def _hold(self, state, raw, now):
        if state.level is None or raw >= state.level:
            state.level, state.below_since = raw, None
            return raw
        if state.below_since is None:
            state.below_since, state.max_below = now, raw
        else:
            state.max_below = max(state.max_below, raw)
        if now - state.below_since >= self.site.hold_time:
            state.level = state.max_below
            state.below_since, state.max_below = (now, raw) if state.level > raw else (None, raw)
        return state.level

    def _fail_safe(self, state):
        level = self.site.fail_safe_level
        wind = NONE if state.level is None else state.level
        state.raised = max(level, wind, NONE if state.raised is None else state.raised)
        state.valid_since = None
        state.below_since = None  # no evidence: the hold restarts when valid data returns
        return state.raised

    def _recovering(self, state, valid, now):
        """Seconds of recovery left after a fail-safe (None: no raise in force any more)."""
        if state.raised is None:
            return None
        if any(int(s.quality) != QUALITY_OK for _, s in valid):
            state.valid_since = None   # thin or doubtful statistics: the recovery restarts
            return self.site.fail_safe_recovery
        if state.valid_since is None:
            state.valid_since = now
        left = self.site.fail_safe_recovery - (now - state.valid_since)
        if left <= 0:
            state.raised = state.valid_since = None
            return None
        return left

    def _decision(self, vehicles, changed, best):
        level = max((v.level for v in vehicles), default=NONE)
        fail_safe = any(self._states[v.vehicle_class].fail_safe for v in vehicles)
        if best is None:
            mean = gust = alpha = math.nan
        else:
            _, s, alpha = best
            mean, gust = float(s.mean_speed), float(s.max_gust)
        degraded = tuple(sorted({d for v in vehicles for d in v.degraded}))
        return Decision(level, fail_safe, self.policy.name, mean, gust, alpha, tuple(vehicles),
                        changed, degraded)


def _finite_or(x, default=-math.inf):
    return x if math.isfinite(x) else default
