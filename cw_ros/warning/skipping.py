"""A warning monitor that skips the engine's evaluations known to repeat the last state.

The batch analysis (``crosswind bags analyze``) evaluates the decision engine on every
statistics snapshot, as ``wind_warning`` does: two anemometers at one snapshot per second are
7 200 evaluations per hour of data, each assessing every class at the new snapshot and writing
reason texts, critical wind speeds and numbers that nobody reads unless the decision changed
(only changes are recorded).  :class:`SkippingMonitor` gives exactly the same decisions while
doing the full evaluation only where the state can change.

Why a skip is exact.  Between two evaluations the engine's state per class (wind level, hold
timer, highest raw level while held, fail-safe raise, recovery timer, published level) changes
only through (see :mod:`cw_ros.warning.engine`):

- the raw level of the class: the highest level over the valid anemometers whose assessment is
  not fail-safe, or "none usable" (then the fail-safe branch);
- which anemometers are valid and whether each is OK or DEGRADED (the recovery rule);
- time: a hold timer running out, a recovery completing, statistics ageing past
  ``stale_after`` -- all of them no earlier than the engine's ``next_change`` deadline;
- the speed limit of a RESTRICTED raw level (a number carried in the state and published
  while the level is held).

So when a new snapshot leaves every class's raw level and the valid anemometers with their
qualities as they were at the last full evaluation, and the data time is before the deadline,
every state transition of an update is the identity (the engine's transitions are idempotent
for repeated inputs: ``_hold`` with the same raw level, ``_fail_safe``, ``_recovering`` with the
same qualities) except the speed limit, which is set here as the engine would set it.  The
skipped update would have reported "unchanged"; nothing is recorded for it.  The raw levels
come from the policies' own :meth:`raw` step (the one ``assess`` decides on), so they cannot
drift from the engine's; a test compares this monitor with the plain one on storms, dropouts
and archives with gaps, change for change and number for number.

Under the risk policy most of what is left is the surface lookup of every class at every new
snapshot (to know its raw level).  :class:`_LevelBound` proves a NONE or ADVISORY level unchanged
without the lookup when the wind moved too little since the last exact lookup to cross a
threshold (a Lipschitz bound of the surface's log table; it reads the table and axes of
:class:`cw_ros.surfaces.surface.Surface` and assumes its multilinear interpolation of
``log P``: a change of that kernel must revisit the bound).  RESTRICTED and CLOSED are always
looked up.

Where the monitor cannot prove a skip it evaluates: a policy without a ``raw`` step, or a site
with ``sections`` (``site.sections`` not empty; a section's wind and the journey probability
combine several anemometers in ways this key does not cover) always takes the exact
per-snapshot engine path.

Not used by the live node: live, one evaluation per snapshot is cheap next to the DDS traffic,
and the node publishes a heartbeat with the current numbers.
"""

import bisect
import math

import numpy as np

from cw_ros.messages import RESTRICTED
from cw_ros.warning.monitor import WarningMonitor
from cw_ros.warning.policies import PEAK_FACTOR, Inputs, Raw, RiskPolicy
from cw_ros.wind.profile import turbulence_intensity


def _finite_or(x, default=-math.inf):
    return x if math.isfinite(x) else default


class SkippingMonitor(WarningMonitor):
    """:class:`~cw_ros.warning.monitor.WarningMonitor` with exact skips (module docstring).

    ``evaluated`` and ``skipped`` count full evaluations and skipped ones.
    """

    def __init__(self, engine, stale_after):
        super().__init__(engine, stale_after)
        site = engine.site
        self.enabled = (not getattr(site, "sections", None)   # () or absent: no sections
                        and callable(getattr(engine.policy, "raw", None)))
        self._key = None      # the raw key at the last full evaluation
        # risk policy: class -> _LevelBound for the site's road condition (None: not risk)
        self._bounds = None
        if self.enabled and isinstance(engine.policy, RiskPolicy):
            self._bounds = {c.name: _LevelBound(engine.surfaces[c.name], site,
                                                engine.road_condition, c.reference_speed)
                            for c in site.classes if c.name in engine.surfaces
                            and engine.road_condition in engine.surfaces[c.name].conditions}
        self._raw = {}        # anemometer id -> (snapshot, road condition, {class: Raw})
        # risk policy: (class, anemometer id) -> _SpeedLimitBound, the surface it looks up
        self._limit_surfaces = {}
        self.evaluated = 0
        self.skipped = 0
        # anemometer id -> (RawTable, road condition): the policy's raw levels of a whole
        # record (cw_ros.warning.raw_table), used where certain; _rows: anemometer id ->
        # (snapshot, row of the table it is)
        self._tables = {}
        self._rows = {}
        self.from_table = 0

    def set_table(self, anemometer_id, table, condition):
        """Use ``table`` (:class:`~cw_ros.warning.raw_table.RawTable`) for this anemometer."""
        self._tables[anemometer_id] = (table, condition)

    def set_row(self, anemometer_id, snapshot, row):
        """``snapshot`` (the next one :meth:`on_snapshot` gets) is row ``row`` of the table."""
        self._rows[anemometer_id] = (snapshot, row)

    @property
    def counts(self):
        """Full evaluations, skipped ones, risk levels proved by the bound, levels looked up."""
        bounds = (self._bounds or {}).values()
        limits = self._limit_surfaces.values()
        return {"evaluated": self.evaluated, "skipped": self.skipped,
                "levels_proved": sum(b.proved for b in bounds),
                "levels_computed": sum(b.computed for b in bounds),
                "limits_proved": sum(b.proved for b in limits),
                "limits_computed": sum(b.computed for b in limits)}

    def _evaluate(self, now):
        """The engine's update at ``now``, or its known outcome (module docstring).

        Both ways in, a snapshot (:meth:`on_snapshot`) and a heartbeat in silence
        (:meth:`on_heartbeat`), come here: an update is skipped when the data time is before
        the engine's deadline and the raw key equals the last full evaluation's.
        """
        if self.enabled and self.decision is not None and now < self._deadline:
            key, limits = self._raw_key(now)
            if key == self._key:
                states = self.engine._states
                for name, limit in limits.items():   # what _decide_class sets on RESTRICTED
                    states[name].speed_limit = limit
                self._deadline = self.engine.next_change(now, self.snapshots)
                self.skipped += 1
                return self.decision, False
        result = super()._evaluate(now)
        self.evaluated += 1
        if self.enabled:
            self._key = self._raw_key(now)[0]
        return result

    def _raw_key(self, now):
        """What the engine's state transitions depend on at ``now``, and the RESTRICTED limits.

        ``(valid anemometers with their quality, road condition, per class the raw level or
        None when no valid anemometer can assess it)``, and class -> speed limit of the
        deciding anemometer for the classes whose raw level is RESTRICTED.
        """
        engine = self.engine
        valid, _ = engine._valid_anemometers(now, self.snapshots)
        condition = engine.road_condition
        per_anemometer = [self._raws(a, s, condition) for a, s in valid]
        levels, limits = [], {}
        for c in engine.site.classes:
            usable = [r[c.name] for r in per_anemometer if not r[c.name].fail_safe]
            if not usable:
                levels.append(None)
                continue
            best = max(usable, key=lambda r: (r.level, _finite_or(r.severity)))
            if best.level == RESTRICTED and len(usable) > 1 and _near_tie(best, usable):
                # which anemometer's limit counts rests on severities equal to the table's
                # rounding: decide it on the policy's own numbers
                exact = [self._raws(a, s, condition, exact=True)[c.name] for a, s in valid]
                usable = [r for r in exact if not r.fail_safe]
                best = max(usable, key=lambda r: (r.level, _finite_or(r.severity)))
            levels.append(best.level)
            if best.level == RESTRICTED:
                limits[c.name] = best.speed_limit
        key = (tuple((a.id, int(s.quality)) for a, s in valid), condition, tuple(levels))
        return key, limits

    def _raws(self, a, s, condition, exact=False):
        """Class -> the policy's ``Raw`` at snapshot ``s`` of anemometer ``a``, once per snapshot.

        The inputs are exactly those of the engine's ``_assess``.  Under the risk policy a
        class whose level is NONE or ADVISORY far from both thresholds keeps its level without
        a surface lookup when the bound of :class:`_LevelBound` proves it.
        """
        cached = self._raw.get(a.id)
        if not exact and cached is not None and cached[0] is s and cached[1] == condition:
            return cached[2]
        engine = self.engine
        table, row = None, None
        if not exact and a.id in self._tables and self._tables[a.id][1] == condition:
            hint = self._rows.get(a.id)
            if hint is not None and hint[0] is s:
                table, row = self._tables[a.id][0], hint[1]
        if table is not None:
            by_class = {}
            for c in engine.site.classes:
                entry = table.entry(c.name, row) if c.name in table.certain else None
                if entry is None:
                    break
                by_class[c.name] = Raw(entry[0], False, entry[2], entry[1], None)
            else:
                self.from_table += 1
                self._raw[a.id] = (s, condition, by_class)
                return by_class
        angles = engine._angles(s)[0]
        by_class = {}
        for c in engine.site.classes:
            bound = self._bounds.get(c.name) if self._bounds is not None else None
            surface = engine.surfaces.get(c.name)
            if bound is not None and bound.usable:
                surface = self._limit_surfaces.get((c.name, a.id))
                if surface is None:
                    surface = self._limit_surfaces[(c.name, a.id)] = _SpeedLimitBound(
                        engine.surfaces[c.name], bound)
            inputs = Inputs(c.name, c.reference_speed, a, s, angles, condition, surface)
            if bound is not None:
                by_class[c.name] = bound.raw(engine.policy, a.id, inputs)
            else:
                by_class[c.name] = engine.policy.raw(inputs)
        self._raw[a.id] = (s, condition, by_class)
        return by_class


class _LevelBound:
    """Proves a risk level unchanged between two snapshots without the surface lookup.

    The risk policy's level below RESTRICTED depends only on ``P_G`` against the advisory
    and restricted thresholds.  ``log P_G`` is the multilinear interpolation of the surface's
    log table, so at a fixed vehicle speed it is Lipschitz in ``u0`` and ``alpha_w`` with
    the largest node-to-node slopes of the table, ``L_u`` and ``L_a`` (a convex combination
    of node slopes never exceeds the largest).  Moving from a reference point, where ``P_G``
    was computed exactly, to a new one changes ``log P_G`` of each carriageway's angle, and
    so of their maximum, by at most ``L_u |du0| + L_a max |dalpha|``.  When that stays below
    the reference's distance to both thresholds in log space (less 1e-9 for rounding), the
    level is the reference's.  Only inside the grid (``u0`` up to the last node, where the
    scalar path interpolates; above it the surface jumps to its above-range value), with the
    same number of angles, and never for RESTRICTED or CLOSED (their speed limit and the
    CLOSED test need the exact lookup).  ``proved`` and ``computed`` count both outcomes.
    """

    MARGIN = 1e-9   # log space; rounding of the interpolation and exp/log is ~1e-13
    U0_ROUNDING = 1e-12   # relative; _surface_speed against the policy's conversion, ~1e-16

    def __init__(self, surface, site, condition, reference_speed):
        table = surface._log[surface.condition_index(condition), ..., int(site.use_upper_bound)]
        u, v, a = (np.asarray(x, dtype=float) for x in surface._axes_list)
        self.slope_u = float(np.max(np.abs(np.diff(table, axis=0)) / np.diff(u)[:, None, None]))
        self.slope_a = float(np.max(np.abs(np.diff(table, axis=2)) / np.diff(a)[None, None, :]))
        self.u_top, self.a_lo, self.a_hi = float(u[-1]), float(a[0]), float(a[-1])
        self.usable = (math.isfinite(self.slope_u) and math.isfinite(self.slope_a)
                       and float(v[0]) <= reference_speed <= float(v[-1]))
        th = site.thresholds
        self.log_thresholds = (math.log(th.advisory), math.log(th.restricted))
        self.condition = condition
        self.upper = bool(site.use_upper_bound)
        self._ref = {}     # anemometer id -> (u0, angles, log P_G, Raw)
        self.proved = self.computed = 0
        self._z_ref = float(surface.metadata["reference_height"])
        self._z0_surface = float(surface.metadata["roughness_length"])
        self._shelter = site.shelter_factor
        self._conversion = {}   # anemometer id -> constants of _surface_speed

    def _surface_speed(self, policy, inputs):
        """``u0`` at the surface's height and terrain, as ``RiskPolicy._to_surface_speed``.

        The same formula with its snapshot-independent logarithms kept per anemometer (the
        policy recomputes them for every class at every snapshot).  Only the proof uses it, and
        the proof allows ``U0_ROUNDING`` for any rounding apart from the policy's (a test
        compares both); a policy with another conversion uses its own.
        """
        if type(policy)._to_surface_speed is not RiskPolicy._to_surface_speed:
            return policy._surface_speed_of(inputs, inputs.surface)[0]
        anem, snap = inputs.anemometer, inputs.snapshot
        c = self._conversion.get(anem.id)
        if c is None or c[0] is not anem:
            z0, z_ref = anem.roughness_length, self._z_ref
            c = self._conversion[anem.id] = (
                anem, math.log(z_ref / z0), math.log(anem.height / z0),
                turbulence_intensity(z_ref, z0), math.log(anem.height / z0)
                / math.log(z_ref / z0), 1.0 + PEAK_FACTOR * turbulence_intensity(
                    z_ref, self._z0_surface))
        _, up, down, i_site, ti_scale, surface_gust = c
        u_ref = snap.mean_speed * up / down * self._shelter
        ti = getattr(snap, "turbulence_intensity", math.nan)
        if math.isfinite(ti) and ti > 0:
            i_site = max(i_site, ti * ti_scale)
        return u_ref * max(1.0, (1.0 + PEAK_FACTOR * i_site) / surface_gust)

    def _inside(self, u0, angles):
        # (1 + U0_ROUNDING): a u0 from _surface_speed stays inside with its rounding
        return (bool(angles) and math.isfinite(u0) and u0 * (1.0 + self.U0_ROUNDING) <= self.u_top
                and all(self.a_lo <= x <= self.a_hi for x in angles))

    def raw(self, policy, anemometer_id, inputs):
        """The policy's ``Raw`` for ``inputs``: proved from the reference, or computed."""
        if not self.usable or inputs.road_condition != self.condition:
            return policy.raw(inputs)
        u0 = self._surface_speed(policy, inputs)
        angles = inputs.wind_angles
        ref = self._ref.get(anemometer_id)
        if ref is not None and len(angles) == len(ref[1]) and self._inside(u0, angles):
            change = (self.slope_u * (abs(u0 - ref[0]) + self.U0_ROUNDING * (u0 + ref[0]))
                      + self.slope_a * max(abs(x - y) for x, y in zip(angles, ref[1])))
            distance = min(abs(ref[2] - t) for t in self.log_thresholds)
            if change + self.MARGIN < distance:
                self.proved += 1
                return ref[3]
        raw = policy.raw(inputs)
        self.computed += 1
        if not raw.fail_safe and raw.level < RESTRICTED and self._inside(u0, angles):
            self._ref[anemometer_id] = (u0, angles, math.log(raw.severity), raw)
        else:
            self._ref.pop(anemometer_id, None)
        return raw


def _near_tie(best, usable):
    """Another RESTRICTED raw with another limit whose severity is within rounding of ``best``'s."""
    for r in usable:
        if r is not best and r.level == RESTRICTED and r.speed_limit != best.speed_limit \
                and abs(r.severity - best.severity) <= 1e-8 * abs(best.severity):
            return True
    return False


def _cell(axis, x):
    """Cell index and fraction of ``x`` on a sorted list (inside it), as the surface locates."""
    i = min(max(bisect.bisect_right(axis, x) - 1, 0), len(axis) - 2)
    return i, min(max((x - axis[i]) / (axis[i + 1] - axis[i]), 0.0), 1.0)


class _SpeedLimitBound:
    """A class's surface as the risk policy sees it, with ``max_vehicle_speed`` proved unchanged.

    A RESTRICTED or CLOSED level is looked up at every snapshot (``_LevelBound`` does not prove
    them), and most of that lookup is :meth:`Surface.max_vehicle_speed`: ``P_G`` over a scan
    of ``v0`` (every ``step`` m/s and every node), the answer the last scan point before the
    first ``P_G > p``.  That answer is a scan point, so it stays the same while every
    ``log P_G`` before the first exceedance stays below ``log p`` and the first one above it.
    Each scan point's ``log P_G`` moves by at most ``L_u |du0| + L_a |dalpha|``, with ``L_u``
    the largest node-to-node slope in ``u0`` of the table's cells between the two ``u0``
    (over every ``v0`` and ``alpha_w`` node: inside a cell the interpolant's slope is a convex
    combination of those) and ``L_a`` likewise in ``alpha_w`` -- the argument of
    :class:`_LevelBound`, cell by cell, valid at every scan ``v0``.  When that stays below the
    reference scan's smallest distance to ``log p`` (less ``_LevelBound.MARGIN``) the answer
    is the reference's.  Only inside the grid, for the bound's condition and column and the
    same ``p`` and ``step``.  Otherwise the scan runs, on the surface's interpolation
    factored (bilinear in ``u0`` and ``alpha_w`` at the ``v0`` nodes, then linear in ``v0``:
    the same multilinear interpolant, equal to rounding, ~1e-13 in ``log P``), and its answer
    is taken only when every scan point it rests on lies more than ``2 MARGIN`` from ``log p``
    (the new reference); nearer, the surface scans itself.  Everything but
    ``max_vehicle_speed`` is the surface's own (a test compares the answers with the
    surface's on random walks through the restricted range).  One per
    class and anemometer (each its own reference).
    """

    def __init__(self, surface, bound):
        self._surface = surface
        self._bound = bound
        # read at every assessment: held here, not looked up through __getattr__
        self.metadata, self.conditions = surface.metadata, surface.conditions
        self._ref = None      # (p, step, u0, alpha, margin, answer)
        self.proved = self.computed = 0
        # per grid cell the largest node-to-node slope over every other axis (the bound
        # of a move inside those cells; the largest over the cells a move crosses)
        table = surface._log[surface.condition_index(bound.condition), ..., int(bound.upper)]
        u, _, a = (np.asarray(x, dtype=float) for x in surface._axes_list)
        self._u, self._a = u.tolist(), a.tolist()
        self._table = table
        self._scans = None    # (step, scan, v0 cell, fraction) of the last step asked for
        self._slope_u = (np.max(np.abs(np.diff(table, axis=0)), axis=(1, 2))
                         / np.diff(u)).tolist()
        self._slope_a = (np.max(np.abs(np.diff(table, axis=2)), axis=(0, 1))
                         / np.diff(a)).tolist()

    def _scan(self, step):
        """The v0 scan of ``Surface.max_vehicle_speed`` with each point's v0 cell and fraction."""
        if self._scans is None or self._scans[0] != step:
            v = np.asarray(self._surface.vehicle_speed, dtype=float)
            scan = np.union1d(np.arange(v[0], v[-1], step), self._surface.vehicle_speed)
            iv = np.clip(np.searchsorted(v, scan, side="right") - 1, 0, v.size - 2)
            tv = np.clip((scan - v[iv]) / (v[iv + 1] - v[iv]), 0.0, 1.0)
            self._scans = (step, scan, iv, tv)
        return self._scans

    def _slope(self, axis, slopes, x0, x1):
        """The largest cell slope over the cells between ``x0`` and ``x1`` (inside the grid)."""
        lo = max(bisect.bisect_right(axis, min(x0, x1)) - 1, 0)
        hi = max(min(bisect.bisect_left(axis, max(x0, x1)), len(slopes)), lo + 1)
        return slopes[lo] if hi == lo + 1 else max(slopes[lo:hi])

    def __getattr__(self, name):
        return getattr(self._surface, name)

    def max_vehicle_speed(self, p, u0, alpha_w, condition, upper=False, step=0.25):
        """:meth:`cw_ros.surfaces.surface.Surface.max_vehicle_speed`, proved or computed."""
        bound, surface = self._bound, self._surface
        p, u0, alpha_w = float(p), float(u0), float(alpha_w)
        usable = (condition == bound.condition and bool(upper) == bound.upper
                  and 0.0 < p <= 1.0 and bound._inside(u0, (alpha_w,)))
        if not usable:
            self._ref = None
            return surface.max_vehicle_speed(p, u0, alpha_w, condition, upper=upper, step=step)
        ref = self._ref
        if ref is not None and ref[0] == p and ref[1] == step:
            change = (self._slope(self._u, self._slope_u, u0, ref[2]) * abs(u0 - ref[2])
                      + self._slope(self._a, self._slope_a, alpha_w, ref[3])
                      * abs(alpha_w - ref[3]))
            if change + bound.MARGIN < ref[4]:
                self.proved += 1
                return ref[5]
        self.computed += 1
        step, scan, iv, tv = self._scan(step)
        # log P_G at every scan point: the surface's multilinear interpolation of its log
        # table, factored (bilinear in u0 and alpha_w at the v0 nodes, then linear in v0):
        # equal to the surface's to rounding (~1e-13), so a point decides only farther than
        # MARGIN from log p; nearer, the surface scans itself
        axis_u, _, axis_a = surface._axes_list
        iu, tu = _cell(axis_u, u0)
        ia, ta = _cell(axis_a, alpha_w)
        t = self._table
        col = ((1.0 - tu) * (1.0 - ta) * t[iu, :, ia] + (1.0 - tu) * ta * t[iu, :, ia + 1]
               + tu * (1.0 - ta) * t[iu + 1, :, ia] + tu * ta * t[iu + 1, :, ia + 1])
        excess = (1.0 - tv) * col[iv] + tv * col[iv + 1] - math.log(p)
        above = np.nonzero(excess > 0.0)[0]
        k = int(above[0]) if above.size else scan.size
        margin = float(np.min(np.abs(excess[:k + 1]))) - bound.MARGIN
        if not margin > bound.MARGIN:
            self._ref = None
            return surface.max_vehicle_speed(p, u0, alpha_w, condition, upper=upper, step=step)
        answer = float(scan[-1]) if k == scan.size else math.nan if k == 0 else float(scan[k - 1])
        self._ref = (p, step, u0, alpha_w, margin, answer) if margin > 0 else None
        return answer
