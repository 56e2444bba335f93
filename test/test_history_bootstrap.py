"""history_bootstrap: the stationary block bootstrap of the forecast's ``bootstrap`` model.

References: the geometric distribution of the block lengths (``scipy.stats.geom``, Politis &
Romano 1994), closed forms for a series whose changes are all equal or cancel.
"""

import math

import numpy as np
import pytest
from scipy import stats

from cw_ros.warning.history_bootstrap import (block_indices, bootstrap_deviations,
                                              bootstrap_paths)


def test_blocks_are_runs_of_consecutive_changes_of_geometric_length():
    rng = np.random.default_rng(7)
    n, mean_block = 50, 8.0
    index = block_indices(n, 4000, mean_block, rng.random((3, 4000, 2)))
    assert index.min() >= 0 and index.max() < n
    lengths = []
    for row in index:
        run = 1
        for a, b in zip(row[:-1], row[1:]):
            if b == (a + 1) % n:      # a new block that happens to start there counts as
                run += 1              # going on: the observed runs are a little longer
            else:
                lengths.append(run)
                run = 1
    lengths = np.array(lengths)
    # a geometric length with p = 1 / mean_block, less the chance 1/n of a restart in place
    p = (1.0 / mean_block) * (1.0 - 1.0 / n)
    assert lengths.mean() == pytest.approx(stats.geom(p).mean(), rel=0.08)
    assert lengths.var() == pytest.approx(stats.geom(p).var(), rel=0.25)


def test_one_step_blocks_and_endless_blocks():
    rng = np.random.default_rng(1)
    u = rng.random((2, 30, 2))
    every = block_indices(10, 30, 1.0, u)          # a new block at every step
    assert np.array_equal(every, np.minimum((u[:, :, 1] * 10).astype(int), 9))
    endless = block_indices(10, 30, 1e12, u)       # one block, wrapping round the history
    start = endless[:, :1]
    assert np.array_equal(endless, (start + np.arange(30)) % 10)


def test_paths_add_the_history_changes_to_the_present_value():
    index = block_indices(20, 15, 5.0, np.random.default_rng(3).random((40, 15, 2)))
    trend = 2.0 + 0.1 * np.arange(21)                 # every change 0.1
    assert np.allclose(bootstrap_paths(trend, index), 4.0 + 0.1 * np.arange(1, 16))
    # a gap: the changes into and out of it count as 0, the others as they were
    gappy = trend.copy()
    gappy[5] = math.nan
    changes = np.diff(bootstrap_paths(gappy, index), axis=1, prepend=4.0)
    expected = np.where((index == 4) | (index == 5), 0.0, 0.1)
    assert np.allclose(changes, expected)


def test_deviations_take_the_history_average_trend_out():
    index = block_indices(20, 15, 5.0, np.random.default_rng(4).random((40, 15, 2)))
    trend = 2.0 + 0.1 * np.arange(21)                 # all trend: no deviation
    assert np.allclose(bootstrap_deviations(trend, index), 0.0)
    zigzag = trend + 0.05 * (-1.0) ** np.arange(21)   # changes 0.1 -+ 0.1: deviations -+ 0.1
    changes = np.diff(bootstrap_deviations(zigzag, index), axis=1, prepend=0.0)
    assert np.allclose(changes, np.where(index % 2 == 0, -0.1, 0.1))
    gappy = trend.copy()
    gappy[5] = math.nan                               # unknown changes count as 0 deviation
    assert np.allclose(bootstrap_deviations(gappy, index), 0.0)


def test_bad_arguments_are_errors_naming_them():
    u = np.zeros((1, 3, 2))
    with pytest.raises(ValueError, match="n_changes"):
        block_indices(0, 3, 5.0, u)
    with pytest.raises(ValueError, match="mean_block"):
        block_indices(5, 3, 0.5, u)
