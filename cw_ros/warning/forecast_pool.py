"""Forecast models pooled by their Brier scores at the site so far (``model="pool"``).

Why: the shipped ``structural`` model wins on synthetic storms and loses to persistence at 30
and 60 min on real 10-min records; the ``bootstrap`` wins on the real records and loses on the
synthetic storms (docs/engineer.md, Forecast).  Which one a site needs is a property of its
wind, learnt from its own record.  The pool runs both on the same inputs and publishes, per
class and horizon, the weighted mean of their rise probabilities (a linear pool), the weights
following each member's Brier score on the forecasts already resolved.

The weights are the exponentially weighted average forecaster's (Cesa-Bianchi & Lugosi,
*Prediction, learning, and games*, 2006, section 3.3): ``w_m ~ exp(-eta L_m)`` with ``L_m`` the
member's cumulative square loss ``(p_m - y)^2`` and ``eta = 1/2``.  The square loss on [0, 1]
is exp-concave for ``eta <= 1/2`` (ibid., p. 46), so for any sequence of outcomes the pool's
cumulative Brier score stays within ``ln(M) / eta`` (1.39 with two members) of the better
member's (their Proposition 3.1).  Nothing is fitted or tuned: ``eta`` is the bound's, the
weights start equal.

- **Outcome.** A forecast made at ``T`` for class ``c`` and horizon ``h`` is resolved at the
  first forecast time at or after ``T + h``: ``y = 1`` when the published level rose above its
  level at ``T`` at some time in between (as the backtest scores it,
  :mod:`cw_ros.batch.forecast`).  When the period divides the horizon (the defaults: 60 s
  into 10, 30 and 60 min) that is exactly ``(T, T + h]``; otherwise up to one period more.
- **Overlap.** Forecasts every ``period`` of a horizon ``h`` overlap in their outcome windows,
  ``h / period`` of them share each window.  Each one's loss counts ``period / h``, so that one
  window's worth of outcomes moves the weights as much at any period (the node's 60 s and a
  backtest's 300 s learn at the same rate per hour of record).
- Members with no forecast (NaN) for a class take no part in its pooled probability; a
  forecast is scored only where every member has a probability.  Weights are per class and
  horizon (a class that never rises teaches nothing about another).
- **Lifting time.** The members' lifting quantiles are averaged with the 60-min weights
  (quantile averaging, Lichtendahl, Grushka-Cockayne & Winkler 2013, *Management Science* 59,
  1594-1611): ``inf`` where a weighted member says ``inf``.
- **Memory.** Without a losses file the weights start equal at every start of the process
  (and of every record in a backtest).  With one (:func:`read_losses`, :func:`write_losses`;
  the node's ``pool_losses_file``, the backtest's ``--pool-losses``) they start from the
  cumulative losses it holds and go on from there: what a site's own record taught (a
  backtest of its archive writes the sum over its records) survives a restart.  The losses
  only grow: after a long record the weights change slowly (no forgetting; a site whose wind
  changes character needs the file removed).

Validity: as the members'; the guarantee is on the cumulative Brier score, not on calibration
(a pool of a calibrated and an over-forecasting member is neither, until the weights settle).
"""

import dataclasses
import json
import math

from cw_ros.files import load_yaml, read_text, short, write_atomic
from cw_ros.warning.forecast import ClassForecast, Forecast, WarningForecaster

#: The pooled models (cw_ros.warning.forecast.MODELS): the best on synthetic storms and the
#: best on real 10-min records (docs/engineer.md, Forecast), chosen before the pool was scored.
MEMBERS = ("structural", "bootstrap")
#: eta of the exponential weights: the largest for which the square loss is exp-concave
#: (Cesa-Bianchi & Lugosi 2006, section 3.3).
LEARNING_RATE = 0.5
#: The ``format`` of a losses file (:func:`write_losses`).
LOSSES_FORMAT = "cw_ros forecast pool losses 1"


class PooledForecaster:
    """A :class:`~cw_ros.warning.forecast.WarningForecaster` of pooled members (module doc).

    Same interface: :meth:`add_statistics`, :meth:`set_level`, :meth:`forecast`, ``ready``;
    ``weights`` holds the current weights per ``(class, horizon)``.
    """

    def __init__(self, site, surfaces, policy=None, settings=None, members=MEMBERS,
                 losses=None):
        self.settings = settings
        self.members = {m: WarningForecaster(site, surfaces, policy=policy,
                                             settings=dataclasses.replace(settings, model=m))
                        for m in members}
        first = next(iter(self.members.values()))
        self.site, self.policy = first.site, first.policy
        self._classes = set(site.class_names)
        # [T, class, level at T, {member: rise probabilities}, highest level since T,
        #  {horizon: scored}]
        self._pending = []
        self._loss = {(c.name, h): dict.fromkeys(self.members, 0.0)
                      for c in site.classes for h in settings.horizons}
        for key, values in (losses or {}).items():
            if key in self._loss:
                self._loss[key].update({m: v for m, v in values.items() if m in self.members})

    @property
    def losses(self):
        """The cumulative losses ``{(class, horizon): {member: L}}`` (a copy)."""
        return {key: dict(values) for key, values in self._loss.items()}

    def add_statistics(self, anemometer_id, snapshot):
        """As :meth:`WarningForecaster.add_statistics`, for every member."""
        for m in self.members.values():
            m.add_statistics(anemometer_id, snapshot)

    def set_level(self, vehicle_class, level):
        """As :meth:`WarningForecaster.set_level`; also the outcome of pending forecasts."""
        for m in self.members.values():
            m.set_level(vehicle_class, level)
        if vehicle_class in self._classes:
            for entry in self._pending:
                if entry[1] == vehicle_class:
                    entry[4] = max(entry[4], int(level))

    @property
    def ready(self):
        """Whether a level of every class is known."""
        return all(m.ready for m in self.members.values())

    @property
    def has_statistics(self):
        """Whether any statistics arrived."""
        return all(m.has_statistics for m in self.members.values())

    def weights(self, vehicle_class, horizon):
        """``{member: weight}`` now (they sum to 1)."""
        loss = self._loss[(vehicle_class, horizon)]
        best = min(loss.values())
        raw = {m: math.exp(-LEARNING_RATE * (x - best)) for m, x in loss.items()}
        total = sum(raw.values())
        return {m: w / total for m, w in raw.items()}

    def forecast(self, now):
        """The pooled :class:`~cw_ros.warning.forecast.Forecast` at ``now``."""
        st = self.settings
        self._resolve_until(now)
        made = {name: m.forecast(now) for name, m in self.members.items()}
        classes = []
        for j, c in enumerate(self.site.classes):
            per = {name: f.classes[j] for name, f in made.items()}
            classes.append(self._pool(c.name, per))
            level = classes[-1].level
            self._pending.append([now, c.name, level, {
                name: cf.rise_probability for name, cf in per.items()}, level,
                dict.fromkeys(st.horizons, False)])
        first = next(iter(made.values()))
        summary = "; ".join(f"{h / 60:g} min " + "/".join(
            f"{self.mean_weight(m, h):.2f}" for m in self.members) for h in st.horizons)
        model = (f"pool of {', '.join(self.members)} weighted by their Brier scores so far "
                 f"(exponential weights, eta {LEARNING_RATE:g}; mean weights {summary}): "
                 + " | ".join(f.model for f in made.values()))
        return Forecast(float(now), first.policy, first.horizons, model, tuple(classes))

    def mean_weight(self, member, horizon):
        """A member's weight at ``horizon``, averaged over the classes."""
        return sum(self.weights(c.name, horizon)[member]
                   for c in self.site.classes) / len(self.site.classes)

    def _resolve_until(self, now):
        """Score every (forecast, horizon) whose window closed by ``now``."""
        st = self.settings
        keep = []
        for entry in self._pending:
            t, c, level, rises, highest, scored = entry
            for j, h in enumerate(st.horizons):
                if scored[h] or t + h > now + 1e-9:
                    continue
                scored[h] = True
                if any(math.isnan(r[j]) for r in rises.values()):
                    continue
                y = 1.0 if highest > level else 0.0
                for m, r in rises.items():
                    self._loss[(c, h)][m] += (r[j] - y) ** 2 * st.period / h
            if not all(scored.values()):
                keep.append(entry)
        self._pending = keep

    def _pool(self, vehicle_class, per):
        st = self.settings
        any_cf = next(iter(per.values()))
        rise = []
        for j, h in enumerate(st.horizons):
            w = self.weights(vehicle_class, h)
            have = {m: cf.rise_probability[j] for m, cf in per.items()
                    if not math.isnan(cf.rise_probability[j])}
            total = sum(w[m] for m in have)
            rise.append(sum(w[m] * p for m, p in have.items()) / total if have else math.nan)
        w = self.weights(vehicle_class, max(st.horizons))

        def average(field):
            values = {m: getattr(cf, field) for m, cf in per.items()}
            have = {m: v for m, v in values.items() if not math.isnan(v)}
            if not have:
                return math.nan
            if any(math.isinf(v) for v in have.values()):
                return math.inf
            total = sum(w[m] for m in have)
            return sum(w[m] * v for m, v in have.items()) / total

        return ClassForecast(vehicle_class, any_cf.level, tuple(rise), average("lift_time"),
                             average("lift_time_lower"), average("lift_time_upper"),
                             average("lift_probability"))


def make_forecaster(site, surfaces, policy=None, settings=None, losses=None):
    """The forecaster of ``settings.model``.

    A :class:`PooledForecaster` for ``"pool"``, starting from ``losses`` (:func:`read_losses`).
    """
    if settings.model == "pool":
        return PooledForecaster(site, surfaces, policy=policy, settings=settings,
                                losses=losses)
    return WarningForecaster(site, surfaces, policy=policy, settings=settings)


def add_losses(a, b):
    """``a + b``, key by key (losses of two records, or of a file and a record)."""
    out = {key: dict(values) for key, values in a.items()}
    for key, values in b.items():
        row = out.setdefault(key, {})
        for m, v in values.items():
            row[m] = row.get(m, 0.0) + v
    return out


def write_losses(path, losses, site_id, period):
    """Write ``losses`` (``PooledForecaster.losses``) to ``path`` atomically, as JSON."""
    document = {
        "format": LOSSES_FORMAT, "site_id": str(site_id), "members": list(MEMBERS),
        "learning_rate": LEARNING_RATE, "period": float(period),
        "losses": {c: {f"{h:g}": {m: float(v) for m, v in values.items()}
                       for (c2, h), values in sorted(losses.items()) if c2 == c}
                   for c in sorted({c for c, _ in losses})}}
    write_atomic(path, lambda fh: fh.write(json.dumps(document, indent=1) + "\n"),
                 binary=False)


def read_losses(path, site, horizons):
    """The losses of a file :func:`write_losses` wrote: ``{(class, horizon): {member: L}}``.

    Raises ValueError naming the file and the field: another format, another site, members
    other than :data:`MEMBERS`, an unknown class or horizon, a loss that is not a finite
    number >= 0.  (``period`` is informative: the losses are per outcome window, the same at
    any period.)
    """
    text = read_text(path, what="forecast pool losses file")
    try:
        doc = load_yaml(text)          # JSON is YAML; no aliases, no duplicate keys
    except Exception as exc:
        raise ValueError(f"{path}: not a losses file ({exc})") from None

    def bad(field, value, expected):
        return ValueError(f"{path}: {field}: expected {expected}, got {short(value)}")

    if not isinstance(doc, dict) or doc.get("format") != LOSSES_FORMAT:
        raise bad("format", doc.get("format") if isinstance(doc, dict) else doc,
                  repr(LOSSES_FORMAT))
    if doc.get("site_id") != site.site_id:
        raise bad("site_id", doc.get("site_id"), repr(site.site_id))
    if doc.get("members") != list(MEMBERS):
        raise bad("members", doc.get("members"), list(MEMBERS))
    table = doc.get("losses")
    if not isinstance(table, dict):
        raise bad("losses", table, "a mapping class -> horizon -> member -> loss")
    known = {f"{h:g}": h for h in horizons}
    out = {}
    for c, per_horizon in table.items():
        if c not in site.class_names:
            raise bad("losses", c, f"a class of the site ({', '.join(site.class_names)})")
        if not isinstance(per_horizon, dict):
            raise bad(f"losses.{c}", per_horizon, "a mapping horizon -> member -> loss")
        for key, values in per_horizon.items():
            if str(key) not in known:
                raise bad(f"losses.{c}", key, f"a horizon in s ({', '.join(known)})")
            if not isinstance(values, dict) or sorted(values) != sorted(MEMBERS):
                raise bad(f"losses.{c}.{key}", values, f"a loss of each of {list(MEMBERS)}")
            for m, v in values.items():
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not (
                        math.isfinite(v) and v >= 0):
                    raise bad(f"losses.{c}.{key}.{m}", v, "a finite number >= 0")
            out[(c, known[str(key)])] = {m: float(v) for m, v in values.items()}
    return out
