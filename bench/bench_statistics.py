"""Per-sample cost and memory of cw_ros.wind.statistics.RollingWindStatistics.

Prints, for 1, 10 and 20 Hz and a 600-s or a 24-h Weibull window (and a 24-h averaging
window at 1 Hz), the steady-state cost of one ``update`` (window full, evicting; best of 20
blocks of 1000) and of one ``snapshot`` (best of 20), and the cost per sample of what a
statistics publisher does: ``rate`` updates and one statistics message per 1-s publication
period.  The baseline is what a user would write (``RunningSums``: running sums over deques for
mean, std and the 3-s gust with a monotonic deque for its maximum, and
``scipy.stats.weibull_min.fit`` over the Weibull window at the same cadence as cw_ros: at the
first message of each ``WEIBULL_REFIT`` (60-s) interval of sample time).  Both
sides are run in the same process on the same stream and timed alike by :func:`period_cost`:
the best of blocks of ``PERIODS`` whole publication periods each (at least ``BLOCKS`` blocks and
``MIN_TIMED`` seconds of them; the windows full and evicting before the first block).  Then
the memory held by one sensor with a 24-h Weibull window at 10 Hz (tracemalloc).

Times are CPU time of the benchmark's thread (``time.thread_time``), both sides single-threaded:
on the shared machine a wall-clock block longer than a scheduler slice (a 24-h scipy refit,
0.2-1 s) always includes the time other processes ran, which no best-of removes and which
inflated the baseline's cost (and the ratio) several times over at a load of 8-13.

Run: ``.venv/bin/python bench/bench_statistics.py`` (a few minutes).
"""

import math
import pathlib
import sys
import time
import tracemalloc

import numpy as np
from scipy import stats

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))  # run from a checkout

from cw_ros.wind.statistics import WEIBULL_REFIT, RollingWindStatistics  # noqa: E402

STEADY = 20000  # timed updates once the windows are full
# period_cost: blocks of this many 1-s publication periods, the best of (one Weibull refit
# interval: every block holds exactly one refit on either side)
PERIODS = int(WEIBULL_REFIT)
BLOCKS = 5      # at least this many blocks and
MIN_TIMED = 2.0  # at least this many seconds of them (the machine is shared), but
MAX_BLOCKS = 200  # at most this many


def stream(rate, n, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / rate
    u = np.abs(12.0 + 3.0 * rng.standard_normal(n)).round(2)  # 0.01 m/s sensor resolution
    d = (4.0 + 0.2 * rng.standard_normal(n)) % (2 * math.pi)
    return t.tolist(), u.tolist(), d.tolist()


def rolling_cost(rate, window, weibull_window):
    """Steady-state cost of one ``update`` and of one ``snapshot`` (best of 20 each)."""
    fill = int(max(window, weibull_window) * rate) + 1
    t, u, d = stream(rate, fill + STEADY + 20)
    s = RollingWindStatistics(window=window, weibull_window=weibull_window)
    upd = s.update
    for i in range(fill):
        upd(t[i], u[i], d[i])
    # best of 20 blocks: the machine is shared, the minimum is the cost with least interference
    chunk = STEADY // 20
    per_update = math.inf
    for c in range(20):
        start = fill + c * chunk
        t0 = time.thread_time()
        for i in range(start, start + chunk):
            upd(t[i], u[i], d[i])
        per_update = min(per_update, (time.thread_time() - t0) / chunk)
    per_snapshot = math.inf
    for i in range(fill + STEADY, fill + STEADY + 20):
        upd(t[i], u[i], d[i])               # (the Weibull fit is redone in update, once a minute)
        t0 = time.thread_time()
        s.snapshot(now=t[i])
        per_snapshot = min(per_snapshot, time.thread_time() - t0)
    return per_update, per_snapshot, s.snapshot().sample_count, len(s._hist)


class CwRos:
    """``RollingWindStatistics`` behind the interface :func:`period_cost` drives."""

    def __init__(self, window, weibull_window):
        self.stats = RollingWindStatistics(window=window, weibull_window=weibull_window)
        self.update = self.stats.update

    def message(self, now):
        return self.stats.snapshot(now=now)


class RunningSums:
    """The baseline a user would write: running sums over deques, a scipy Weibull refit.

    Mean and standard deviation from running sums over the averaging window (eq. 2.5-2.6), the
    3-s moving-mean gust from a running sum and its maximum over the window from a monotonic
    deque, and the Weibull fit by ``scipy.stats.weibull_min.fit(floc=0)`` over the Weibull
    window in :meth:`message`, at the first message of each ``WEIBULL_REFIT`` interval (the
    cadence of cw_ros) -- the statistics a ``WindStatistics`` message needs.
    """

    def __init__(self, window, weibull_window, gust_window=3.0):
        from collections import deque
        self.window, self.weibull_window, self.gust_window = window, weibull_window, gust_window
        self.win, self.gust, self.gust_max, self.wb = deque(), deque(), deque(), deque()
        self.su = self.su2 = self.sg = 0.0
        self.fit, self.fit_interval = (math.nan, math.nan), None

    def update(self, t, u, d):
        self.win.append((t, u))
        self.su += u
        self.su2 += u * u
        while self.win[0][0] <= t - self.window:
            _, old = self.win.popleft()
            self.su -= old
            self.su2 -= old * old
        self.gust.append((t, u))
        self.sg += u
        while self.gust[0][0] <= t - self.gust_window:
            self.sg -= self.gust.popleft()[1]
        g = self.sg / len(self.gust)
        while self.gust_max and self.gust_max[-1][1] <= g:
            self.gust_max.pop()
        self.gust_max.append((t, g))
        while self.gust_max[0][0] <= t - self.window:
            self.gust_max.popleft()
        self.wb.append((t, u))
        while self.wb[0][0] <= t - self.weibull_window:
            self.wb.popleft()

    def message(self, now):
        """A statistics message: mean, std, gust, Weibull (refit in a new refit interval)."""
        n = len(self.win)
        mean = self.su / n
        std = math.sqrt(max((self.su2 - self.su * mean) / (n - 1), 0.0))
        interval = math.floor(now / WEIBULL_REFIT)
        if interval != self.fit_interval:
            speeds = np.fromiter((x for _, x in self.wb), float, len(self.wb))
            shape, _, scale = stats.weibull_min.fit(np.maximum(speeds, 1e-3), floc=0)
            self.fit, self.fit_interval = (shape, scale), interval
        return mean, std, self.gust_max[0][1], *self.fit


def period_cost(make, rate, window, weibull_window, periods=PERIODS):
    """Per-sample cost of a statistics publisher made by ``make(window, weibull_window)``.

    Its windows are filled (and evicting) first; then each block is ``periods`` publication
    periods of 1 s, each ``rate`` updates followed by one ``message``; blocks run until there
    are ``BLOCKS`` of them and ``MIN_TIMED`` seconds of them (at most ``MAX_BLOCKS``), and the
    best block's time over its sample count is the cost.  The same stream, loop and rule for
    every publisher.
    """
    fill = int(max(window, weibull_window) * rate) + 1
    per_period = max(1, int(round(rate)))
    t, u, d = stream(rate, fill + MAX_BLOCKS * periods * per_period)
    p = make(window, weibull_window)
    upd, message = p.update, p.message
    for i in range(fill):
        upd(t[i], u[i], d[i])
    best, spent, b = math.inf, 0.0, 0
    while b < MAX_BLOCKS and (b < BLOCKS or spent < MIN_TIMED):
        t0 = time.thread_time()
        for k in range(periods):
            start = fill + (b * periods + k) * per_period
            for i in range(start, start + per_period):
                upd(t[i], u[i], d[i])
            message(t[start + per_period - 1])
        elapsed = time.thread_time() - t0
        best = min(best, elapsed / (periods * per_period))
        spent += elapsed
        b += 1
    return best


def memory_per_sensor(rate=10.0, weibull_window=86400.0, window=600.0):
    n = int(weibull_window * rate) + 1
    t, u, d = stream(rate, n)
    tracemalloc.start()
    s = RollingWindStatistics(window=window, weibull_window=weibull_window)
    for i in range(n):
        s.update(t[i], u[i], d[i])
    s.snapshot()
    current, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return current, peak, len(s._hist)


def main():
    cases = [(rate, 600.0, wb) for rate in (1.0, 10.0, 20.0) for wb in (600.0, 86400.0)]
    cases.append((1.0, 86400.0, 86400.0))
    print("RollingWindStatistics: steady-state cost (windows full, evicting)")
    print("update, snapshot: best of 20; per sample: rate updates + one statistics message per "
          f"1-s period, best block of {PERIODS} periods (at least {BLOCKS} blocks and "
          f"{MIN_TIMED:.0f} s of them, at most {MAX_BLOCKS}), the same loop for cw_ros and the "
          "baseline")
    print(f"baseline: running sums over deques, scipy Weibull refit once per "
          f"{WEIBULL_REFIT:.0f} s of sample time as cw_ros (RunningSums)")
    print(f"{'rate':>6} {'window':>8} {'weibull':>8} {'in window':>10} {'in weibull':>11} "
          f"{'update':>10} {'snapshot':>10} {'per sample':>11} {'baseline':>11} {'ratio':>8}")
    for rate, window, wb in cases:
        per_update, per_snap, n_win, n_wb = rolling_cost(rate, window, wb)
        ours = period_cost(CwRos, rate, window, wb)
        base = period_cost(RunningSums, rate, window, wb)
        print(f"{rate:5.0f}Hz {window:7.0f}s {wb:7.0f}s {n_win:10d} {n_wb:11d} "
              f"{per_update * 1e6:8.2f}us {per_snap * 1e3:8.3f}ms {ours * 1e6:9.1f}us "
              f"{base * 1e6:9.1f}us {base / ours:7.1f}x")
    current, peak, n = memory_per_sensor()
    print()
    print(f"memory per sensor, 24-h Weibull window at 10 Hz ({n} samples), 600-s window: "
          f"{current / 2**20:.1f} MiB held, {peak / 2**20:.1f} MiB peak "
          f"({current / n:.1f} bytes per Weibull sample)")


if __name__ == "__main__":
    main()
