"""Short-term forecasts of warning levels: the probability of a rise, the time until lifting.

For every vehicle class of a site, at forecast times ``T = k * period`` (s of the statistics'
time axis): the probability that the class's published level rises above its level at ``T``
within the next 10, 30 and 60 minutes, and the time until the level can be lifted (the raw
level below the current one for ``hold_time`` without interruption, the engine's hysteresis)
with its spread.

Model (fitted online, per anemometer, to the anemometer's own history; nothing fitted
offline):

- What decides a level is the anemometer's 10-min mean ``u0`` (eq. 2.5, as ``wind_stats``
  publishes it) against the policy's *reach* winds (``Assessment.reach``: the mean at which
  the class reaches each level, from the latest statistics -- the risk policy's surfaces at the
  current wind angle and turbulence, a gust scheme's threshold over the current gust factor).
  The quantity that matters is the *margin* ``z = ln u0 - ln u_reach`` to the lowest reach of
  the levels above the current one (for a rise) or of the current level and above (for
  lifting), on a grid of ``step`` seconds (the first valid statistics of each bin; STALE
  statistics and means that are not positive fill no bin).
- Both parts of the margin move, and in a passing storm the reach moves most: the wind veers
  through tens of degrees in an hour (the Holland storm of section 6.1.3 turns the direction
  by about 110 degrees as it passes), and the reach at the new wind angle differs by a factor
  of up to four (measured on the training storms, docs/engineer.md, Forecast).  A model of the
  margin as one series cannot follow that: the reach is a fixed, strongly nonlinear function
  of the angle (the surfaces), not a random walk.  So the shipped ``structural`` model
  (``ForecastSettings.model``) forecasts what the weather does and lets the policy say what
  that means:

  * ``ln u0`` and the (unwrapped) mean direction each follow a damped local linear trend,
    ETS(A,Ad,N) (:class:`DampedTrend`: a local level and slope, the slope damped per step;
    the smoothing parameters' posterior on a grid, the innovation scale's posterior, fitted
    to the last ``history`` seconds at each forecast time).  The log scale makes the speed's
    innovations multiplicative (the spread of ``u0`` grows with ``u0``, as turbulence does,
    eq. 2.6).
  * The reach on each Monte Carlo path is the policy's reach at that path's direction, with
    the turbulence intensity, gust factor and gust rate held at their present values
    (evaluated every ``DIRECTION_STEP`` of direction and interpolated linearly in ln u_reach);
    the path's margin is its ``ln u0`` minus that.
  * The speed and the direction are independent of each other (estimate: in the storm model
    the direction follows the storm's geometry, the speed its pressure field); the
    anemometers' innovations of each are equicorrelated with the correlation estimated from
    the fits' one-step errors (:func:`innovation_correlation`; ``synth-storm`` draws each
    anemometer's turbulence independently, and the correlation of ARIMA residuals of the
    10-min means measured on the training storms is -0.06 to 0.31; the first model assumed 1).

  ``model="passage"`` replaces the two damped trends by a storm passage fitted to both
  (:mod:`cw_ros.wind.passage`: the section 6.1.3 vortex on a straight track, whose direction
  turns as ``atan((t - t_c) / tau)`` and whose speed is a power of the distance to the
  centre): a damped trend has no curvature, and through a storm's closest approach it
  carries the rising speed on and under-forecasts the veer (measured on the training storms,
  docs/engineer.md, Forecast); the passage has the curvature but is valid only for a vortex
  passing on a straight track.  ``window_exit=True`` (off by default) adds to the damped
  trends the rolling mean's window (:class:`DampedTrend`).

  ``model="bootstrap"`` replaces the two damped trends by the anemometers' own changes of
  ``ln u0`` and of the direction over the last ``history``, resampled in blocks of about an
  hour, one block sequence per path for every anemometer
  (:mod:`cw_ros.warning.history_bootstrap`): no parameter is fitted, the spread at each
  horizon is the history's, and the joint behaviour of the anemometers and of speed and
  direction is the history's; it cannot produce a larger change than the history had.
  ``model="trend_bootstrap"`` keeps the structural model's damped trends for the mean path
  (each path's smoothing parameters drawn from their posterior, no innovations) and takes the
  spread about it from the history's changes less their mean, bootstrapped in the same way.

  ``model="pool"`` runs the structural model and the bootstrap side by side and publishes
  their rise probabilities weighted by each one's Brier score at the site so far
  (:mod:`cw_ros.warning.forecast_pool`).

  ``model="damped_trend"`` is one damped trend of the margin itself, ``model="arima"`` the
  first model, ARIMA(p, 1, 0) of the margin (``dz_t = sum_i a_i dz_{t-i} + e_t``, least
  squares, coefficients and scale from their posterior under the flat prior ``p(a, s^2) ~ 1 /
  s^2``); both kept for comparison (``scripts/forecast_pit.py``).
- Uncertainty: each of ``n_paths`` Monte Carlo paths draws its own parameters from their
  posterior and its own innovations, so the spread holds both the weather's randomness and the
  uncertainty of a fit to a short history (the one-step predictive is Student's t); paths are
  seeded per forecast time (``seed``, ``k``): the same inputs give the same numbers, live and
  offline.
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
or no assessable reach gets NaN.  The structural model holds the turbulence intensity and
the gust factor at their present values over the horizon (their changes move a risk policy's
reach by a few per cent, the direction's by up to a factor of four) and interpolates the reach
between directions 5 degrees apart (a p95 error of 0.02-0.10 in ln u_reach, measured on one
snapshot of a training storm).  No numbers of the dissertation are tuned here: the model
grids, ``step``, ``history`` and ``n_paths`` are modelling choices (defaults below, each with
its reason), chosen before the backtests.
"""

import dataclasses
import math

import numpy as np
from scipy import stats

from cw_ros.messages import CLOSED, NONE
from cw_ros.warning.history_bootstrap import (MEAN_BLOCK, block_indices, bootstrap_deviations,
                                              bootstrap_paths)
from cw_ros.warning.policies import Inputs, fold_angle, make_policy
from cw_ros.wind.passage import StormPassage
from cw_ros.wind.statistics import QUALITY_STALE, wind_angle

#: Forecast horizons, s: 10, 30 and 60 minutes (issue 12).
HORIZONS = (600.0, 1800.0, 3600.0)
#: Recalibration of the rise probabilities, per horizon ``(h, a, b)``:
#: ``p' = 1 / (1 + exp(-(a + b logit p)))`` (logistic / Platt recalibration, Wilks,
#: *Statistical methods in the atmospheric sciences*, 3rd ed., section 8.4), applied to the
#: Monte Carlo probabilities only (a class that cannot rise keeps 0); empty: none.
#: Off, because it did not carry over (measured on the first model, ``model="arima"`` with
#: shared innovations; the structural model is not recalibrated).
#: ``scripts/calibrate_forecast.py`` fitted
#: ((600, -1.1148, 0.6895), (1800, -0.535, 0.4), (3600, 1.9557, 0.9491)) on six 2-h training
#: storms (synth-storm seeds 11-16); on the held-out shipped storm and test storms (seeds 1-3)
#: it made the Brier score worse at 10 min (0.0657 -> 0.0713) and 60 min (0.0731 -> 0.1059),
#: hardly better at 30 min (0.1702 -> 0.1666), and left 30 min outside the calibration band
#: either way: the raw model's reliability is not a monotone function of p that one storm set
#: shares with another (bins of p 0.14 say 0.37 on the held-out storms, 0.19 on the training
#: ones).  Kept as a setting so that a site can apply one fitted to its own record
#: (``crosswind bags backtest --fit-calibration``, the node's ``calibration_file``:
#: ``cw_ros.batch.recalibration``).
CALIBRATION = ()
#: logit p of p clipped to [1e-3, 1 - 1e-3]: 500 paths resolve 1/500, so a Monte Carlo 0 or 1
#: means "fewer than one path in 500" (scripts/calibrate_forecast.py uses the same clip)
CALIBRATION_EPS = 1e-3
#: Bounds of a simulated margin ln(u0 / u_reach): a sampled coefficient pair near a unit root
#: must not run away; a factor of 100 either way is far beyond any level change.
MARGIN_MIN, MARGIN_MAX = -math.log(100.0), math.log(100.0)
#: The time-series models of the margin (ForecastSettings.model).
MODELS = ("structural", "passage", "bootstrap", "trend_bootstrap", "damped_trend", "arima",
          "pool")
#: Spacing of the directions at which the structural model evaluates the policy's reach
#: (linear interpolation of ln u_reach between them): 5 degrees, a third of the shipped
#: surfaces' 15-degree wind-angle step (between which they interpolate themselves).
DIRECTION_STEP = math.radians(5.0)
#: ln of the reach of a level that cannot be reached (inf), for interpolation: 1000 m/s.
LOG_REACH_UNREACHABLE = math.log(1000.0)


@dataclasses.dataclass(frozen=True)
class ForecastSettings:
    """Settings of the forecaster; defaults with their reasons.

    ``period``: a forecast every 60 s (signs and operators need minutes, not seconds).
    ``step``: 60 s grid of the 10-min mean (ten grid points per averaging window: the mean's
    own correlation is resolved).  ``model``: one of ``MODELS`` (module docstring; the
    default ``structural``: damped trends, :class:`DampedTrend`, of ``ln u0`` and of the
    direction; ``arima``, :class:`ARModel`, ARIMA(``order``, 1, 0), is the first model, kept
    for comparison).  ``order``: AR order 2 of the differences of the ``arima`` model
    (momentum and its damping; estimate).  ``history``: 3 h sliding fit window (three times
    the longest horizon).  ``min_points``: 30 rows (15 per coefficient of the ``arima``
    model; 10 per smoothing parameter of the damped trend) before any forecast.
    ``n_paths``: 500 paths (Monte Carlo standard error of a probability <= 0.022).
    ``max_horizon``: 3 h of simulated future for the lifting time.  ``correlation``: the
    correlation of the anemometers' innovations; NaN (default): estimated from the fits'
    one-step errors at every forecast (:func:`innovation_correlation`); 1 is the first
    model's shared innovations.  ``window_exit``: the damped trends model the rolling mean's
    window (:class:`DampedTrend`, ``m`` = the statistics' ``window`` over ``step``, 10 with
    the defaults); off by default: on the training storms it removed the one-step errors'
    lag-10 correlation but did not change the scores (docs/engineer.md, Forecast).
    """

    period: float = 60.0
    step: float = 60.0
    model: str = "structural"
    order: int = 2
    history: float = 10800.0
    min_points: int = 30
    n_paths: int = 500
    max_horizon: float = 10800.0
    horizons: tuple = HORIZONS
    seed: int = 0
    calibration: tuple = CALIBRATION
    correlation: float = math.nan
    window_exit: bool = False

    def __post_init__(self):
        for name in ("period", "step", "history", "max_horizon"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name}: must be a positive number of seconds, got {value!r}")
        if abs(self.period / self.step - round(self.period / self.step)) > 1e-9:
            raise ValueError(f"period: {self.period!r} s is not a multiple of step "
                             f"{self.step!r} s")
        if not (math.isnan(self.correlation) or 0.0 <= self.correlation <= 1.0):
            raise ValueError(f"correlation: NaN (estimated) or in [0, 1], got "
                             f"{self.correlation!r}")
        if self.model not in MODELS:
            raise ValueError(f"model: one of {', '.join(MODELS)}, got {self.model!r}")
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
        model = cls(a, sigma ** 2 * inverse, sigma, (float(y[-1]), recent), int(ok.sum()), dof,
                    drift, slope)
        # the one-step errors on the grid of y (NaN: no row): the innovations' correlation
        model.residuals = np.full(y.size, np.nan)
        model.residuals[np.flatnonzero(ok) + order + differences] = resid
        return model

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


#: The grid of the damped trend's smoothing parameters over which the likelihood is evaluated
#: (:class:`DampedTrend`): ``alpha`` 0.05-1 in steps of 0.05, ``beta = alpha * f`` with ``f``
#: from 0.01 to 0.9 (so ``0 < beta < alpha``), ``phi`` 0.80-0.98 -- the admissible region of
#: Hyndman, Koehler, Ord & Snyder (2008), *Forecasting with exponential smoothing: the state
#: space approach*, sections 2.5 and 10.1 (``0.8 <= phi <= 0.98``, as R's ``forecast::ets``
#: bounds it); 600 points, chosen before any backtest (not tuned to one).
DAMPED_ALPHAS = tuple(round(0.05 * i, 2) for i in range(1, 21))
DAMPED_BETA_FRACTIONS = (0.01, 0.03, 0.1, 0.3, 0.6, 0.9)
DAMPED_PHIS = (0.80, 0.85, 0.90, 0.95, 0.98)
#: Observations of the heuristic start: a straight line through the first ten (Hyndman et al.
#: 2008, section 2.6.1).
DAMPED_START = 10


#: The window-exit shares ``gamma`` of the windowed damped trend (:class:`DampedTrend`, the
#: part of each one-step error that is the turbulence of the newest period and leaves the
#: rolling mean with it), with ``alpha + gamma <= 1`` (an error's lasting and passing parts
#: do not exceed it): 0 (the plain ETS: every error is a change of the weather) to 0.8,
#: chosen before any backtest with this term.
DAMPED_EXITS = (0.0, 0.2, 0.4, 0.6, 0.8)


def _damped_grid(window_steps=1):
    """``(alpha, beta, phi, gamma)`` of the grid; ``gamma = 0`` only without a window."""
    exits = np.array(DAMPED_EXITS if window_steps > 1 else (0.0,))
    alpha, fraction, phi, gamma = np.meshgrid(
        np.array(DAMPED_ALPHAS), np.array(DAMPED_BETA_FRACTIONS), np.array(DAMPED_PHIS), exits,
        indexing="ij")
    alpha, fraction, phi, gamma = (x.ravel() for x in (alpha, fraction, phi, gamma))
    keep = alpha + gamma <= 1.0 + 1e-9
    return alpha[keep], (alpha * fraction)[keep], phi[keep], gamma[keep]


class DampedTrend:
    """Damped local linear trend (additive Holt-Gardner-McKenzie) of a grid series, ETS(A,Ad,N).

    Innovations state-space form (Gardner & McKenzie 1985, Management Science 31:1237-1246;
    Hyndman et al. 2008, table 2.3), on the grid of ``step`` seconds::

        y_t = l_{t-1} + phi b_{t-1} + e_t,        e_t ~ N(0, s^2) independent
        l_t = l_{t-1} + phi b_{t-1} + alpha e_t
        b_t = phi b_{t-1} + beta e_t

    ``l`` is the local level of the series (here the margin ``ln u0 - ln u_reach``), ``b`` its
    local slope: the storm's rise or fall goes on, and is damped by ``phi`` per step (the
    forecast change tends to ``phi b / (1 - phi)``, a finite total, so a rise does not go on
    for ever as a fixed drift would).  A missing grid value (NaN) propagates the state without
    an error.  The start (``l_0``, ``b_0``) is the least-squares line through the first
    ``DAMPED_START`` values (Hyndman et al. 2008, section 2.6.1), not fitted.

    Fit: the Gaussian likelihood, with ``s^2`` integrated out under ``p(s^2) ~ 1 / s^2``, is
    ``SSE(theta)^(-n/2)`` (``n`` one-step errors); it is evaluated on the grid of
    ``DAMPED_ALPHAS x DAMPED_BETA_FRACTIONS x DAMPED_PHIS`` (600 points, vectorised), and the
    normalised values are the posterior of ``theta = (alpha, beta, phi)`` under a flat prior
    on that grid.  Each Monte Carlo path draws its ``theta`` from that posterior, then
    ``s^2 = SSE(theta) / chi2_dof`` (``dof = n - 3``; the one-step predictive given ``theta``
    is Student's t, Gelman et al., *Bayesian data analysis*, 3rd ed., section 14.2), then its
    innovations: the spread holds the weather's randomness, the uncertainty of the smoothing
    parameters and that of the scale.

    **Window exit** (``window_steps = m > 1``: the series is a rolling mean over ``m`` grid
    steps, the 10-min mean on the 60-s grid, ``m = 10``).  What enters the window with the
    newest period leaves it ``m`` steps later: a gust in the newest minute raises the 10-min
    mean for ten minutes, then the mean drops back.  The plain ETS takes every one-step error
    as a change of the weather, partly lasting (``alpha``); measured on the training storms,
    its one-step errors of ``ln u0`` and of the direction have autocorrelation -0.22 and -0.20
    at lag ten, -0.06 to +0.07 at lags one to nine (the direction -0.12 at lag two)
    (scripts/forecast_residuals.py; with the window exit -0.01 and -0.02 at lag ten, the
    scores unchanged: docs/engineer.md, Forecast).  So the
    windowed model splits each error: a share ``gamma`` is the newest period's own turbulence,
    held in the mean for the ``m - 1`` steps after its own and then gone, the rest the
    weather's change as above::

        y_t = l_{t-1} + phi b_{t-1} + gamma (e_{t-1} + ... + e_{t-m+1}) + e_t

    with ``l`` and ``b`` updated as above (an additive decomposition: local level and trend of
    the weather plus what of the last ``m - 1`` periods' turbulence is still in the window).
    ``gamma`` has a grid (``DAMPED_EXITS``, ``alpha + gamma <= 1``) and a posterior like the
    others; ``gamma = 0`` is the plain model, and ``alpha = 0, gamma = 1`` a constant mean
    under white turbulence.  ``dof = n - 4``.

    Assumptions: one-step errors independent and normal with a constant scale over the fit
    window; the window's turbulence enters and leaves with equal weight (a rolling mean with
    equal weights, eq. 2.5); the log of a mean taken as the mean of the logs of its periods
    (first order in the turbulence intensity).
    """

    name = "damped trend ETS(A,Ad,N)"

    def __init__(self, alpha, beta, phi, level, slope, sse, errors, residuals, gamma=None,
                 recent=None):
        self.alpha, self.beta, self.phi = alpha, beta, phi
        self.gamma = np.zeros_like(alpha) if gamma is None else gamma
        # (m - 1, grid): the last m - 1 one-step errors per theta, newest last (0: a gap)
        self.recent = np.zeros((0, alpha.size)) if recent is None else recent
        self.level, self.slope, self.sse = level, slope, sse
        self.errors = errors
        self.dof = max(errors - 3 - (self.recent.shape[0] > 0), 1)
        logp = -0.5 * errors * np.log(np.maximum(sse, 1e-300))
        w = np.exp(logp - logp.max())
        self.weights = w / w.sum()
        self.residuals = residuals        # one-step errors at the most probable theta (NaN: gap)

    @classmethod
    def fit(cls, y, min_points, window_steps=1):
        """Fit to the grid values ``y`` (NaN: gap); None when fewer than ``min_points`` errors.

        ``window_steps``: ``m``, the grid steps of the rolling mean that ``y`` is (1: none, the
        plain ETS; see the window exit above).
        """
        y = np.asarray(y, dtype=float)
        finite = np.flatnonzero(np.isfinite(y))
        if finite.size < max(min_points, DAMPED_START) + 1 or not math.isfinite(y[-1]):
            return None
        window_steps = max(int(window_steps), 1)
        alpha, beta, phi, gamma = _damped_grid(window_steps)
        first = finite[:DAMPED_START]
        slope0, level0 = np.polyfit(first - first[0], y[first], 1)
        level = np.full(alpha.size, level0)
        slope = np.full(alpha.size, slope0)
        sse = np.zeros(alpha.size)
        errors = np.full((y.size, alpha.size), np.nan)
        # the last m - 1 errors (ring buffer; a gap enters 0: nothing known entered)
        recent = np.zeros((window_steps - 1, alpha.size))
        held = np.zeros(alpha.size)            # their sum
        count = 0
        for t in range(first[0] + 1, y.size):    # over time; vectorised over theta
            forecast = level + phi * slope
            e = y[t] - (forecast + gamma * held) if math.isfinite(y[t]) else None
            if e is not None:
                sse += e * e
                errors[t] = e
                count += 1
                level = forecast + alpha * e
                slope = phi * slope + beta * e
            else:
                level = forecast
                slope = phi * slope
            if window_steps > 1:
                slot = t % (window_steps - 1)
                new = 0.0 if e is None else e
                held += new - recent[slot]
                recent[slot] = new
        if count < min_points:
            return None
        if window_steps > 1:      # oldest first, newest last
            order = [(y.size + i) % (window_steps - 1) for i in range(window_steps - 1)]
            recent = recent[order]
        model = cls(alpha, beta, phi, level, slope, sse, count, None, gamma, recent)
        model.residuals = errors[:, int(np.argmax(model.weights))]
        return model

    def simulate(self, steps, normals, uniforms, low=-math.inf, high=math.inf):
        """Paths of the series for ``steps`` grid steps: array (paths, steps).

        ``normals`` (paths, steps): the standard normal innovations; ``uniforms`` (paths, 2)
        in (0, 1): the draw of ``theta`` from its posterior (inverse CDF over the grid) and
        of the scale (the chi-square quantile).
        """
        paths = normals.shape[0]
        index = np.minimum(np.searchsorted(np.cumsum(self.weights), uniforms[:, 0]),
                           self.weights.size - 1)
        alpha, beta, phi = self.alpha[index], self.beta[index], self.phi[index]
        gamma = self.gamma[index]
        sigma = np.sqrt(self.sse[index] / stats.chi2.ppf(uniforms[:, 1], self.dof))
        level, slope = self.level[index].copy(), self.slope[index].copy()
        m1 = self.recent.shape[0]
        # the window's last m - 1 errors, oldest first: the fit's (history), then the path's
        window = np.concatenate([self.recent[:, index].T, np.zeros((paths, steps))], axis=1)
        held = window[:, :m1].sum(axis=1)
        out = np.empty((paths, steps))
        for t in range(steps):               # the recursion is over time; vectorised over paths
            e = sigma * normals[:, t]
            forecast = level + phi * slope
            # bounded: a path far beyond any level change carries no further information
            y = np.clip(forecast + gamma * held + e, low, high)
            level = np.clip(forecast + alpha * e, low, high)
            slope = phi * slope + beta * e
            if m1:
                window[:, m1 + t] = e
                held += e - window[:, t]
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
        if settings.model == "pool":
            raise ValueError("model pool: a pool of forecasters, built by "
                             "cw_ros.warning.forecast_pool.make_forecaster")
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
        """``(ln u0, {class: ln of the lowest reach of levels >= 1, 2, 3}, direction)``.

        The reach winds are the policy's at this snapshot (its direction, turbulence and gust
        factor), so the margin series carries their changes too; ``inf``: not reachable.
        """
        u = float(snapshot.mean_speed)
        if int(snapshot.quality) == QUALITY_STALE or not (math.isfinite(u) and u > 0):
            return (math.nan, {}, math.nan)
        a = next(x for x in self.site.anemometers if x.id == anemometer_id)
        reaches = {}
        for c in self.site.classes:
            r = self._log_reach(a, snapshot, c, 1)
            if r is not None:
                reaches[c.name] = r
        return (math.log(u), reaches, float(snapshot.mean_direction))

    def _log_reach(self, a, snapshot, c, target):
        """The ln of the lowest reach of the levels >= 1, >= 2, >= 3 (CLOSED) of a class.

        The levels below ``target`` are not computed (``inf``; the policy's reach is lazy);
        ``inf``: not reachable; None: the class is fail-safe.
        """
        inputs = Inputs(c.name, c.reference_speed, a, snapshot, self._angles(snapshot),
                        self.road_condition, self.surfaces.get(c.name))
        assessment = self.policy.assess(inputs)
        if assessment.fail_safe:
            return None
        r = [assessment.reach[level] for level in range(target, 4)]
        r = [x if math.isfinite(x) and x > 0 else math.inf for x in r]
        lowest = [min(r[j:]) for j in range(len(r))]
        return (math.inf,) * (target - 1) + tuple(math.log(x) if math.isfinite(x)
                                                  else math.inf for x in lowest)

    def set_level(self, vehicle_class, level):
        """The published level of a class (from ``cw_msgs/WindWarning``)."""
        if vehicle_class in self._levels:
            self._levels[vehicle_class] = int(level)
            self._known.add(vehicle_class)

    @property
    def ready(self):
        """Whether a level of every class is known."""
        return len(self._known) == len(self._levels)

    @property
    def has_statistics(self):
        """Whether any statistics arrived."""
        return bool(self._latest)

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
        k_forecast = int(round(now / st.period))
        draws = self._draws(now)
        valid = self._valid(now)
        counts = {"fits": 0, "short": 0, "rho": []}
        cache = {}
        classes = tuple(self._class_forecast(c, valid, now, k_now, draws, counts, cache)
                        for c in self.site.classes)
        self._last = (now, draws, cache)        # margin_paths at the same time reuses them
        if st.model == "arima":
            name = f"ARIMA({st.order},1,0) of the margin ln u0 - ln u_reach"
        elif st.model == "damped_trend":
            name = "damped trend ETS(A,Ad,N) of the margin ln u0 - ln u_reach"
        elif st.model == "passage":
            name = ("a storm passage fitted to ln u0 and the direction (section 6.1.3 "
                    "geometry), the policy's reach at each path's direction")
        elif st.model == "trend_bootstrap":
            name = ("damped trends ETS(A,Ad,N) of ln u0 and of the direction without "
                    f"innovations plus a stationary block bootstrap (mean block {MEAN_BLOCK:g} "
                    "s) of the history's detrended changes, the policy's reach at each path's "
                    "direction")
        elif st.model == "bootstrap":
            name = (f"stationary block bootstrap (mean block {MEAN_BLOCK:g} s) of the history's "
                    "changes of ln u0 and of the direction, the policy's reach at each path's "
                    "direction")
        else:
            name = ("damped trends ETS(A,Ad,N) of ln u0 and of the direction, the policy's "
                    "reach at each path's direction")
        if st.model in ("structural", "damped_trend") and st.window_exit:
            name += ", with the rolling mean's window exit"
        rho = (f"innovation correlation between anemometers {min(counts['rho']):.2f}-"
               f"{max(counts['rho']):.2f}" if counts["rho"] else "one anemometer per class")
        model = (f"{name} on {st.step:g} s, "
                 f"{st.history:g} s history, {st.n_paths} paths, seed {st.seed}/{k_forecast}; "
                 f"{counts['fits']} fits, {counts['short']} histories too short; {rho}"
                 + ("; rise probabilities recalibrated (logistic, per horizon)"
                    if st.calibration else ""))
        return Forecast(float(now), self.policy.name, tuple(st.horizons), model, classes)

    def _draws(self, now):
        """The seeded random draws of the forecast at ``now`` (:class:`_Draws`)."""
        st = self.settings
        steps = int(round(st.max_horizon / st.step))
        k_forecast = int(round(now / st.period))
        rng = np.random.default_rng([st.seed, max(k_forecast, 0)])
        common = rng.standard_normal((st.n_paths, steps))
        coefficient_normals = rng.standard_normal((st.n_paths, st.order + 1))
        # (0, 1): the chi-square quantile of exactly 0 would be 0
        uniforms = rng.uniform(1e-12, 1.0, (st.n_paths, 2))
        own = rng.standard_normal((len(self.site.anemometers), st.n_paths, steps))
        if st.model == "bootstrap":       # where each path's blocks start, and when
            return _Draws(common, own, coefficient_normals, uniforms, None, None, None,
                          block_uniforms=rng.random((st.n_paths, steps, 2)))
        if st.model not in ("structural", "passage", "trend_bootstrap"):
            return _Draws(common, own, coefficient_normals, uniforms, None, None, None)
        # the direction's innovations and parameter draws (structural model only)
        out = _Draws(common, own, coefficient_normals, uniforms,
                     rng.standard_normal((st.n_paths, steps)),
                     rng.standard_normal((len(self.site.anemometers), st.n_paths, steps)),
                     rng.uniform(1e-12, 1.0, (st.n_paths, 2)))
        if st.model == "passage":        # the passage's linear parameters (a, c, theta_0)
            out = dataclasses.replace(out, passage_normals=rng.standard_normal((st.n_paths,
                                                                                3)))
        if st.model == "trend_bootstrap":     # the blocks of the spread about the trend
            out = dataclasses.replace(out, block_uniforms=rng.random((st.n_paths, steps, 2)))
        return out

    def margin_paths(self, anemometer_id, vehicle_class, target, now, steps=None):
        """The forecast's paths of ``ln u0 - ln reach(>= target)`` at one anemometer.

        Array (paths, steps) on the grid after ``now`` (the first ``steps``; default: to
        ``max_horizon``), drawn exactly as :meth:`forecast`
        draws them at ``now`` (same seed, same fits, same innovation correlation between the
        valid anemometers); None without a model.  For diagnostics: the PIT of the predicted
        margin (:func:`cw_ros.batch.forecast.pit`).
        """
        st = self.settings
        c = next(x for x in self.site.classes if x.name == vehicle_class)
        k_now = math.floor(now / st.step)
        last = getattr(self, "_last", None)
        # the draws and the shared paths of the forecast just made at now (the same numbers
        # drawn again otherwise: both are functions of the inputs and the seed)
        draws, cache = (last[1], last[2]) if last and last[0] == now else (self._draws(now),
                                                                             {})
        _, paths = self._paths(self._valid(now), c, target, k_now, draws,
                               {"fits": 0, "short": 0, "rho": []}, cache, steps)
        z = paths.get(anemometer_id)
        return None if z is None else z[:, :steps]

    def _paths(self, valid, c, target, k_now, draws, counts, cache, steps=None):
        """``(fits, paths)`` of the margins to ``target`` at the valid anemometers.

        ``fits``: ``{anemometer id: model or None}``, ``paths``: ``{id: array (paths,
        steps)}`` for those with a model (the structural model: the first ``steps`` only,
        default all).  ``cache`` holds what one forecast time shares
        between classes and targets (the structural model's speed and direction paths and the
        reach at each direction).
        """
        if self.settings.model not in ("structural", "passage", "bootstrap", "trend_bootstrap"):
            fits = self._fits([a for a, _ in valid], c, target, k_now, counts)
            return fits, self._simulate(fits, draws, counts)
        if "paths" not in cache:
            cache["fits"], cache["paths"] = self._structural(valid, k_now, draws, counts)
        fits, paths = cache["fits"], {}
        snapshots = dict((a.id, s) for a, s in valid)
        anemometers = {a.id: a for a, _ in valid}
        for key, (log_u, direction) in cache["paths"].items():
            log_u = log_u[:, :steps]
            if direction is None:
                r = self._log_reach(anemometers[key], snapshots[key], c, target)
                value = math.inf if r is None else r[target - 1]
                log_reach = value if math.isfinite(value) else LOG_REACH_UNREACHABLE
            else:
                log_reach = self._reach_at(key, snapshots[key], c.name, target,
                                           direction[:, :steps], cache)
            paths[key] = np.clip(log_u - log_reach, MARGIN_MIN, MARGIN_MAX)
        return fits, paths

    def _structural(self, valid, k_now, draws, counts):
        """Fits and paths of ``ln u0`` and of the unwrapped direction at each anemometer."""
        st = self.settings
        n = int(st.history / st.step)
        fits, speed, direction, histories = {}, {}, {}, {}
        for a, _ in valid:
            bins = self._series[a.id].bins
            entries = [bins.get(k) for k in range(k_now - n, k_now + 1)]
            u = np.array([math.nan if e is None else e[0] for e in entries])
            d = np.array([math.nan if e is None else e[2] for e in entries])
            ok = np.isfinite(d)
            d[ok] = np.unwrap(d[ok])
            histories[a.id] = (u, d)
            m = self._window_steps(a.id)
            if st.model == "bootstrap":
                enough = math.isfinite(u[-1]) and np.isfinite(u).sum() > st.min_points
                if not enough:
                    counts["short"] += 1
                    fits[a.id] = None
                    continue
                counts["fits"] += 1
                fits[a.id] = speed[a.id] = "bootstrap"     # the paths: the history itself
                if math.isfinite(d[-1]):
                    direction[a.id] = "bootstrap"
                continue
            if st.model == "passage":
                window = float(self._latest[a.id].window)
                x = st.step * np.arange(-n, 1, dtype=float)
                mu = StormPassage.fit(x, u, d, window, st.min_points)
            else:
                mu = DampedTrend.fit(u, st.min_points, m) if math.isfinite(u[-1]) else None
            if mu is None:
                counts["short"] += 1
                fits[a.id] = None
                continue
            counts["fits"] += 1
            fits[a.id] = speed[a.id] = mu
            if st.model == "passage":
                continue
            # no direction now (or too few): the policy's reach as it is now (its worst
            # angle when the direction is unknown), held
            md = DampedTrend.fit(d, st.min_points, m) if math.isfinite(d[-1]) else None
            if md is not None:
                direction[a.id] = md
        if st.model == "passage":
            return fits, self._simulate_passages(speed, draws, counts)
        if st.model == "bootstrap":
            if not speed:
                return fits, {}
            first, index = self._block_index(speed, histories, draws)
            return fits, {key: (np.clip(bootstrap_paths(histories[key][0][first:], index),
                                        MARGIN_MIN, MARGIN_MAX),
                                bootstrap_paths(histories[key][1][first:], index)
                                if key in direction else None)
                          for key in speed}
        if st.model == "trend_bootstrap":
            return fits, self._trend_bootstrap(speed, direction, histories, draws)
        u_paths = self._simulate_models(speed, draws.common, draws.own, draws.uniforms, counts)
        d_paths = self._simulate_models(direction, draws.direction_common, draws.direction_own,
                                        draws.direction_uniforms, {"rho": []}, bounds=False)
        return fits, {key: (u_paths[key], d_paths.get(key)) for key in u_paths}

    def _block_index(self, keys, histories, draws):
        """``(first, index)``: the bootstraps' block sequence, one for all ``keys``.

        One block sequence serves every anemometer, speed and direction (the history's joint
        changes; the histories share the grid), over the history from ``first``, where every
        anemometer has data (a record's empty start is no history).
        """
        first = max(int(np.flatnonzero(np.isfinite(histories[key][0]))[0]) for key in keys)
        n = int(self.settings.history / self.settings.step)
        return first, block_indices(n - first, draws.block_uniforms.shape[1],
                                    MEAN_BLOCK / self.settings.step, draws.block_uniforms)

    def _trend_bootstrap(self, speed, direction, histories, draws):
        """``{id: (ln u0 paths, direction paths)}`` of the ``trend_bootstrap`` model.

        Each damped trend's path without innovations (its smoothing parameters drawn from
        their posterior per path) plus the history's detrended changes, block-bootstrapped
        with one block sequence for every anemometer, speed and direction
        (:mod:`cw_ros.warning.history_bootstrap`).  ``histories``: ``{id: (ln u0, unwrapped
        direction)}`` on the grid over the history, as the trends were fitted to.
        """
        st = self.settings
        if not speed:
            return {}
        first, index = self._block_index(speed, histories, draws)
        steps = index.shape[1]
        zeros = np.zeros((st.n_paths, steps))
        out = {}
        for key, mu in speed.items():
            u, d = histories[key]
            log_u = np.clip(mu.simulate(steps, zeros, draws.uniforms, MARGIN_MIN, MARGIN_MAX)
                            + bootstrap_deviations(u[first:], index), MARGIN_MIN, MARGIN_MAX)
            paths_d = None
            if key in direction:
                paths_d = (direction[key].simulate(steps, zeros, draws.direction_uniforms)
                           + bootstrap_deviations(d[first:], index))
            out[key] = (log_u, paths_d)
        return out

    def _correlation(self, models, counts):
        """``(rho, index)``: the innovations' correlation and each anemometer's draw row.

        ``rho`` is estimated unless the settings set it, and recorded in ``counts`` where
        there are several anemometers.
        """
        st = self.settings
        rho = (innovation_correlation([m.residuals for m in models.values()], st.min_points)
               if math.isnan(st.correlation) else st.correlation)
        if len(models) > 1:
            counts["rho"].append(rho)
        return rho, {a.id: i for i, a in enumerate(self.site.anemometers)}

    def _simulate_passages(self, models, draws, counts):
        """``{id: (ln u0 paths, direction paths)}`` of fitted :class:`StormPassage` models.

        The period values' normals are equicorrelated between anemometers as in
        :meth:`_simulate_models` (the correlation of the speed residuals); each path draws
        its passage, scales and linear parameters from the seeded draws.
        """
        st = self.settings
        rho, index = self._correlation(models, counts)
        uniforms = np.column_stack([draws.uniforms, draws.direction_uniforms[:, 1]])
        out = {}
        for key, model in models.items():
            i = index[key]
            su = math.sqrt(rho) * draws.common + math.sqrt(1.0 - rho) * draws.own[i]
            sd = (math.sqrt(rho) * draws.direction_common
                  + math.sqrt(1.0 - rho) * draws.direction_own[i])
            log_u, direction = model.simulate(su.shape[1], st.step, su, sd, uniforms,
                                              draws.passage_normals)
            out[key] = (np.clip(log_u, MARGIN_MIN, MARGIN_MAX), direction)
        return out

    def _reach_at(self, anemometer_id, snapshot, vehicle_class, target, direction, cache):
        """The ln of the policy's reach of ``target`` at the directions ``direction``.

        ``direction``: rad, any shape; the other statistics as in ``snapshot`` (turbulence,
        gust factor, gust rate held at their present values).  Linear interpolation between
        the reach evaluated every ``DIRECTION_STEP`` (once per forecast time and anemometer,
        for every class).
        """
        nodes = int(round(2 * math.pi / DIRECTION_STEP))
        x = np.mod(direction, 2 * math.pi) / DIRECTION_STEP
        j = np.minimum(np.floor(x).astype(np.int64), nodes - 1)
        frac = x - j
        # every level's reach at once: a rise (target level + 1) and a lift (target level)
        # of the class share the evaluations
        table = cache.setdefault(("reach", anemometer_id, vehicle_class), {})
        needed = np.unique(np.concatenate([np.unique(j), np.unique(j) + 1]) % nodes)
        a = next(x for x in self.site.anemometers if x.id == anemometer_id)
        c = next(x for x in self.site.classes if x.name == vehicle_class)
        values = np.full(nodes + 1, LOG_REACH_UNREACHABLE)
        for node in needed.tolist():
            if node not in table:
                turned = dataclasses.replace(snapshot,
                                             mean_direction=float(node * DIRECTION_STEP))
                table[node] = self._log_reach(a, turned, c, 1)
            r = table[node]
            value = math.inf if r is None else r[target - 1]
            values[node] = value if math.isfinite(value) else LOG_REACH_UNREACHABLE
        values[nodes] = values[0]
        return (1.0 - frac) * values[j] + frac * values[j + 1]

    def grid_margin(self, anemometer_id, vehicle_class, target, k):
        """``ln u0 - ln reach(>= target)`` of grid bin ``k`` as the model sees it (NaN: none)."""
        return _margin(self._series[anemometer_id].bins.get(k), vehicle_class, target)

    def _window_steps(self, anemometer_id):
        """Grid steps of the rolling mean's window (the latest statistics' ``window``); 1: none."""
        s = self._latest.get(anemometer_id)
        if not self.settings.window_exit or s is None or not math.isfinite(float(s.window)):
            return 1
        return max(int(round(float(s.window) / self.settings.step)), 1)

    def _fit(self, a, c, target, k_now, counts):
        """The fitted model of ``ln u0 - ln reach(>= target)`` at anemometer ``a``.

        None: the level cannot be reached at this anemometer now, or too short a history.
        """
        st = self.settings
        n = int(st.history / st.step)
        bins = self._series[a.id].bins
        y = np.array([_margin(bins.get(k), c.name, target) for k in range(k_now - n,
                                                                           k_now + 1)])
        if not math.isfinite(y[-1]):
            return None          # the level cannot be reached at this anemometer now
        if st.model == "arima":
            model = ARModel.fit(y, st.order, st.min_points)
        else:
            model = DampedTrend.fit(y, st.min_points, self._window_steps(a.id))
        if model is None:
            counts["short"] += 1
            return None
        counts["fits"] += 1
        return model

    def _fits(self, anemometers, c, target, k_now, counts):
        """``{anemometer id: model or None}`` of the margins to ``target`` (site order)."""
        return {a.id: self._fit(a, c, target, k_now, counts) for a in anemometers}

    def _simulate(self, fits, draws, counts):
        """``{anemometer id: paths}`` of the fitted models, with correlated innovations.

        The innovations of the anemometers are equicorrelated normals,
        ``sqrt(rho) common + sqrt(1 - rho) own`` (a one-factor model): ``rho`` is the mean of
        the pairwise correlations of the fits' one-step errors over their common grid points
        (:func:`innovation_correlation`), clipped to [0, 1].  The same anemometer's innovations
        are the same for every class and target (one wind, several margins).
        """
        models = {k: m for k, m in fits.items() if m is not None}
        return self._simulate_models(models, draws.common, draws.own, draws.uniforms, counts,
                                     draws.coefficients)

    def _simulate_models(self, models, common, own, uniforms, counts, coefficients=None,
                         bounds=True):
        """Paths of ``{anemometer id: model}`` with equicorrelated innovations (above)."""
        rho, index = self._correlation(models, counts)
        low, high = (MARGIN_MIN, MARGIN_MAX) if bounds else (-math.inf, math.inf)
        out = {}
        for key, model in models.items():
            normals = math.sqrt(rho) * common + math.sqrt(1.0 - rho) * own[index[key]]
            steps = normals.shape[1]
            if isinstance(model, ARModel):
                out[key] = model.simulate(steps, normals, coefficients, low, high,
                                          uniforms[:, 1])
            else:
                out[key] = model.simulate(steps, normals, uniforms, low, high)
        return out

    def _class_forecast(self, c, valid, now, k_now, draws, counts, cache):
        st = self.settings
        steps = draws.common.shape[1]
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
        anemometers = [a for a, _ in valid]
        # rise: some anemometer's margin to the lowest reach above the level crosses zero
        if level >= CLOSED:
            rise = (0.0,) * len(st.horizons)
        else:
            horizon = int(round(max(st.horizons) / st.step))
            fits, paths = self._paths(valid, c, level + 1, k_now, draws, counts, cache,
                                      horizon)
            above, modelled = None, 0
            for a in anemometers:
                if fits[a.id] is None:
                    modelled += self._reachable(a, c, level + 1, k_now) is False
                    continue
                modelled += 1
                hit = paths[a.id] >= 0.0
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
        fits, paths = self._paths(valid, c, level, k_now, draws, counts, cache)
        for a in anemometers:
            if fits[a.id] is None and self._reachable(a, c, level, k_now) is not False:
                return ClassForecast(c.name, level, rise, math.nan, math.nan, math.nan,
                                     math.nan)
        below = None
        for z in paths.values():       # an anemometer that cannot hold the level up: no path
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


@dataclasses.dataclass(frozen=True)
class _Draws:
    """The seeded random numbers of one forecast time."""

    common: np.ndarray           # (paths, steps): the innovations' shared factor
    own: np.ndarray              # (anemometers, paths, steps): each anemometer's own part
    coefficients: np.ndarray     # (paths, order + 1): the ARIMA coefficients' draws
    uniforms: np.ndarray         # (paths, 2): the damped trend's theta, the scale's quantile
    direction_common: np.ndarray     # the same three for the direction (structural model)
    direction_own: np.ndarray
    direction_uniforms: np.ndarray
    passage_normals: np.ndarray = None     # (paths, 3): the passage model's linear parameters
    block_uniforms: np.ndarray = None      # (paths, steps, 2): the bootstrap's blocks


def innovation_correlation(residuals, min_points):
    """The mean pairwise correlation of one-step errors on their common grid points, in [0, 1].

    ``residuals``: aligned arrays (NaN where a series has no error).  Pairs with fewer than
    ``min_points`` common points are left out; none left: 0 (independent innovations, the
    conservative case for both a rise -- any anemometer -- and a lift -- all of them).
    """
    values = []
    for i in range(len(residuals)):
        for j in range(i + 1, len(residuals)):
            a, b = residuals[i], residuals[j]
            n = min(a.size, b.size)
            a, b = a[-n:], b[-n:]
            ok = np.isfinite(a) & np.isfinite(b)
            if ok.sum() >= min_points:
                x, y = a[ok] - a[ok].mean(), b[ok] - b[ok].mean()
                denominator = math.sqrt(float(x @ x) * float(y @ y))
                if denominator > 0:
                    values.append(float(x @ y) / denominator)
    return min(max(float(np.mean(values)), 0.0), 1.0) if values else 0.0


def _margin(entry, vehicle_class, target):
    """``ln u0 - ln min(reach of levels >= target)`` of one grid bin (NaN: unknown)."""
    if entry is None:
        return math.nan
    log_u, reaches = entry[0], entry[1]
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
        if self.forecaster.ready and self.forecaster.has_statistics:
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
