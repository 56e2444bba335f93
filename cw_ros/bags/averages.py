"""A sensor-rate record from an archive of averages (10-min SCADA or met-mast exports).

Many sites keep only 10-min means of speed and direction.  The live chain needs the sensor's
samples (the 3-s gust, turbulence and gust statistics are computed from them), so a replay of
such an archive needs samples whose averages are the archive's.  :func:`resample_averages`
builds them in two steps:

1. **The mean wind** ``u0(t)`` is the derivative of a monotone cubic (PCHIP, Fritsch & Carlson
   1980, ``scipy.interpolate.PchipInterpolator``) through the cumulative wind run at the
   averaging intervals' edges (an area-preserving or *histospline* interpolation, as used to
   disaggregate block means: Rymes & Myers 2001, *Solar Energy* 71(4), 225-231): the mean of
   ``u0`` over every archived interval is the archived mean (to rounding), ``u0`` is
   continuous, and it is never negative because the cumulative run never decreases (PCHIP
   keeps monotone data monotone).  The direction is the same construction on the unwrapped
   angle (consecutive means joined the short way round).
2. **The turbulence** on top is the synthetic storms' (:func:`cw_ros.bags.synth.turbulent_wind`:
   NONAR, eq. 2.50-2.55, von Karman correlation, ``sigma_u`` of eq. 2.76 over the given
   roughness, ``sigma_v = 0.75 sigma_u``), seeded.  The samples' mean over an interval is
   then the archive's up to the turbulence's own 10-min scatter (a few tenths of a m/s) and
   the small excess of a turbulent vector's speed over its mean (about
   ``sigma_v^2 / (2 u0)``, under 0.1 m/s in a storm).

Assumptions and validity: the archive's means are of the speed the sensor reads (not of the
vector); the within-interval shape of the mean is the smooth interpolant's, not the weather's;
the turbulence intensity and the gusts are the model's for flat terrain of one roughness length
(eq. 2.76), not measured -- an archive's own standard deviation or maximum is not used; each
anemometer gets independent turbulence (sensors hundreds of metres apart).  Averages separated
by a gap (a missing interval, or stamps not ``period`` apart) start a new run; a gap gets no
samples, so the live chain sees the outage the archive had.  A run shorter than two intervals
is resampled as a constant.  The record is thus suited to what 10-min means decide (the
minutes-to-an-hour evolution a forecast scores), not to gust statistics.
"""

import math

import numpy as np
from scipy.interpolate import PchipInterpolator

from cw_ros.bags.synth import turbulent_wind

#: Where an archive stamps each interval: at its start or at its end (WMO practice for a
#: reported mean: the interval preceding the stamp).
STAMPS = ("start", "end")


def mean_preserving(edges, averages, t):
    """Values at ``t`` of the continuous curve whose mean over each interval is ``averages``.

    ``edges`` (n + 1, increasing) bound the ``n`` intervals of ``averages``; the curve is the
    derivative of the PCHIP interpolant of the cumulative integral at the edges (module
    docstring), evaluated at ``t`` (within ``[edges[0], edges[-1]]``).  Non-negative averages
    give a non-negative curve.
    """
    edges, averages = np.asarray(edges, dtype=float), np.asarray(averages, dtype=float)
    if averages.size == 1:
        return np.full(np.shape(t), averages[0])
    cumulative = np.concatenate(([0.0], np.cumsum(averages * np.diff(edges))))
    return PchipInterpolator(edges, cumulative).derivative()(t)


def runs(stamps, period):
    """Split indices of ``stamps`` (sorted) into runs of consecutive intervals ``period`` apart."""
    if stamps.size == 0:
        return []
    breaks = np.flatnonzero(np.abs(np.diff(stamps) - period) > 1e-6 * period) + 1
    return np.split(np.arange(stamps.size), breaks)


def resample_averages(records, period, sample_rate, height, roughness_length, seed,
                      stamp="end"):
    """Sensor-rate samples whose averages over each archived interval are the archive's.

    Parameters
    ----------
    records : dict
        Anemometer id -> ``(t, speed, direction, gust)`` arrays as
        :func:`cw_ros.batch.csv_import.read_csv_record` returns them: one row per averaging
        interval, ``speed`` its mean (m/s), ``direction`` its mean FROM direction (rad, NaN
        where missing); ``gust`` is ignored.
    period : float
        Averaging interval of the archive, s (600 for 10-min means).
    sample_rate : float
        Samples per second of the record made.
    height, roughness_length : float
        Sensor height and terrain roughness, m (the turbulence's eq. 2.76 and eq. 3.41).
    seed : int
        Seed of the turbulence; anemometers draw in the order of ``records``.
    stamp : {"start", "end"}
        Whether a row's stamp is the start or the end of its interval.

    Returns
    -------
    dict
        Anemometer id -> ``(t, speed, direction, gust)`` with samples at ``sample_rate`` from
        the start of each run of intervals to its end (``gust`` NaN: ``wind_stats`` computes
        it).  Samples of an interval whose direction is missing have a NaN direction.
    """
    for name, value in (("period", period), ("sample_rate", sample_rate), ("height", height),
                        ("roughness_length", roughness_length)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise ValueError(f"{name}: must be a finite number > 0, got {value!r}")
    if height <= roughness_length:
        raise ValueError(f"height: {height} m must exceed the roughness length "
                         f"{roughness_length} m")
    if stamp not in STAMPS:
        raise ValueError(f"stamp: one of {', '.join(STAMPS)}, got {stamp!r}")
    if period * sample_rate < 2:
        raise ValueError(f"sample_rate: {sample_rate} Hz gives fewer than 2 samples per "
                         f"{period} s interval")
    rng = np.random.default_rng(seed)
    dt = 1.0 / sample_rate
    out = {}
    for anemometer_id, (t, speed, direction, _) in records.items():
        starts = np.asarray(t, dtype=float) - (period if stamp == "end" else 0.0)
        close = np.flatnonzero(np.diff(starts) < period * (1.0 - 1e-6))
        if close.size:       # intervals would overlap: the archive is not of this period
            i = int(close[0])
            raise ValueError(f"period: {period:g} s, but {anemometer_id}'s rows at "
                             f"{t[i]:.0f} and {t[i + 1]:.0f} s are "
                             f"{t[i + 1] - t[i]:g} s apart")
        pieces = []
        for run in runs(starts, period):
            edges = np.append(starts[run], starts[run[-1]] + period)
            n = int(round(run.size * period * sample_rate))
            t_run = edges[0] + (np.arange(n) + 0.5) * dt     # sample i stands for its dt
            u0 = np.maximum(mean_preserving(edges, speed[run], t_run), 0.0)
            direction0 = _direction_means(edges, direction[run], t_run)
            gusty_speed, gusty_direction = turbulent_wind(
                u0, np.nan_to_num(direction0), dt, height, roughness_length, rng)
            gusty_direction[np.isnan(direction0)] = np.nan
            pieces.append((t_run, gusty_speed, gusty_direction))
        if pieces:
            t_all, s_all, d_all = (np.concatenate(c) for c in zip(*pieces))
        else:
            t_all = s_all = d_all = np.empty(0)
        out[anemometer_id] = (t_all, s_all, d_all, np.full(t_all.size, np.nan))
    return out


def _direction_means(edges, direction, t):
    """The direction curve of one run, NaN in the intervals without a direction.

    Mean-preserving on the unwrapped angle, per stretch of intervals with a direction.
    """
    result = np.full(t.size, np.nan)
    valid = np.flatnonzero(~np.isnan(direction))
    interval = np.searchsorted(edges, t, side="right") - 1      # the interval of each sample
    for stretch in runs(valid.astype(float), 1.0):
        i0, i1 = valid[stretch[0]], valid[stretch[-1]]
        inside = (interval >= i0) & (interval <= i1)
        angle = np.unwrap(direction[i0:i1 + 1])
        result[inside] = np.mod(mean_preserving(edges[i0:i1 + 2], angle, t[inside]),
                                2.0 * np.pi)
    return result
