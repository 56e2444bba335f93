"""A site's own recalibration of the rise probabilities, fitted on a backtest of its record.

The forecast's rise probabilities can be mapped, per horizon, by the logistic (Platt)
recalibration ``p' = 1 / (1 + exp(-(a + b logit p)))`` (``ForecastSettings.calibration``;
Platt 1999, "Probabilistic outputs for support vector machines"; for probability forecasts
Wilks, *Statistical methods in the atmospheric sciences*, 3rd ed., section 8.4).  Fitted on
synthetic training storms it did not carry over to other synthetic storms
(``cw_ros.warning.forecast.CALIBRATION``), so none is shipped; a site fits its own here:

- ``crosswind bags backtest BAG... --site SITE --fit-calibration`` backtests the raw forecast
  on the site's archive and writes ``calibration.json`` (:func:`fit_calibration`,
  :func:`write_calibration`);
- ``--calibration FILE`` (backtest) and the ``warning_forecast`` node's ``calibration_file``
  apply it (:func:`read_calibration`).

The fit is by maximum likelihood of the Bernoulli outcomes with ``logit p`` as the one
regressor, ``p`` clipped to ``[1e-3, 1 - 1e-3]`` (``CALIBRATION_EPS``: 500 Monte Carlo paths
resolve 1/500).  A horizon with fewer than :data:`MIN_RISES` rises is left raw.  Assumptions:
the raw model's reliability at a horizon is a monotone function of p that the site's future
storms share with its archive; whether it is, only forecasts on storms the fit did not see can
tell (docs/engineer.md, *Forecast*).
"""

import json
import math

import numpy as np
from scipy import optimize

from cw_ros.files import load_yaml, read_text, write_atomic
from cw_ros.warning.forecast import CALIBRATION_EPS

#: Format string of a calibration file (first key); a file of another format is refused.
CALIBRATION_FORMAT = "cw_ros forecast calibration 1"
#: Fewest rises at a horizon for a fit there; fewer leave the horizon raw.
MIN_RISES = 10


def logit(p):
    """``ln(p / (1 - p))`` of ``p`` clipped to ``[CALIBRATION_EPS, 1 - CALIBRATION_EPS]``."""
    p = np.clip(np.asarray(p, dtype=float), CALIBRATION_EPS, 1.0 - CALIBRATION_EPS)
    return np.log(p / (1.0 - p))


def fit_logistic(p, o):
    """Maximum-likelihood ``(a, b)`` of the recalibration of forecasts ``p``, outcomes ``o``."""
    x, o = logit(p), np.asarray(o, dtype=float)

    def loss(ab):
        z = ab[0] + ab[1] * x
        # -log likelihood of Bernoulli outcomes, stable for large |z|; its gradient
        q = np.exp(-np.logaddexp(0.0, -z))
        return float(np.sum(np.logaddexp(0.0, z) - o * z)), np.array(
            [np.sum(q - o), np.sum((q - o) * x)])

    fit = optimize.minimize(loss, np.array([0.0, 1.0]), jac=True, method="BFGS",
                            options={"gtol": 1e-8, "maxiter": 1000})
    return float(fit.x[0]), float(fit.x[1])


def fit_calibration(scored, horizons):
    """The recalibration ``((h, a, b), ...)`` of raw forecasts, and a line per horizon.

    ``scored``: ``{h: array (n, 2) of (p, o)}`` (``cw_ros.batch.forecast.pairs``); each line
    says what was fitted at its horizon, or why nothing was.
    """
    coefficients, lines = [], []
    for h in horizons:
        a = scored.get(h, np.empty((0, 2)))
        rises = int(a[:, 1].sum())
        if rises < MIN_RISES:
            lines.append(f"{h / 60:.0f} min: {rises} rises (< {MIN_RISES}): left raw")
            continue
        a_, b_ = fit_logistic(a[:, 0], a[:, 1])
        if not (math.isfinite(a_) and math.isfinite(b_) and b_ > 0):
            lines.append(f"{h / 60:.0f} min: fit a = {a_}, b = {b_} (b must be > 0): left raw")
            continue
        coefficients.append((float(h), round(a_, 4), round(b_, 4)))
        lines.append(f"{h / 60:.0f} min: a = {a_:.4f}, b = {b_:.4f} ({rises} rises in "
                     f"{a.shape[0]} forecasts)")
    return tuple(coefficients), lines


def write_calibration(path, calibration, site_id, model, records):
    """Write ``calibration`` atomically as JSON, with the site, model and records it is of."""
    body = {"format": CALIBRATION_FORMAT, "site_id": str(site_id), "model": str(model),
            "records": [str(r) for r in records],
            "calibration": [{"horizon_s": h, "a": a, "b": b} for h, a, b in calibration]}
    write_atomic(path, lambda fh: fh.write(json.dumps(body, indent=1) + "\n"), binary=False)


def read_calibration(path, site, horizons, model):
    """The ``((h, a, b), ...)`` of a calibration file, checked against the site and model.

    Raises ``ValueError`` naming the file and the field: the format, the site (a site's own
    record only), the model it was fitted for, a horizon that is not forecast, a non-finite
    ``a`` or ``b`` or a ``b`` that is not > 0, a horizon twice, or a file that is not JSON.
    """
    text = read_text(path, what="forecast calibration file")
    try:
        body = load_yaml(text)          # JSON is YAML; no aliases, no duplicate keys
    except Exception as exc:
        raise ValueError(f"calibration file {path}: not a calibration file ({exc})") from None
    if not isinstance(body, dict) or body.get("format") != CALIBRATION_FORMAT:
        raise ValueError(f"calibration file {path}: format: expected {CALIBRATION_FORMAT!r}")
    if body.get("site_id") != site.site_id:
        raise ValueError(f"calibration file {path}: site_id: {body.get('site_id')!r}, this "
                         f"site is {site.site_id!r} (a calibration is fitted per site)")
    if body.get("model") != model:
        raise ValueError(f"calibration file {path}: model: fitted for {body.get('model')!r}, "
                         f"the forecast runs {model!r}")
    entries = body.get("calibration")
    if not isinstance(entries, list):
        raise ValueError(f"calibration file {path}: calibration: expected a list")
    out = []
    for i, e in enumerate(entries):
        field = f"calibration[{i}]"
        if not isinstance(e, dict) or set(e) != {"horizon_s", "a", "b"}:
            raise ValueError(f"calibration file {path}: {field}: expected horizon_s, a, b")
        values = [e["horizon_s"], e["a"], e["b"]]
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                   and math.isfinite(v) for v in values):
            raise ValueError(f"calibration file {path}: {field}: {values!r} must be finite "
                             "numbers")
        h, a, b = (float(v) for v in values)
        if h not in horizons:
            raise ValueError(f"calibration file {path}: {field}.horizon_s: {h:g} s is not a "
                             f"forecast horizon ({', '.join(f'{x:g}' for x in horizons)})")
        if b <= 0:
            raise ValueError(f"calibration file {path}: {field}.b: {b!r} must be > 0")
        if any(h == x for x, _, _ in out):
            raise ValueError(f"calibration file {path}: {field}.horizon_s: {h:g} s twice")
        out.append((h, a, b))
    return tuple(out)
