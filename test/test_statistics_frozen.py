"""RollingWindStatistics gives bit-identical results to the implementation frozen at ea5e359.

All but two fields, bit for bit.  The Weibull fit is no longer made per snapshot but once per
``weibull_refit`` interval of sample time (60 s), in one compiled loop for the live and the batch
statistics (issue 11: a refit per snapshot was most of the cost of a written batch analysis).
So ``weibull_shape`` and ``weibull_scale`` are left out here (``test_statistics.py`` and
``test_weibull_fit.py`` check them against scipy and a direct solution of eq. 2.18-2.19), and
the hash chain ``digest_fixed`` covers every other value of every operation.  That chain was
added to the fixture by the code before the change, after it reproduced the full chain of
ea5e359 (``--add-fixed``), so it too is the frozen implementation's.

The statistics were split into small add/evict estimators (issue 11 item 4) without changing a
number.  ``test/data/statistics_frozen.npz`` holds the outputs of the class as it was *before*
that split (commit ea5e359, one class with positional tuples), produced by::

    git checkout ea5e359 -- cw_ros/wind/statistics.py cw_ros/wind/weibull.py
    python test/test_statistics_frozen.py --write test/data/statistics_frozen.npz

Each record is a sequence of operations (``update``, ``reject_identity``), each followed by a
``snapshot(now)``; after every operation the return value, the 17 snapshot fields, the rejection
counts per reason and ``last_rejection`` are taken.  For every operation of every record the
fixture holds a SHA-256 chain over those values (float64 bytes, NaN written as one pattern), and
the values themselves at every ``STRIDE``-th operation (readable when a comparison fails; the
whole table would be several MB).  Records: the shipped storm bag (both anemometers, the
chain's settings) and four seeded random records with gaps, out-of-order, duplicate, future and
rejected samples, NaN and infinite fields, calms, windows that empty and 10-min reports.
"""

import hashlib
import math
import pathlib
import sys

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))  # run as a script

from cw_ros.wind.statistics import REJECTION_REASONS, RollingWindStatistics  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
FIXTURE = ROOT / "test" / "data" / "statistics_frozen.npz"
STORM = ROOT / "data" / "demo_storm"
SITE = ROOT / "config" / "sites" / "demo_viaduct.yaml"
STRIDE = 50

SNAPSHOT_FIELDS = ("quality", "window", "sample_count", "rejected_count", "mean_speed",
                   "std_speed", "turbulence_intensity", "max_gust", "gust_factor",
                   "mean_direction", "wind_angle", "weibull_shape", "weibull_scale",
                   "gust_rate", "mean_gust_duration", "mean_gust_amplitude", "stamp")
_NAN = np.frombuffer(np.float64(math.nan).tobytes(), np.float64)[0]
WEIBULL = [SNAPSHOT_FIELDS.index(f) for f in ("weibull_shape", "weibull_scale")]


# ------------------------------------------------------------------ records
def storm_records():
    """The shipped storm, per anemometer, with the settings the chain gives the statistics."""
    from cw_ros.bags.reader import read_messages
    from cw_ros.messages import stamp_seconds
    from cw_ros.warning.chain import StatisticsSettings
    from cw_ros.warning.site import load_site

    site = load_site(SITE)
    s = StatisticsSettings()
    ops = {a.id: [] for a in site.anemometers}
    by_topic = {a.topic: a.id for a in site.anemometers}
    for m in read_messages(STORM):
        if m.topic in by_topic:
            w = m.message
            t = stamp_seconds(w.header.stamp)
            ops[by_topic[m.topic]].append(("update", t, float(w.speed), float(w.direction),
                                           float(w.gust), t, t))
    return {f"storm_{a.id}": (dict(window=s.window, weibull_window=s.weibull_window,
                                   gust_window=s.gust_window, bearing=site.bearing,
                                   stale_after=s.stale_after or a.stale_after,
                                   future_tolerance=s.future_tolerance), ops[a.id])
            for a in site.anemometers}


def _ar1(rng, n, phi):
    e = rng.standard_normal(n) * math.sqrt(1.0 - phi * phi)
    x = np.empty(n)
    x[0] = e[0]
    for i in range(1, n):
        x[i] = phi * x[i - 1] + e[i]
    return x


def _faulty(rng, t, u, d, g, p_fault, snapshot_nows):
    """Operations from clean samples with faults mixed in.

    Each operation is ``("update", t, speed, direction, gust, now, snapshot_now)`` or
    ``("identity", frame_id, now, snapshot_now)``; ``now`` None means not given.
    """
    ops = []
    last = -math.inf
    for i in range(t.size):
        ti, ui, di, gi = float(t[i]), float(u[i]), float(d[i]), float(g[i])
        r = rng.random()
        now = None if rng.random() < 0.3 else ti + float(rng.uniform(-0.5, 0.5))
        snap = snapshot_nows[int(rng.integers(len(snapshot_nows)))]
        snap_now = None if snap is None else ti + snap
        if r < p_fault:
            kind = int(rng.integers(12))
            if kind == 0:
                ops.append(("update", ti, math.nan, di, gi, now, snap_now))
            elif kind == 1:
                ops.append(("update", ti, -float(rng.uniform(0.01, 3)), di, gi, now, snap_now))
            elif kind == 2:
                ops.append(("update", ti, float(rng.choice([math.inf, 200.0, 113.31])), di,
                            gi, now, snap_now))
            elif kind == 3:
                ops.append(("update", ti, ui, float(rng.choice([-0.1, 2 * math.pi, 7.0,
                                                                 math.inf])), gi, now,
                            snap_now))
            elif kind == 4:
                ops.append(("update", ti, ui, di, float(rng.choice([-1.0, math.inf])), now,
                            snap_now))
            elif kind == 5 and math.isfinite(last):   # duplicate of the previous stamp
                ops.append(("update", last, ui, di, gi, now, snap_now))
            elif kind == 6 and math.isfinite(last):   # out of order
                ops.append(("update", last - float(rng.uniform(0.001, 30.0)), ui, di, gi,
                            now, snap_now))
            elif kind == 7:                           # in the future of now
                ops.append(("update", ti + 5.0, ui, di, gi, ti, snap_now))
            elif kind == 8:
                ops.append(("update", float(rng.choice([math.nan, math.inf, -math.inf])), ui,
                            di, gi, now, snap_now))
            elif kind == 9:
                ops.append(("identity", str(rng.choice(["other_mast", "", "x" * 60])), now,
                            snap_now))
            elif kind == 10:                          # an accepted sample exactly at the limit
                ops.append(("update", ti, 113.3, di, gi, now, snap_now))
                last = ti
                continue
            else:
                ops.append(("update", ti, 0.0, math.nan, gi, now, snap_now))
                last = ti
                continue
            if rng.random() < 0.5:
                continue                              # the good sample is lost too
        ops.append(("update", ti, ui, di, gi, now, snap_now))
        last = ti
    return ops


def random_records():
    """Four seeded records that go through every branch of the statistics."""
    out = {}
    # raw 10 Hz sensor, short windows (many evictions and re-sums), gaps that empty the window
    rng = np.random.default_rng(101)
    t = np.cumsum(rng.uniform(0.07, 0.13, 9000))
    for start, length in ((120.0, 8.0), (300.0, 75.0), (500.0, 2.5), (700.0, 40.0)):
        t = np.where(t > start, t + length, t)
    u = np.clip(12.0 + 0.01 * t + 3.0 * _ar1(rng, t.size, math.exp(-0.1 / 2.0)), 0.0, None)
    u[(t > 200) & (t < 215)] = 0.0                    # a calm
    u = np.where(rng.random(t.size) < 0.5, u.round(2), u)
    d = (4.0 + 0.3 * rng.standard_normal(t.size)) % (2 * math.pi)
    d[rng.random(t.size) < 0.05] = math.nan
    d[(t > 400) & (t < 430)] = math.nan               # a vane outage
    g = np.full(t.size, math.nan)
    out["raw_10hz_faults"] = (
        dict(window=60.0, weibull_window=180.0, gust_window=3.0, bearing=1.0,
             stale_after=10.0, weibull_min_samples=20, max_rejection_share=0.2),
        _faulty(rng, t, u, d, g, 0.03, (0.0, None, 0.0, 5.0, 30.0)))
    # 10-min station reports with the station's own gust, ten days, missing reports
    rng = np.random.default_rng(202)
    t = 600.0 * np.arange(1440) + rng.uniform(-5.0, 5.0, 1440)
    t = t[rng.random(t.size) > 0.05]
    u = np.clip(8.0 + 5.0 * np.sin(t / 40000.0) + 1.5 * _ar1(rng, t.size, 0.8), 0.0, None)
    u = u.round(1)
    d = rng.uniform(0.0, 2 * math.pi, t.size)
    g = u * rng.uniform(0.9, 1.9, t.size)            # sometimes below the mean (max() then)
    g[rng.random(t.size) < 0.1] = math.nan            # a report without a gust
    out["station_10min"] = (
        dict(window=600.0, weibull_window=86400.0, stale_after=660.0, bearing=0.3),
        _faulty(rng, t, u, d, g, 0.02, (0.0, None, 100.0, 700.0)))
    # 1 Hz with slow stretches (4-s steps, beyond the 3-s gust window) and a gust field
    rng = np.random.default_rng(303)
    dt = np.where((np.arange(7200) // 300) % 4 == 3, 4.0, 1.0)
    t = 1.0e6 + np.cumsum(dt)
    u = np.clip(15.0 + 4.0 * _ar1(rng, t.size, math.exp(-1.0 / 5.0)), 0.0, None)
    d = (1.0 + 0.5 * _ar1(rng, t.size, 0.95)) % (2 * math.pi)
    g = np.where((np.arange(t.size) // 500) % 3 == 1, u + rng.uniform(0, 5, t.size),
                 math.nan)
    out["mixed_1hz"] = (
        dict(window=300.0, weibull_window=3600.0, gust_window=3.0, bearing=-2.0,
             weibull_min_samples=50, min_coverage=0.7, max_rejection_share=0.05),
        _faulty(rng, t, u, d, g, 0.01, (0.0, None, 2.0)))
    # irregular intervals (log-uniform 10 ms - 20 s), coarse histogram, exponential speeds
    rng = np.random.default_rng(404)
    t = np.cumsum(np.exp(rng.uniform(math.log(0.01), math.log(20.0), 5000)))
    u = rng.exponential(7.0, t.size)
    u[rng.random(t.size) < 0.03] = 0.0
    d = rng.uniform(0.0, 2 * math.pi, t.size)
    g = np.full(t.size, math.nan)
    out["irregular"] = (
        dict(window=120.0, weibull_window=600.0, gust_window=2.5, speed_resolution=0.05,
             max_speed=60.0, stale_after=25.0, future_tolerance=0.0, weibull_min_samples=5),
        _faulty(rng, t, u, d, g, 0.02, (0.0, None, 10.0, 50.0)))
    return out


# ------------------------------------------------------------------ running and hashing
def run(kwargs, ops):
    """Outputs after each operation: (accepted, snapshot values, rejection counts, message)."""
    stats = RollingWindStatistics(**kwargs)
    out = []
    for op in ops:
        if op[0] == "update":
            _, t, speed, direction, gust, now, snap_now = op
            accepted = stats.update(t, speed, direction, gust, now=now)
        else:
            _, frame_id, now, snap_now = op
            accepted = stats.reject_identity(frame_id, "this_mast", now=now)
        snap = stats.snapshot(now=snap_now)
        counts = stats.rejection_counts
        out.append((bool(accepted),
                    np.array([float(getattr(snap, f)) for f in SNAPSHOT_FIELDS]),
                    np.array([counts[r] for r in REJECTION_REASONS], dtype=np.int64),
                    stats.last_rejection))
    return out


def digests(outputs, weibull=True):
    """SHA-256 chain over the outputs; entry i covers operations 0..i.

    ``weibull=False``: the two Weibull fields left out (the chain ``digest_fixed`` of every
    other value).
    """
    h = hashlib.sha256()
    out = []
    for accepted, values, counts, message in outputs:
        if not weibull:
            values = np.delete(values, WEIBULL)
        values = np.where(np.isnan(values), _NAN, values).astype("<f8")
        h.update(b"\x01" if accepted else b"\x00")
        h.update(values.tobytes())
        h.update(counts.astype("<i8").tobytes())
        h.update(message.encode("utf-8") + b"\x00")
        out.append(h.hexdigest())
    return out


def add_fixed(path):
    """Add the ``digest_fixed`` chains to the fixture, after checking the full chains."""
    with np.load(path, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    for name, (kwargs, ops) in all_records().items():
        outputs = run(kwargs, ops)
        rows = arrays[f"{name}/rows"]
        chain = digests(outputs)
        if chain[-1] != str(arrays[f"{name}/digest"]):
            sys.exit(f"{name}: this code does not reproduce the frozen chain")
        fixed = digests(outputs, weibull=False)
        arrays[f"{name}/digest_fixed"] = np.array(fixed[-1])
        arrays[f"{name}/digest_rows_fixed"] = np.array([fixed[i] for i in rows])
    tmp = pathlib.Path(path).with_name(pathlib.Path(path).name + ".tmp")
    with open(tmp, "wb") as f:
        np.savez_compressed(f, **arrays)
    tmp.replace(path)


def all_records():
    records = storm_records()
    records.update(random_records())
    return records


def write(path):
    arrays = {}
    for name, (kwargs, ops) in all_records().items():
        outputs = run(kwargs, ops)
        rows = np.arange(0, len(outputs), STRIDE)
        chain = digests(outputs)
        arrays[f"{name}/digest"] = np.array(chain[-1])
        arrays[f"{name}/digest_rows"] = np.array([chain[i] for i in rows])
        arrays[f"{name}/rows"] = rows
        arrays[f"{name}/accepted"] = np.array([outputs[i][0] for i in rows])
        arrays[f"{name}/values"] = np.array([outputs[i][1] for i in rows])
        arrays[f"{name}/counts"] = np.array([outputs[i][2] for i in rows])
        arrays[f"{name}/message"] = np.array([outputs[i][3] for i in rows])
        arrays[f"{name}/n_ops"] = np.array(len(ops))
        arrays[f"{name}/n_accepted"] = np.array(sum(o[0] for o in outputs))
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as f:
        np.savez_compressed(f, **arrays)
    tmp.replace(path)


# ------------------------------------------------------------------ tests
@pytest.fixture(scope="module")
def frozen():
    with np.load(FIXTURE, allow_pickle=False) as data:
        return {k: data[k] for k in data.files}


NAMES = ("storm_pier4_mast", "storm_abutment_west", "raw_10hz_faults", "station_10min",
         "mixed_1hz", "irregular")


@pytest.fixture(scope="module")
def results():
    """``name -> (ops, outputs)`` of the class as it is now."""
    return {name: (ops, run(kwargs, ops)) for name, (kwargs, ops) in all_records().items()}


@pytest.mark.parametrize("name", NAMES)
def test_statistics_are_bit_identical_to_the_frozen_implementation(name, frozen, results):
    ops, outputs = results[name]
    assert frozen[f"{name}/n_ops"] == len(ops)
    assert frozen[f"{name}/n_accepted"] == sum(o[0] for o in outputs)
    for row, accepted, values, counts, message in zip(
            frozen[f"{name}/rows"], frozen[f"{name}/accepted"], frozen[f"{name}/values"],
            frozen[f"{name}/counts"], frozen[f"{name}/message"]):
        got = outputs[row]
        assert got[0] == accepted, (name, int(row))
        same = (got[1] == values) | (np.isnan(got[1]) & np.isnan(values))
        same[WEIBULL] = True                     # refit per interval now (module notes)
        assert same.all(), (name, int(row), {f: (float(a), float(b)) for f, a, b, s in zip(
            SNAPSHOT_FIELDS, got[1], values, same) if not s})
        assert got[2].tolist() == counts.tolist(), (name, int(row))
        assert got[3] == str(message), (name, int(row))
    # every operation, not only the stored rows: the hash chain of all but the Weibull fit
    chain = digests(outputs, weibull=False)
    assert [chain[i] for i in frozen[f"{name}/rows"]] == \
        frozen[f"{name}/digest_rows_fixed"].tolist()
    assert chain[-1] == str(frozen[f"{name}/digest_fixed"]), name


def test_the_frozen_records_reach_every_branch(results):
    """The comparison above is not vacuous: the records hold what the refactoring touches."""
    assert set(results) == set(NAMES)
    seen = dict.fromkeys(REJECTION_REASONS, 0)
    quality, restarts, gusts, slow = set(), 0, 0, 0
    for name in NAMES[2:]:
        _, outputs = results[name]
        column = {f: i for i, f in enumerate(SNAPSHOT_FIELDS)}
        values = np.array([o[1] for o in outputs])
        quality.update(values[:, column["quality"]].astype(int).tolist())
        n = values[:, column["sample_count"]]
        restarts += int(np.sum((n[1:] == 1) & (n[:-1] > 1)))  # the window emptied in a gap
        gusts += int(np.sum(np.isfinite(values[:, column["mean_gust_amplitude"]])))
        slow += int(np.sum(np.isnan(values[:, column["gust_rate"]]) & (n > 1)))
        for reason, count in zip(REJECTION_REASONS, outputs[-1][2]):
            seen[reason] += int(count)
    assert all(seen.values()), seen
    assert quality == {0, 1, 2}
    assert restarts >= 3 and gusts > 1000 and slow > 1000, (restarts, gusts, slow)


if __name__ == "__main__":
    if len(sys.argv) != 3 or sys.argv[1] not in ("--write", "--add-fixed"):
        sys.exit(f"usage: python {sys.argv[0]} --write|--add-fixed test/data/statistics_frozen.npz")
    (write if sys.argv[1] == "--write" else add_fixed)(sys.argv[2])
