"""Forecast paths of the wind by a stationary block bootstrap of its own recent changes.

A candidate of the level forecast (``ForecastSettings.model = "bootstrap"``,
:mod:`cw_ros.warning.forecast`), made for what the real storms of La Haute Borne showed
(docs/engineer.md, Forecast): there the damped trend's spread at 30-60 min is too wide, because
the real 10-min means wander about a slowly moving level where the damped trend's level is a
random walk.  Instead of a parametric model, each path of ``ln u0`` and of the (unwrapped)
direction is the present value plus changes the anemometers themselves went through in the last
``history`` seconds, taken in blocks:

- the stationary bootstrap of Politis & Romano (1994, *J. Am. Stat. Assoc.* 89, 1303-1313):
  the changes of one grid step are resampled in blocks of consecutive steps whose lengths are
  geometric with mean ``mean_block`` steps (``MEAN_BLOCK`` seconds), each block starting at a
  uniform place of the history, wrapping round at its end (the circular version);
- one block sequence per path, shared by every anemometer and by the speed and the direction:
  a path replays the same stretches of the site's history at every sensor, so the correlation
  between the anemometers and between the speed and the direction is the history's, with
  nothing estimated.

What it keeps: the distribution and the autocorrelation of the changes up to lags of about
``mean_block`` steps (within a block exactly; a block boundary joins two stretches as if
independent), so a wind that wandered back and forth in the last hours does so in the paths,
and a storm that built up steadily builds up in them.  What it cannot do: produce a change
larger or a trend longer than the history had (a storm's first rise after a calm is
under-forecast), or turn a trend (it has no curvature either; at a storm's closest approach it
carries the average change of the history on).  A missing grid value makes the changes into and
out of it unknown; they count as no change (0).  Validity as the module
:mod:`cw_ros.warning.forecast` states for its models; no parameter is fitted.
"""

import numpy as np

#: Mean block length of the bootstrap, s: the longest forecast horizon (60 min), so that a
#: 60-min forecast replays on average one stretch of the real history; chosen before any
#: backtest of this model.
MEAN_BLOCK = 3600.0


def block_indices(n_changes, steps, mean_block, uniforms):
    """Index of the history's change that each path uses at each step: array (paths, steps).

    ``uniforms`` (paths, steps, 2) in [0, 1): the first decides whether a new block starts at
    a step (probability ``1 / mean_block``; the first step always starts one), the second where
    it starts (uniform over the ``n_changes`` changes); a block goes on at the next change,
    wrapping round from the last to the first.
    """
    if n_changes < 1:
        raise ValueError(f"n_changes: need at least one change of the history, got {n_changes}")
    if not mean_block >= 1:
        raise ValueError(f"mean_block: must be >= 1 step, got {mean_block!r}")
    paths = uniforms.shape[0]
    index = np.empty((paths, steps), dtype=np.int64)
    start = np.minimum((uniforms[:, :, 1] * n_changes).astype(np.int64), n_changes - 1)
    new_block = uniforms[:, :, 0] < 1.0 / mean_block
    new_block[:, 0] = True
    current = start[:, 0]
    for t in range(steps):
        current = np.where(new_block[:, t], start[:, t], (current + 1) % n_changes)
        index[:, t] = current
    return index


def bootstrap_deviations(series, index):
    """Paths of the history's *detrended* changes, summed: (paths, steps), starting from 0.

    The changes of ``series`` less their mean over the history (the history's average trend
    taken out), resampled by ``index`` as in :func:`bootstrap_paths`: the spread about a mean
    path that some other model gives (the ``trend_bootstrap`` forecast: the damped trend's
    path, the history's wander about it).
    """
    series = np.asarray(series, dtype=float)
    changes = np.diff(series)
    known = np.isfinite(changes)
    changes = np.where(known, changes - (changes[known].mean() if known.any() else 0.0), 0.0)
    return np.cumsum(changes[index], axis=1)


def bootstrap_paths(series, index):
    """Paths of each series: its last value plus the cumulative changes picked by ``index``.

    ``series``: 1-D grid values over the history, oldest first, the last one finite (NaN: a
    gap; a change into or out of it counts as 0).  ``index`` from :func:`block_indices` with
    ``n_changes = len(series) - 1``.  Returns (paths, steps).
    """
    series = np.asarray(series, dtype=float)
    changes = np.nan_to_num(np.diff(series), nan=0.0)
    return series[-1] + np.cumsum(changes[index], axis=1)
