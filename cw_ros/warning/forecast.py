"""Short-term forecasts of warning levels: the probability of a rise, the time until lifting.

For every vehicle class of a site, at forecast times ``T = k * period`` (s of the statistics'
time axis): the probability that the class's published level rises above its level at ``T``
within the next 10, 30 and 60 minutes, and the time until the level can be lifted (the raw
level below the current one for ``hold_time`` without interruption, the engine's hysteresis)
with its spread.

Model (fitted online, per anemometer and class, to the anemometer's own history; nothing
fitted offline):

- What decides a level is the anemometer's 10-min mean ``u0`` (eq. 2.5, as ``wind_stats``
  publishes it) against the policy's *reach* winds (``Assessment.reach``: the mean at which
  the class reaches each level, from the latest statistics -- the risk policy's surfaces at the
  current wind angle and turbulence, a gust scheme's threshold over the current gust factor).
  Both move: the mean with the storm, the reach with the direction, the turbulence intensity
  and the gust factor.  So the modelled quantity is the *margin*
  ``z = ln u0 - ln u_reach`` to the lowest reach of the levels above the current one (for a
  rise) or of the current level and above (for lifting), sampled on a grid of ``step``
  seconds (the first valid statistics of each bin, with the policy's reach at that snapshot;
  STALE statistics and means that are not positive fill no bin).
- ``z`` follows an ARIMA(p, 1, 0) model, ``dz_t = sum_i a_i dz_{t-i} + e_t``,
  ``e_t ~ N(0, s^2)``, fitted by least squares over the last ``history`` seconds (a sliding
  window, so a storm's changing behaviour is followed).  The log scale makes the innovations
  multiplicative (the spread of ``u0`` grows with ``u0``, as turbulence does, eq. 2.6);
  differencing (no intercept) lets a rising or falling storm go on with the momentum the
  recent history shows, damped by the fitted ``a_i``.
- Uncertainty: each Monte Carlo path draws its own parameters from their posterior under the
  flat prior ``p(a, s^2) ~ 1 / s^2`` -- the innovation variance ``s^2 = dof s_hat^2 /
  chi2_dof`` (``dof``: the fit's residual degrees of freedom), then the coefficients from
  ``N(a_hat, s^2 (X'X)^-1)`` -- and its innovations from ``N(0, s^2)``, so the spread holds
  both the weather's randomness and the uncertainty of a fit to a short history (the
  one-step predictive is Student's t with ``dof`` degrees of freedom, wider than the normal
  for the 30-row fits at the start of a record).  ``n_paths`` paths, seeded per forecast
  time (``seed``, ``k``): the same inputs give the same numbers, live and offline.
- All series of a site share the innovations (fully correlated weather: one storm over one
  crossing; estimate: the anemometers of a crossing are a few hundred metres apart, far less
  than the storm's scale of tens of km, section 6.1.3), each with its own ``s`` and ``a_i``.
- A rise: some anemometer's margin reaches zero at some grid point within the horizon (a
  first passage: the maximum over the horizon, not the value at its end; the engine's
  worst-anemometer rule; levels rise at once).  The gust distribution enters through the
  policy: the risk policy's ``P_G`` surfaces integrate the gusts at a given mean (chapter 5),
  a gust scheme's reach is its threshold over the measured gust factor, whose changes the
  margin series carries.
- Lifting: the level falls when the raw level has stayed below it for ``hold_time``, i.e. every
  anemometer's margin to the current level's reach below zero; the time the raw level has
  already been below it at ``T`` (seen at earlier forecast times, so to one ``period``)
  counts.  Paths that do not lift within ``max_horizon`` count as not lifted (``inf``); the
  lifting time reported is the median over the paths with the 10 % and 90 % quantiles
  (``inf`` where beyond ``max_horizon``), plus the fraction of paths lifted.

Validity: minutes to an hour ahead of a wind whose statistics behave like the recent
``history`` (a front or a storm's eye passing within the horizon is only in the forecast as far
as the recent trend shows it); a grid with fewer than ``min_points`` complete rows gives no
forecast (NaN) for that anemometer.  The grid has one point per ``step``: a crossing of the
threshold by the 1-s statistics that begins and ends between two grid points is not in the
model (the rise probability is then understated).  Classes fail-safe in the warning keep
their published level as the level a rise is counted from; a class with no valid anemometer
or no assessable reach gets NaN.  No numbers of the dissertation are tuned here: ``p``,
``step``, ``history`` and ``n_paths`` are modelling choices (defaults below, each with its
reason).
"""

import dataclasses
import math

import numpy as np
from scipy import stats

from cw_ros.messages import CLOSED, NONE
from cw_ros.warning.policies import Inputs, fold_angle, make_policy
from cw_ros.wind.statistics import QUALITY_STALE, wind_angle

#: Forecast horizons, s: 10, 30 and 60 minutes (issue 12).
HORIZONS = (600.0, 1800.0, 3600.0)
#: Recalibration of the rise probabilities, per horizon ``(h, a, b)``:
#: ``p' = 1 / (1 + exp(-(a + b logit p)))`` (logistic / Platt recalibration, Wilks,
#: *Statistical methods in the atmospheric sciences*, 3rd ed., section 8.4), applied to the
#: Monte Carlo probabilities only (a class that cannot rise keeps 0); empty: none.
#: Off, because it did not carry over.  ``scripts/calibrate_forecast.py`` fitted
#: ((600, -1.1148, 0.6895), (1800, -0.535, 0.4), (3600, 1.9557, 0.9491)) on six 2-h training
#: storms (synth-storm seeds 11-16); on the held-out shipped storm and test storms (seeds 1-3)
#: it made the Brier score worse at 10 min (0.0657 -> 0.0713) and 60 min (0.0731 -> 0.1059),
#: hardly better at 30 min (0.1702 -> 0.1666), and left 30 min outside the calibration band
#: either way: the raw model's reliability is not a monotone function of p that one storm set
#: shares with another (bins of p 0.14 say 0.37 on the held-out storms, 0.19 on the training
#: ones).  Kept as a setting so that a site can apply one fitted to its own record.
CALIBRATION = ()
#: logit p of p clipped to [1e-3, 1 - 1e-3]: 500 paths resolve 1/500, so a Monte Carlo 0 or 1
#: means "fewer than one path in 500" (scripts/calibrate_forecast.py uses the same clip)
CALIBRATION_EPS = 1e-3
#: Bounds of a simulated margin ln(u0 / u_reach): a sampled coefficient pair near a unit root
#: must not run away; a factor of 100 either way is far beyond any level change.
MARGIN_MIN, MARGIN_MAX = -math.log(100.0), math.log(100.0)


@dataclasses.dataclass(frozen=True)
class ForecastSettings:
    """Settings of the forecaster; defaults with their reasons.

    ``period``: a forecast every 60 s (signs and operators need minutes, not seconds).
    ``step``: 60 s grid of the 10-min mean (ten grid points per averaging window: the mean's
    own correlation is resolved).  ``order``: AR order 2 of the differences (momentum and its
    damping; estimate).  ``history``: 3 h sliding fit window (three times the longest
    horizon).  ``min_points``: 30 rows (15 per coefficient) before any forecast.
    ``n_paths``: 500 paths (Monte Carlo standard error of a probability <= 0.022).
    ``max_horizon``: 3 h of simulated future for the lifting time.
    """

    period: float = 60.0
    step: float = 60.0
    order: int = 2
    history: float = 10800.0
    min_points: int = 30
    n_paths: int = 500
    max_horizon: float = 10800.0
    horizons: tuple = HORIZONS
    seed: int = 0
    calibration: tuple = CALIBRATION

    def __post_init__(self):
        for name in ("period", "step", "history", "max_horizon"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name}: must be a positive number of seconds, got {value!r}")
        if abs(self.period / self.step - round(self.period / self.step)) > 1e-9:
            raise ValueError(f"period: {self.period!r} s is not a multiple of step "
                             f"{self.step!r} s")
        if self.order < 1 or self.min_points < self.order + 2 or self.n_paths < 10:
            raise ValueError(f"order {self.order!r}, min_points {self.min_points!r}, "
                             f"n_paths {self.n_paths!r}: need order >= 1, "
                             "min_points >= order + 2, n_paths >= 10")
        if not self.horizons or max(self.horizons) > self.max_horizon or min(
                self.horizons) < self.step:
            raise ValueError(f"horizons: {self.horizons!r} must lie in [step, max_horizon]")
        for entry in self.calibration:
            if not (len(entry) == 3 and all(isinstance(x, (int, float)) and math.isfinite(x)
                                            for x in entry) and entry[2] > 0):
                raise ValueError(f"calibration: entry {entry!r} must be (horizon s, a, b) "
                                 "with finite numbers and b > 0")

    def recalibrate(self, horizon, p):
        """The calibrated probability of a Monte Carlo rise probability ``p`` at ``horizon``."""
        for h, a, b in self.calibration:
            if h == horizon:
                q = min(max(p, CALIBRATION_EPS), 1.0 - CALIBRATION_EPS)
                z = a + b * math.log(q / (1.0 - q))
                return 1.0 / (1.0 + math.exp(-z)) if z > -700 else 0.0
        return p


@dataclasses.dataclass(frozen=True)
class ClassForecast:
    """The forecast of one class; fields as in ``cw_msgs/VehicleForecast``."""

    vehicle_class: str
    level: int
    rise_probability: tuple      # per horizon; NaN: no forecast
    lift_time: float             # s from T, median; NaN at NONE or without forecast
    lift_time_lower: float       # 10 % quantile
    lift_time_upper: float       # 90 % quantile
    lift_probability: float      # fraction of paths lifted within max_horizon


@dataclasses.dataclass(frozen=True)
class Forecast:
    """The forecast of a site at ``time``; fields as in ``cw_msgs/WarningForecast``."""

    time: float
    policy: str
    horizons: tuple
    model: str
    classes: tuple


@dataclasses.dataclass
class _Series:
    bins: dict = dataclasses.field(default_factory=dict)   # grid index -> ln u0


class ARModel:
    """ARIMA(p, d, 0) of a grid series fitted by least squares (see the module docstring).

    The forecaster uses ``d = 1`` without a constant: ARIMA(p, 1, 0).  ``drift`` (a constant
    in the regression of the differences) and ``differences=2`` are the variants that
    ``scripts/forecast_pit.py`` measured against it (neither was better calibrated).
    """

    def __init__(self, coefficients, covariance, sigma, last, rows, dof=None, drift=False,
                 slope=None):
        self.coefficients, self.covariance = coefficients, covariance
        self.sigma, self.last, self.rows = sigma, last, rows
        # residual degrees of freedom of the fit: the scale of sigma's posterior
        self.dof = max(rows - coefficients.size, 1) if dof is None else dof
        self.drift = drift
        self.slope = slope       # d = 2: the last first difference; None for d = 1

    @classmethod
    def fit(cls, y, order, min_points, drift=False, differences=1):
        """Fit to the grid values ``y`` (NaN: gap); None when too few complete rows."""
        if differences not in (1, 2):
            raise ValueError(f"differences: 1 or 2, got {differences!r}")
        y = np.asarray(y, dtype=float)
        d = np.diff(y, differences)
        n = d.size - order
        if n < min_points or not math.isfinite(y[-1]):
            return None
        target = d[order:]
        lags = np.column_stack([d[order - i:d.size - i] for i in range(1, order + 1)])
        ok = np.isfinite(target) & np.all(np.isfinite(lags), axis=1)
        if ok.sum() < min_points:
            return None
        X, z = lags[ok], target[ok]
        if drift:
            X = np.column_stack([X, np.ones(X.shape[0])])
        xtx = X.T @ X
        try:
            inverse = np.linalg.inv(xtx)
        except np.linalg.LinAlgError:
            return None
        a = inverse @ (X.T @ z)
        resid = z - X @ a
        dof = max(int(ok.sum()) - X.shape[1], 1)
        sigma = math.sqrt(float(resid @ resid) / dof)
        recent = d[-order:][::-1]        # dy_{t}, dy_{t-1}, ...
        if not np.all(np.isfinite(recent)):
            recent = np.where(np.isfinite(recent), recent, 0.0)
        if drift:
            recent = np.append(recent, 1.0)     # the constant's regressor, kept last
        slope = None
        if differences == 2:
            slope = float(y[-1] - y[-2]) if math.isfinite(y[-1] - y[-2]) else 0.0
        return cls(a, sigma ** 2 * inverse, sigma, (float(y[-1]), recent), int(ok.sum()), dof,
                   drift, slope)

    def simulate(self, steps, normals, coefficient_normals, low=-math.inf, high=math.inf,
                 sigma_uniforms=None):
        """Paths of ``ln u0`` for ``steps`` grid steps: array (paths, steps).

        ``normals`` (paths, steps) are the shared innovations, ``coefficient_normals``
        (paths, >= number of coefficients) the draws of the coefficients,
        ``sigma_uniforms`` (paths,) in (0, 1) the draws of the innovation scale.  The
        parameters are drawn from their posterior under the flat prior
        ``p(a, s^2) ~ 1 / s^2`` (Gelman et al., *Bayesian data analysis*, 3rd ed., section
        14.2): ``s^2 = dof s_hat^2 / chi2_dof`` (the chi-square quantile of the uniform), then
        ``a ~ N(a_hat, s^2 (X'X)^-1)``; the one-step predictive is then Student's t with
        ``dof`` degrees of freedom.  Without ``sigma_uniforms`` the scale is the fitted one.
        """
        paths = normals.shape[0]
        k = self.coefficients.size
        try:
            chol = np.linalg.cholesky(self.covariance)
        except np.linalg.LinAlgError:
            chol = np.zeros_like(self.covariance)
        if sigma_uniforms is None:
            scale = np.ones(paths)
        else:
            scale = np.sqrt(self.dof / stats.chi2.ppf(sigma_uniforms, self.dof))
        # covariance is s_hat^2 (X'X)^-1: the ratio s / s_hat scales the draw
        a = self.coefficients[None, :] + scale[:, None] * (coefficient_normals[:, :k] @ chol.T)
        sigma = self.sigma * scale
        level, recent = self.last
        lags = np.tile(np.asarray(recent, dtype=float), (paths, 1))
        p = k - 1 if self.drift else k       # the lagged differences (the constant stays)
        y = np.full(paths, level)
        slope = np.full(paths, 0.0 if self.slope is None else self.slope)
        out = np.empty((paths, steps))
        for t in range(steps):               # the recursion is over time; vectorised over paths
            dy = np.einsum("ij,ij->i", a, lags) + sigma * normals[:, t]
            lags[:, 1:p] = lags[:, 0:p - 1].copy()
            lags[:, 0] = dy
            if self.slope is not None:       # d = 2: dy is the change of the slope
                slope = slope + dy
                dy = slope
            # a path with a near-unit root of the differences would run away: bounded
            y = np.clip(y + dy, low, high)
            out[:, t] = y
        return out


def raw_levels(u, reach):
    """Raw level of anemometer means ``u`` (any shape) for the reach winds of levels 0..3."""
    level = np.zeros(np.shape(u), dtype=np.int64)
    for target in (1, 2, 3):
        r = reach[target]
        if math.isfinite(r):
            level = np.where(np.asarray(u) >= r, np.maximum(level, target), level)
    return level


class WarningForecaster:
    """Forecasts of the levels of one site's classes (see the module docstring).

    Feed it :meth:`add_statistics` (every received snapshot, in order) and :meth:`set_level`
    (the published level of each class), then call :meth:`forecast` at ``T = k * period``
    after every input with a time up to ``T`` and none later; :class:`ForecastScheduler`
    does this bookkeeping for a live stream.
    """

    def __init__(self, site, surfaces, policy=None, settings=ForecastSettings()):
        self.site, self.surfaces, self.settings = site, dict(surfaces), settings
        policy = site.policy if policy is None else policy
        self.policy = make_policy(policy, site) if isinstance(policy, str) else policy
        self.road_condition = site.road_condition
        self._series = {a.id: _Series() for a in site.anemometers}
        self._latest = {}
        self._levels = {c.name: NONE for c in site.classes}
        self._known = set()
        self._below_since = {c.name: None for c in site.classes}
        self._level_at_below = {c.name: None for c in site.classes}

    def add_statistics(self, anemometer_id, snapshot):
        """One received snapshot (``stamp`` in s); unknown ids are ignored."""
        series = self._series.get(anemometer_id)
        if series is None:
            return
        self._latest[anemometer_id] = snapshot
        u = float(snapshot.mean_speed)
        if int(snapshot.quality) == QUALITY_STALE or not (math.isfinite(u) and u > 0):
            return   # no information: it claims no grid bin (a lost STALE message changes nothing)
        k = math.floor(float(snapshot.stamp) / self.settings.step)
        if k not in series.bins:
            series.bins[k] = self._grid_entry(anemometer_id, snapshot)
            horizon = k - int(self.settings.history / self.settings.step) - 2
            for old in [b for b in series.bins if b < horizon]:
                del series.bins[old]

    def _grid_entry(self, anemometer_id, snapshot):
        """``(ln u0, {class: ln of the lowest reach of levels >= 1, 2, 3})`` of a snapshot.

        The reach winds are the policy's at this snapshot (its direction, turbulence and gust
        factor), so the margin series carries their changes too; ``inf``: not reachable.
        """
        u = float(snapshot.mean_speed)
        if int(snapshot.quality) == QUALITY_STALE or not (math.isfinite(u) and u > 0):
            return (math.nan, {})
        a = next(x for x in self.site.anemometers if x.id == anemometer_id)
        reaches = {}
        for c in self.site.classes:
            inputs = Inputs(c.name, c.reference_speed, a, snapshot, self._angles(snapshot),
                            self.road_condition, self.surfaces.get(c.name))
            assessment = self.policy.assess(inputs)
            if assessment.fail_safe:
                continue
            r = [assessment.reach[level] for level in (1, 2, 3)]
            r = [x if math.isfinite(x) and x > 0 else math.inf for x in r]
            lowest = [min(r[j:]) for j in range(3)]
            reaches[c.name] = tuple(math.log(x) if math.isfinite(x) else math.inf
                                    for x in lowest)
        return (math.log(u), reaches)

    def set_level(self, vehicle_class, level):
        """The published level of a class (from ``cw_msgs/WindWarning``)."""
        if vehicle_class in self._levels:
            self._levels[vehicle_class] = int(level)
            self._known.add(vehicle_class)

    @property
    def ready(self):
        """Whether a level of every class is known."""
        return len(self._known) == len(self._levels)

    def _valid(self, now):
        out = []
        for a in self.site.anemometers:
            s = self._latest.get(a.id)
            if s is None or int(s.quality) == QUALITY_STALE:
                continue
            if abs(now - float(s.stamp)) > a.stale_after or not (
                    math.isfinite(s.mean_speed) and s.mean_speed >= 0):
                continue
            out.append((a, s))
        return out

    def _angles(self, snapshot):
        direction = float(snapshot.mean_direction)
        if not math.isfinite(direction):
            return ()
        folded = [float(fold_angle(float(wind_angle(direction, self.site.bearing))))]
        if self.site.two_way:
            other = float(fold_angle(-folded[0]))
            if other != folded[0]:
                folded.append(other)
        return tuple(folded)

    def forecast(self, now):
        """The :class:`Forecast` at ``now`` (a multiple of ``period``)."""
        st = self.settings
        k_now = math.floor(now / st.step)
        steps = int(round(st.max_horizon / st.step))
        k_forecast = int(round(now / st.period))
        normals, coefficient_normals = self._draws(now)
        valid = self._valid(now)
        counts = {"fits": 0, "short": 0}
        classes = tuple(self._class_forecast(c, valid, now, k_now, steps, normals,
                                             coefficient_normals, counts)
                        for c in self.site.classes)
        model = (f"ARIMA({st.order},1,0) of the margin ln u0 - ln u_reach on {st.step:g} s, "
                 f"{st.history:g} s history, {st.n_paths} paths, seed {st.seed}/{k_forecast}; "
                 f"{counts['fits']} fits, {counts['short']} histories too short"
                 + ("; rise probabilities recalibrated (logistic, per horizon)"
                    if st.calibration else ""))
        return Forecast(float(now), self.policy.name, tuple(st.horizons), model, classes)

    def _draws(self, now):
        """The seeded random draws of the forecast at ``now``."""
        st = self.settings
        steps = int(round(st.max_horizon / st.step))
        k_forecast = int(round(now / st.period))
        rng = np.random.default_rng([st.seed, max(k_forecast, 0)])
        normals = rng.standard_normal((st.n_paths, steps))
        coefficient_normals = rng.standard_normal((st.n_paths, st.order + 1))
        # (0, 1): the chi-square quantile of exactly 0 would be 0
        sigma_uniforms = rng.uniform(1e-12, 1.0, st.n_paths)
        return normals, (coefficient_normals, sigma_uniforms)

    def margin_paths(self, anemometer_id, vehicle_class, target, now):
        """The forecast's paths of ``ln u0 - ln reach(>= target)`` at one anemometer.

        Array (paths, steps) on the grid after ``now``, drawn exactly as :meth:`forecast`
        draws them at ``now`` (same seed, same fit); None without a model.  For diagnostics:
        the PIT of the predicted margin (:func:`cw_ros.batch.forecast.pit`).
        """
        st = self.settings
        a = next(x for x in self.site.anemometers if x.id == anemometer_id)
        c = next(x for x in self.site.classes if x.name == vehicle_class)
        normals, coefficient_normals = self._draws(now)
        return self._margin_paths(a, c, target, math.floor(now / st.step), normals.shape[1],
                                  normals, coefficient_normals, {"fits": 0, "short": 0})

    def grid_margin(self, anemometer_id, vehicle_class, target, k):
        """``ln u0 - ln reach(>= target)`` of grid bin ``k`` as the model sees it (NaN: none)."""
        return _margin(self._series[anemometer_id].bins.get(k), vehicle_class, target)

    def _margin_paths(self, a, c, target, k_now, steps, normals, coefficient_normals, counts):
        """Paths of ``ln u0 - ln reach(>= target)`` at anemometer ``a`` (None: no model)."""
        st = self.settings
        n = int(self.settings.history / st.step)
        bins = self._series[a.id].bins
        y = np.array([_margin(bins.get(k), c.name, target) for k in range(k_now - n,
                                                                           k_now + 1)])
        if not math.isfinite(y[-1]):
            return None          # the level cannot be reached at this anemometer now
        model = ARModel.fit(y, st.order, st.min_points)
        if model is None:
            counts["short"] += 1
            return None
        counts["fits"] += 1
        return model.simulate(steps, normals, coefficient_normals[0], MARGIN_MIN, MARGIN_MAX,
                              coefficient_normals[1])

    def _class_forecast(self, c, valid, now, k_now, steps, normals, coefficient_normals,
                        counts):
        st = self.settings
        level = self._levels[c.name]
        nan3 = (math.nan,) * len(st.horizons)
        raw_now = None
        for a, s in valid:
            inputs = Inputs(c.name, c.reference_speed, a, s, self._angles(s),
                            self.road_condition, self.surfaces.get(c.name))
            assessment = self.policy.assess(inputs)
            if not assessment.fail_safe:
                raw_now = assessment.level if raw_now is None else max(raw_now,
                                                                       assessment.level)
        # how long the raw level has been below the published one (to one period)
        if raw_now is None or raw_now >= level or self._level_at_below[c.name] != level:
            self._below_since[c.name] = None
        if raw_now is not None and raw_now < level and self._below_since[c.name] is None:
            self._below_since[c.name] = now
        self._level_at_below[c.name] = level
        if raw_now is None:
            return ClassForecast(c.name, level, nan3, math.nan, math.nan, math.nan, math.nan)
        # rise: some anemometer's margin to the lowest reach above the level crosses zero
        if level >= CLOSED:
            rise = (0.0,) * len(st.horizons)
        else:
            above, modelled = None, 0
            for a, _ in valid:
                z = self._margin_paths(a, c, level + 1, k_now, steps, normals,
                                       coefficient_normals, counts)
                if z is None:
                    modelled += self._reachable(a, c, level + 1, k_now) is False
                    continue
                modelled += 1
                hit = z >= 0.0
                above = hit if above is None else above | hit
            if above is None:
                rise = nan3 if modelled == 0 else (0.0,) * len(st.horizons)
            else:
                above = np.maximum.accumulate(above, axis=1)
                rise = tuple(st.recalibrate(h, float(above[:, int(round(h / st.step)) - 1]
                                                    .mean())) for h in st.horizons)
        if level == NONE:
            return ClassForecast(c.name, level, rise, math.nan, math.nan, math.nan, math.nan)
        # lifting: every anemometer's margin to the reach of the level itself below zero
        below = None
        for a, _ in valid:
            z = self._margin_paths(a, c, level, k_now, steps, normals, coefficient_normals,
                                   counts)
            if z is None:
                if self._reachable(a, c, level, k_now) is False:
                    continue     # this anemometer cannot hold the level up
                return ClassForecast(c.name, level, rise, math.nan, math.nan, math.nan,
                                     math.nan)
            b = z < 0.0
            below = b if below is None else below & b
        if below is None:
            below = np.ones((st.n_paths, steps), dtype=bool)
        since = self._below_since[c.name]
        elapsed = 0.0 if since is None else now - since
        run = np.full(below.shape[0], elapsed)
        lift = np.full(below.shape[0], math.inf)
        for t in range(below.shape[1]):
            run = np.where(below[:, t], run + st.step, 0.0)
            lift = np.where(np.isinf(lift) & (run >= self.site.hold_time), (t + 1) * st.step,
                            lift)
        q = np.quantile(lift, (0.1, 0.5, 0.9), method="inverted_cdf")
        return ClassForecast(c.name, level, rise, float(q[1]), float(q[0]), float(q[2]),
                             float(np.isfinite(lift).mean()))

    def _reachable(self, a, c, target, k_now):
        """False when the reach of ``target`` is known to be infinite now, else None.

        Infinite: a scheme's class that never reaches the level; None: unknown.
        """
        entry = self._series[a.id].bins.get(k_now)
        if entry is None or c.name not in entry[1]:
            return None
        return False if entry[1][c.name][target - 1] == math.inf else None


def _margin(entry, vehicle_class, target):
    """``ln u0 - ln min(reach of levels >= target)`` of one grid bin (NaN: unknown)."""
    if entry is None:
        return math.nan
    log_u, reaches = entry
    r = reaches.get(vehicle_class)
    if r is None or not math.isfinite(log_u):
        return math.nan
    log_r = r[target - 1]
    return log_u - log_r if math.isfinite(log_r) else math.nan


class ForecastScheduler:
    """Orders a live stream of statistics and warnings into forecasts at ``k * period``.

    Statistics and warnings are buffered.  The forecast at ``T`` is made once every input up
    to ``T`` is known to have arrived: a warning stamped after ``T`` (``wind_warning``
    publishes a heartbeat every second; one publisher, reliable, in order) and statistics
    stamped after ``T`` from every anemometer heard so far (each anemometer's statistics come
    in order; ``wind_stats`` keeps publishing STALE statistics for a silent sensor every
    period, so a dead sensor does not stop the forecasts; a stopped ``wind_stats`` does, and
    then there is nothing to forecast from).  No wall-clock or sim-time grace is used: at a
    fast replay the statistics can lag the heartbeats by many seconds of sim time.  Two topics
    are not delivered in order with each other (an executor may take a waiting warning before a
    waiting statistics message), hence both conditions.  Then the inputs up to ``T`` are
    applied in stamp order and the forecast is made.  The offline path
    (:func:`cw_ros.batch.forecast.forecasts_from_analysis`) applies the same inputs in the
    same order, so both give the same forecasts.
    """

    def __init__(self, forecaster):
        self.forecaster = forecaster
        self._pending = []       # (stamp, order, kind, payload)
        self._order = 0
        self._next = None
        self._warned = -math.inf     # newest warning stamp
        self._newest = {}            # anemometer -> newest statistics stamp

    def on_statistics(self, anemometer_id, snapshot):
        """One received snapshot; returns the forecasts now due."""
        stamp = float(snapshot.stamp)
        self._push(stamp, "s", (anemometer_id, snapshot))
        if math.isfinite(stamp):
            self._newest[anemometer_id] = max(stamp, self._newest.get(anemometer_id, stamp))
        return self._advance_live()

    def on_warning(self, stamp, levels):
        """One received warning (``levels``: class -> level); returns the forecasts due."""
        stamp = float(stamp)
        self._push(stamp, "w", dict(levels))
        self._warned = max(self._warned, stamp)
        return self._advance_live()

    def _complete(self, t):
        return self._warned > t and all(v > t for v in self._newest.values())

    def _advance_live(self):
        out = []
        while True:
            self._start()
            if self._next is None or not self._complete(self._next):
                return out
            out += self._forecast_next()

    def push_warning(self, stamp, levels):
        """Buffer a warning without advancing (the offline path, which knows the end)."""
        self._push(float(stamp), "w", dict(levels))

    def advance(self, t):
        """Make every forecast due at a time before ``t`` (inputs up to it have arrived)."""
        out = []
        self._start()
        while self._next is not None and t > self._next:
            out += self._forecast_next()
        return out

    def _start(self):
        if self._next is None and self._pending:
            period = self.forecaster.settings.period
            self._next = math.ceil(min(p[0] for p in self._pending) / period) * period

    def _forecast_next(self):
        t = self._next
        self._apply_until(t)
        self._next += self.forecaster.settings.period
        if self.forecaster.ready and self.forecaster._latest:
            return [self.forecaster.forecast(t)]
        return []

    def _push(self, stamp, kind, payload):
        self._pending.append((stamp, self._order, kind, payload))
        self._order += 1

    def _apply_until(self, t):
        self._pending.sort(key=lambda p: (p[0], p[1]))
        keep = []
        for stamp, order, kind, payload in self._pending:
            if stamp > t:
                keep.append((stamp, order, kind, payload))
            elif kind == "s":
                self.forecaster.add_statistics(*payload)
            else:
                for name, level in payload.items():
                    self.forecaster.set_level(name, level)
        self._pending = keep


def forecast_fields(site_id, forecast):
    """``cw_msgs/WarningForecast`` fields of a :class:`Forecast`."""
    header = {"stamp": _stamp(forecast.time), "frame_id": str(site_id)}
    return {"header": header, "site_id": str(site_id), "policy": str(forecast.policy),
            "model": str(forecast.model),
            "horizons": [float(h) for h in forecast.horizons],
            "vehicles": [{"vehicle_class": c.vehicle_class, "level": int(c.level),
                          "rise_probability": [float(p) for p in c.rise_probability],
                          "lift_time": float(c.lift_time),
                          "lift_time_lower": float(c.lift_time_lower),
                          "lift_time_upper": float(c.lift_time_upper),
                          "lift_probability": float(c.lift_probability)}
                         for c in forecast.classes]}


def _stamp(seconds):
    from cw_ros.messages import stamp_fields
    return stamp_fields(seconds)
