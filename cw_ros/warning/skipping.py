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

Where the monitor cannot prove a skip it evaluates: a policy without a ``raw`` step, or a site
with journey ``sections`` (``getattr(site, "sections", None)``; their journey probability
combines several anemometers in ways this key does not cover) always takes the exact per-snapshot
engine path.

Not used by the live node: live, one evaluation per snapshot is cheap next to the DDS traffic,
and the node publishes a heartbeat with the current numbers.
"""

import math

from cw_ros.messages import RESTRICTED
from cw_ros.warning.monitor import WarningMonitor
from cw_ros.warning.policies import Inputs
from cw_ros.wind.statistics import QUALITY_STALE


def _finite_or(x, default=-math.inf):
    return x if math.isfinite(x) else default


class SkippingMonitor(WarningMonitor):
    """:class:`~cw_ros.warning.monitor.WarningMonitor` with exact skips (module docstring).

    ``evaluated`` and ``skipped`` count full evaluations and skipped ones.
    """

    def __init__(self, engine, stale_after):
        super().__init__(engine, stale_after)
        site = engine.site
        self.enabled = (getattr(site, "sections", None) is None
                        and callable(getattr(engine.policy, "raw", None)))
        self._key = None      # the raw key at the last full evaluation
        self._raw = {}        # anemometer id -> (snapshot, road condition, {class: Raw})
        self.evaluated = 0
        self.skipped = 0

    def on_snapshot(self, anemometer_id, snapshot, now):
        """As :meth:`WarningMonitor.on_snapshot`; skips evaluations that repeat the state."""
        previous = self.snapshots.get(anemometer_id)
        self.snapshots[anemometer_id] = snapshot
        self._data_now = max(self._data_now, now)
        self._silent_beats = 0
        if (self.decision is not None and previous is not None
                and int(previous.quality) == int(snapshot.quality) == QUALITY_STALE
                and self._data_now < self._deadline):
            return self.decision, False
        if self.enabled and self.decision is not None and self._data_now < self._deadline:
            key, limits = self._raw_key(self._data_now)
            if key == self._key:
                states = self.engine._states
                for name, limit in limits.items():   # what _decide_class sets on RESTRICTED
                    states[name].speed_limit = limit
                self._deadline = self.engine.next_change(self._data_now, self.snapshots)
                self.skipped += 1
                return self.decision, False
        return self._evaluate(self._data_now)

    def _evaluate(self, now):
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
            levels.append(best.level)
            if best.level == RESTRICTED:
                limits[c.name] = best.speed_limit
        key = (tuple((a.id, int(s.quality)) for a, s in valid), condition, tuple(levels))
        return key, limits

    def _raws(self, a, s, condition):
        """Class -> the policy's ``Raw`` at snapshot ``s`` of anemometer ``a``, once per snapshot.

        The inputs are exactly those of the engine's ``_assess``.
        """
        cached = self._raw.get(a.id)
        if cached is not None and cached[0] is s and cached[1] == condition:
            return cached[2]
        engine = self.engine
        angles = engine._angles(s)[0]
        by_class = {c.name: engine.policy.raw(Inputs(c.name, c.reference_speed, a, s, angles,
                                                     condition, engine.surfaces.get(c.name)))
                    for c in engine.site.classes}
        self._raw[a.id] = (s, condition, by_class)
        return by_class
