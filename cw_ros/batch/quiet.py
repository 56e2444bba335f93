"""The quiet stretches of a batch analysis applied in bulk, the rest sample by sample.

``analyze`` feeds every sample through the live chain's objects: the node timers, the
scheduler, the statistics, and per new snapshot the skipping monitor
(:mod:`cw_ros.warning.skipping`), which proves most evaluations repeats.  Even a proved repeat
costs Python calls per sample and per snapshot.  :class:`QuietRuns` finds, over NumPy arrays
of a stretch of the record, the samples at which nothing but bookkeeping happens, applies that
bookkeeping for the whole stretch at once, and hands every other sample to the exact path.

A sample is *quiet* when all of this holds (each is what the exact path would find):

- the timers do nothing: both have fired once, no anemometer is counted silent, and every
  anemometer's newest stamp plus its ``stale_after`` (and every monitor's newest snapshot
  time plus its ``stale_after``) is at or after the sample's log time, so every due tick and
  heartbeat is skipped by ``analyze``'s own jumps (``quiet_until``);
- it is not an anemometer's first sample (the scheduler sets its first boundary there);
- if it crosses a statistics boundary (the emission rule of ``StatisticsScheduler.add_sample``,
  replayed in :func:`emissions`), the snapshot is not STALE, and for every monitor the
  evaluation is a skip: the data time is before the monitor's deadline, and the raw key
  (valid anemometers with their qualities, per class the highest raw level) equals the key of
  the last full evaluation; the raw levels come from the monitor's
  :class:`~cw_ros.warning.raw_table.RawTable` and must be certain for every valid anemometer,
  and no RESTRICTED class rests on two anemometers' severities within rounding.

The bookkeeping of a quiet stretch: the statistics advance to their last sample, the
scheduler's boundaries and last emissions, the timers skipped through the last log time, the
plot series, and per monitor the newest snapshot of each anemometer (built as the exact path
builds it), the data time, the skip count, the deadline (``DecisionEngine.next_change`` over
the same candidates) and the speed limit of each class whose raw level was RESTRICTED, as the
skipping monitor sets them.  The engine's other state does not change in a skip.

With a ``writer`` (``analyze`` writing its analysis bag) the statistics messages of a quiet
stretch are written too, at the log time of the sample that emitted each, as the exact path
writes them: encoded from the record's arrays (:mod:`cw_ros.bags.statistics_cdr`), the Weibull
fit of every emitted snapshot made in one pass (``RecordStatistics.weibull_at``) and the wind
angle over the array (numpy's own loop, as the snapshot's call), appended in bulk
(``BagWriter.write_rows``).  A quiet stretch holds no warning: a change is never quiet.

Used only where every monitor has a raw table (risk policy) and the statistics are one-pass
(:class:`~cw_ros.wind.batch_statistics.RecordStatistics`); ``analyze`` says so.
``test/test_quiet_runs.py`` compares it with the sample-by-sample path on the shipped storm and
on random records, and the files it writes with those of the per-sample path.
"""

import math

import numpy as np
from numba import njit

from cw_ros.bags.statistics_cdr import encode_wind_statistics
from cw_ros.messages import RESTRICTED, as_received, stamp_round_trip
from cw_ros.wind.batch_statistics import (AMPLITUDE, DIRECTION, DURATION, GUST_FACTOR,
                                          MAX_GUST, MEAN, RATE, STD, TI)
from cw_ros.wind.statistics import QUALITY_STALE, wind_angle


@njit(cache=True)
def emissions(t, period):
    """Per sample of one anemometer: does it cross a boundary, at which time, next boundary.

    ``StatisticsScheduler.add_sample`` for a record whose every stamp is plausible: the first
    sample sets the boundary after it; a later one at or past the boundary emits the snapshot
    before it at ``floor(t / period) * period`` and sets the next boundary.
    """
    n = t.size
    emit = np.zeros(n, dtype=np.bool_)
    at = np.full(n, np.nan)
    after = np.empty(n)
    boundary = np.nan
    for j in range(n):
        if np.isnan(boundary):
            boundary = (np.floor(t[j] / period) + 1.0) * period
        elif t[j] >= boundary:
            emit[j] = True
            at[j] = np.floor(t[j] / period) * period
            boundary = (np.floor(t[j] / period) + 1.0) * period
        after[j] = boundary
    return emit, at, after


def _float32(x):
    return np.asarray(x, dtype=float).astype(np.float32).astype(float)


def _last_of(mask, values, start):
    """Per position the value at the last ``mask`` position at or before it, else ``start``."""
    idx = np.where(mask, np.arange(mask.size), -1)
    last = np.maximum.accumulate(idx) if mask.size else idx
    return np.where(last >= 0, values[np.maximum(last, 0)], start), last


class QuietRuns:
    """Run ``analyze``'s samples, quiet stretches in bulk (module docstring).

    Parameters
    ----------
    site, scheduler, monitors, tick, heartbeat, result
        ``analyze``'s objects (monitors: skipping monitors with raw tables).
    order : ndarray of int
        Anemometer index (site order) of each sample in file order.
    local : ndarray of int
        Each sample's index in its anemometer's record.
    log_times : ndarray of int64
        Each sample's log time, ns.
    writer : BagWriter, optional
        ``analyze``'s analysis bag: the statistics messages of the quiet stretches go there.
    """

    MIN_WIDTH, MAX_WIDTH, MAX_BACKOFF = 64, 1 << 15, 256

    def __init__(self, site, scheduler, monitors, tick, heartbeat, result, order, local,
                 log_times, writer=None):
        self.site, self.scheduler, self.monitors = site, scheduler, list(monitors)
        self.tick, self.heartbeat, self.result = tick, heartbeat, result
        self.ids = [a.id for a in site.anemometers]
        self.anemometers = list(site.anemometers)
        self.stats = [scheduler.statistics[a] for a in self.ids]
        self.order = np.asarray(order, dtype=np.int64)
        self.local = np.asarray(local, dtype=np.int64)
        self.log_times = np.asarray(log_times, dtype=np.int64)
        self.now = self.log_times.astype(np.float64) * 1e-9
        n = self.order.size
        self.emit = np.zeros(n, dtype=bool)
        self.at = np.full(n, math.nan)
        self.after = np.full(n, math.nan)
        self.t = np.full(n, math.nan)
        self.quality = np.full(n, QUALITY_STALE, dtype=np.int64)
        self.mean = np.full(n, math.nan)
        self.gust = np.full(n, math.nan)
        self.writer = writer
        self.shape = np.full(n, math.nan)      # the emitted snapshots' Weibull fit (written)
        self.scale = np.full(n, math.nan)
        # written: per anemometer the serialised statistics of all its emissions (about 110
        # bytes each), and each emission's row in that matrix
        self._messages, self._message_index = [], np.full(n, -1, dtype=np.int64)
        period = scheduler.period
        for k, stats in enumerate(self.stats):
            pos = np.flatnonzero(self.order == k)
            t = stats._t
            emit, at, after = emissions(t, period)
            self.emit[pos], self.at[pos], self.after[pos], self.t[pos] = emit, at, after, t
            rows = np.flatnonzero(emit) - 1            # the snapshot holds the samples before
            out = stats.rows()
            e = pos[emit]
            self.quality[e] = stats.quality_at(rows, at[emit])
            self.mean[e] = _float32(out[rows, MEAN])
            self.gust[e] = _float32(out[rows, MAX_GUST])
            if writer is not None and stats._weibull:
                self.shape[e], self.scale[e] = stats.weibull_at(rows)
        self.stamp = np.where(self.emit, stamp_round_trip(np.where(self.emit, self.at, 0.0)),
                              math.nan)
        self.row = np.where(self.emit, self.local - 1, -1)
        for k in range(len(self.stats) if writer is not None else 0):
            e = np.flatnonzero(self.emit & (self.order == k))
            self._message_index[e] = np.arange(e.size)
            self._messages.append(self._encode(k, e))
        self.stale_stats = np.array([s.stale_after for s in self.stats])
        self.stale_site = np.array([a.stale_after for a in self.anemometers])
        self.classes = [c.name for c in site.classes]
        self.bulk_samples = 0

    # ---------------------------------------------------------------------------------
    def run(self, exact):
        """Process every sample; ``exact(i)`` is ``analyze``'s sample-by-sample step.

        Where the record has no quiet stretches (a 10-min archive whose every sample follows a
        silence longer than the monitors' ``stale_after``: the heartbeats re-evaluate between
        samples), a failed search costs more than the sample: after each search that finds
        nothing the next ``backoff`` samples (doubling, at most ``MAX_BACKOFF``) go straight
        to the exact path.
        """
        i, n, width, backoff = 0, self.order.size, self.MIN_WIDTH, 1
        while i < n:
            end = min(n, i + width)
            q = self._quiet_prefix(i, end)
            if q > i:
                self._apply(i, q)
                self.bulk_samples += q - i
                backoff = 1
            if q < end:
                stop = min(n, q + (backoff if q == i else 1))
                for j in range(q, stop):
                    exact(j)
                if q == i:
                    backoff = min(2 * backoff, self.MAX_BACKOFF)
                i, width = stop, max(self.MIN_WIDTH, width // 4)
            else:
                i, width = end, min(self.MAX_WIDTH, width * 2)

    def _ready(self):
        """The state allows a quiet stretch to start here at all."""
        sch = self.scheduler
        if self.tick.k is None or self.heartbeat.k is None:
            return False
        if any(sch._silent_ticks[a] for a in self.ids) or \
                any(math.isnan(s.stamp) for s in self.stats):
            return False
        data_now = self.monitors[0]._data_now
        for m in self.monitors:
            if m.decision is None or m._silent_beats or m._key is None or \
                    m._data_now != data_now:
                return False
        return True

    def _quiet_prefix(self, s, e):
        """The first sample in ``[s, e)`` that is not quiet given the state now (else ``e``)."""
        if not self._ready():
            return s
        ks, now = self.order[s:e], self.now[s:e]
        w = e - s
        quiet = self.local[s:e] > 0
        # the ticks: every anemometer's newest stamp before the sample, plus its stale_after
        tick_quiet = np.full(w, math.inf)
        for k, stats in enumerate(self.stats):
            after, _ = _last_of(ks == k, self.t[s:e], stats.stamp)
            before = np.concatenate(([stats.stamp], after[:-1]))
            tick_quiet = np.minimum(tick_quiet, before + self.stale_stats[k])
        quiet &= tick_quiet >= now
        emit = self.emit[s:e]
        stamp = np.where(emit, self.stamp[s:e], -math.inf)
        dn_after = np.maximum(self.monitors[0]._data_now, np.maximum.accumulate(stamp))
        dn_before = np.concatenate(([self.monitors[0]._data_now], dn_after[:-1]))
        for m in self.monitors:
            quiet &= dn_before + m.stale_after >= now
        if emit.any():
            pe = np.flatnonzero(emit)
            ok = self._quiet_emissions(s + pe, dn_after[pe])
            quiet[pe] &= ok
            # per emission of this window (in order): kept for _apply of a prefix of it
            self._window = (s, dn_after[pe])
        bad = np.flatnonzero(~quiet)
        return s + int(bad[0]) if bad.size else e

    def _latest(self, g):
        """Per emission ``g`` (global positions) each anemometer's newest snapshot after it.

        Returns arrays ``(n_anem, n)``: present, row (-2: unknown), quality, stamp, mean.
        """
        m0 = self.monitors[0]
        ke = self.order[g]
        n_a, n = len(self.ids), g.size
        present = np.zeros((n_a, n), dtype=bool)
        row = np.full((n_a, n), -2, dtype=np.int64)
        quality = np.full((n_a, n), QUALITY_STALE, dtype=np.int64)
        stamp = np.full((n_a, n), math.nan)
        mean = np.full((n_a, n), math.nan)
        for k, a in enumerate(self.ids):
            snap = m0.snapshots.get(a)
            hint = m0._rows.get(a)
            r0 = hint[1] if snap is not None and hint is not None and hint[0] is snap else -2
            mask = ke == k
            start = (snap is not None, r0, int(snap.quality) if snap is not None else
                     QUALITY_STALE, float(snap.stamp) if snap is not None else math.nan,
                     float(snap.mean_speed) if snap is not None else math.nan)
            values = (np.ones(n, dtype=bool), self.row[g], self.quality[g], self.stamp[g],
                      self.mean[g])
            for arr, v, st in zip((present, row, quality, stamp, mean), values, start):
                arr[k], _ = _last_of(mask, v, st)
        return present, row, quality, stamp, mean

    def _quiet_emissions(self, g, data_now):
        """Per emission at global positions ``g``: is it a skip for every monitor."""
        present, row, quality, stamp, mean = self._latest(g)
        ok = self.quality[g] != QUALITY_STALE
        sa = self.stale_site[:, None]
        with np.errstate(invalid="ignore"):
            valid = (present & (quality != QUALITY_STALE) & np.isfinite(stamp)
                     & ~(data_now - stamp > sa) & ~(stamp - data_now > sa)
                     & np.isfinite(mean) & (mean >= 0))
            timed = present & (quality != QUALITY_STALE) & np.isfinite(stamp)
        ok &= ~np.any(valid & (row < 0), axis=0)
        # next_change's candidates from the snapshots (the states' own are per monitor)
        cand = np.concatenate((np.where(timed, stamp + sa, math.inf),
                               np.where(timed, stamp - sa, math.inf)))
        cand = np.where(cand >= data_now, cand, math.inf)
        from_snapshots = cand.min(axis=0)
        for m in self.monitors:
            ok &= self._monitor_skips(m, valid, quality, row, data_now, from_snapshots)
        return ok

    def _monitor_skips(self, m, valid, quality, row, data_now, from_snapshots):
        key = m._key
        table = m._tables
        n = data_now.size
        ok = np.ones(n, dtype=bool)
        valid_ids = {a: q for a, q in key[0]}
        for k, a in enumerate(self.ids):
            want = a in valid_ids
            ok &= valid[k] == want
            if want:
                ok &= quality[k] == valid_ids[a]
        r = np.maximum(row, 0)
        # per class the highest certain level over the valid anemometers
        self._limits = getattr(self, "_limits", {})
        best_limit = {}
        for ci, name in enumerate(self.classes):
            levels = np.full((len(self.ids), n), -1, dtype=np.int64)
            sev = np.full((len(self.ids), n), -math.inf)
            lim = np.full((len(self.ids), n), math.nan)
            for k, a in enumerate(self.ids):
                t = table[a][0]
                if name not in t.certain:
                    return np.zeros(n, dtype=bool)
                certain = t.certain[name][r[k]]
                ok &= ~valid[k] | certain
                levels[k] = np.where(valid[k], t.levels[name][r[k]], -1)
                sev[k] = np.where(valid[k], t.severities[name][r[k]], -math.inf)
                lim[k] = t.limits[name][r[k]]
            top = levels.max(axis=0)
            want = -1 if key[2][ci] is None else key[2][ci]
            ok &= top == want
            if want == RESTRICTED:
                at_top = levels == top[None, :]
                s_top = np.where(at_top, sev, -math.inf)
                best = np.argmax(s_top, axis=0)          # the first of equal severities
                cols = np.arange(n)
                b_sev, b_lim = s_top[best, cols], lim[best, cols]
                with np.errstate(invalid="ignore"):   # -inf - -inf where no anemometer
                    near = at_top & (np.abs(sev - b_sev[None, :])
                                     <= 1e-8 * np.abs(b_sev)[None, :]) & (lim != b_lim[None, :])
                near[best, cols] = False
                ok &= ~near.any(axis=0)
                best_limit[name] = b_lim
        # the deadline before each emission: the monitor's, then next_change after each skip
        fixed = np.array(self._fixed_deadlines(m), dtype=float)
        if fixed.size:
            f = np.where(fixed[:, None] >= data_now[None, :], fixed[:, None], math.inf)
            after = np.minimum(from_snapshots, f.min(axis=0))
        else:
            after = from_snapshots.copy()
        before = np.concatenate(([m._deadline], after[:-1]))
        ok &= data_now < before
        self._limits[id(m)] = (best_limit, after)
        return ok

    @staticmethod
    def _fixed_deadlines(m):
        """The engine states' own candidates of ``next_change`` (unchanged by a skip)."""
        site, out = m.engine.site, []
        for state in m.engine._states.values():
            if state.below_since is not None:
                out.append(state.below_since + site.hold_time)
            if state.raised is not None and state.valid_since is not None:
                out.append(state.valid_since + site.fail_safe_recovery)
        return out

    # ---------------------------------------------------------------------------------
    def _apply(self, s, q):
        """The bookkeeping of the quiet samples ``[s, q)`` (module docstring)."""
        sch, result = self.scheduler, self.result
        ks = self.order[s:q]
        emit = self.emit[s:q]
        pe = np.flatnonzero(emit)
        g = s + pe
        # the per-monitor limits and deadlines of _quiet_prefix, over the first pe.size
        # emissions of its window (the quiet prefix starts where the window starts)
        if pe.size:
            start, dn = self._window
            if start != s:
                raise RuntimeError(f"_apply({s}, {q}) after a search from {start}")
            dn = dn[:pe.size]
        last_now = float(self.now[q - 1])
        for k, a in enumerate(self.ids):
            mine = np.flatnonzero(ks == k)
            if mine.size == 0:
                continue
            last = s + int(mine[-1])
            self.stats[k].advance_to(int(self.local[last]))
            sch._next_boundary[a] = float(self.after[last])
            mine_e = np.flatnonzero(ks[pe] == k) if pe.size else mine[:0]
            if mine_e.size:
                sch._last_emitted[a] = float(self.at[g[mine_e[-1]]])
        self.tick.skip_through(last_now)
        self.heartbeat.skip_through(last_now)
        result.samples += q - s
        end = last_now
        if emit[-1]:
            end = max(end, float(self.stamp[q - 1]))
        result.end = end
        if not pe.size:
            return
        series = result.series
        series["time"].extend(self.stamp[g].tolist())
        series["mean_speed"].extend(self.mean[g].tolist())
        series["max_gust"].extend(self.gust[g].tolist())
        series["anemometer"].extend(self.ids[k] for k in ks[pe].tolist())
        if self.writer is not None:
            self._write(g, ks[pe])
        newest = {}
        for k in range(len(self.ids)):
            mine_e = np.flatnonzero(ks[pe] == k)
            if mine_e.size:
                gi = int(g[mine_e[-1]])
                stats = self.stats[k]
                snap = stats.snapshot_at(int(self.row[gi]), float(self.at[gi]),
                                         float(self.shape[gi]), float(self.scale[gi]))
                newest[self.ids[k]] = (as_received(snap, float(self.at[gi])), int(self.row[gi]))
        data_now = float(dn[-1])
        for m in self.monitors:
            best_limit, after = self._limits[id(m)]
            best_limit = {name: limits[:pe.size] for name, limits in best_limit.items()}
            after = after[:pe.size]
            for a, (snap, r) in newest.items():
                m.snapshots[a] = snap
                m.set_row(a, snap, r)
            m._data_now = data_now
            m._silent_beats = 0
            m.skipped += pe.size
            m._deadline = float(after[-1])
            states = m.engine._states
            for name, limits in best_limit.items():   # RESTRICTED at every one of them
                states[name].speed_limit = float(limits[-1])

    def _encode(self, k, e):
        """The serialised statistics messages of anemometer ``k``'s emissions ``e`` (positions)."""
        stats = self.stats[k]
        rows = self.row[e]
        out = stats.rows()[rows]
        floats = np.column_stack((
            out[:, MEAN], out[:, STD], out[:, TI], out[:, MAX_GUST], out[:, GUST_FACTOR],
            out[:, DIRECTION], wind_angle(out[:, DIRECTION], stats.bearing),
            self.shape[e], self.scale[e], out[:, RATE], out[:, DURATION], out[:, AMPLITUDE]))
        return encode_wind_statistics(self.site.site_id, self.ids[k], self.at[e],
                                      self.quality[e], stats.window, stats._count[rows],
                                      np.zeros(e.size, dtype=np.int64), floats)

    def _write(self, g, ks):
        """The statistics messages of the emissions at positions ``g`` (anemometers ``ks``)."""
        matrices = [m[self._message_index[g[ks == k]]] for k, m in enumerate(self._messages)]
        self.writer.write_rows("/wind_statistics", "cw_msgs/msg/WindStatistics",
                               self.log_times[g], matrices, ks)
