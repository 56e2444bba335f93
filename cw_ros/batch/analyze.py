"""Batch analysis of a storm bag: the live chain's statistics and decisions without a ROS graph.

The samples of the site's anemometer topics are fed, in recorded order, to the very objects the
nodes run (``cw_ros.warning.chain``), on the recorded time axis: the bag's log time plays the
part of the node clock (``/clock`` during a replay), snapshots pass through the float32 wire
rounding of ``cw_msgs/WindStatistics`` (``as_received``), and the nodes' timers are emulated at
the same periods.  So ``analyze`` decides exactly as ``wind_stats`` + ``wind_warning`` do on a
replay of the same bag (a test compares the two).

Outputs (in ``out``): ``analysis/`` (a rosbag2 MCAP bag of ``wind_statistics`` and
``wind_warning`` — ``wind_warning/<policy>`` when several policies are compared), ``timeline.txt``
(level changes per class) and ``levels.png`` (mean wind, gust and levels over time, one column
per policy).  A damaged bag is analysed on every message the reader can trust; the outputs
are written and what was lost (byte ranges, counts) is the result's ``error`` (INCOMPLETE in
the timeline).  A missing or empty bag raises ``BagError`` before anything is written.
"""

import dataclasses
import datetime
import math
import pathlib

import numpy as np

from cw_ros.bags.mcap_bulk import read_wind_samples
from cw_ros.bags.reader import (BagError, _metadata_count, bag_files, read_messages,
                                require_messages)
from cw_ros.bags.samples import decode_wind_samples
from cw_ros.bags.writer import BagWriter, qos
from cw_ros.batch.quiet import QuietRuns, emissions
from cw_ros.warning.chain import StatisticsSettings, build_monitor, build_scheduler
from cw_ros.messages import (LEVEL_NAMES, as_received, stamp_seconds, statistics_fields,
                             warning_fields)
from cw_ros.warning.site import load_site
from cw_ros.warning.skipping import SkippingMonitor
from cw_ros.warning.raw_table import risk_raw_table
from cw_ros.wind.batch_statistics import DIRECTION, MEAN, TI, RecordStatistics, all_accepted

HEARTBEAT_PERIOD = 1.0  # s, wind_warning's default heartbeat_period
WIND_SAMPLE = "cw_msgs/msg/WindSample"
MAX_BATCH_SAMPLES = 2_000_000   # one-pass statistics up to this many samples (~0.3 GB)


@dataclasses.dataclass
class Change:
    """One change of a class's level (or fail-safe flag) under one policy."""

    time: float
    vehicle_class: str
    level_from: int
    level_to: int
    fail_safe: bool
    mean_speed: float
    max_gust: float
    failure_probability: float
    reason: str


@dataclasses.dataclass
class AnalysisResult:
    """What ``analyze`` found; ``error`` is set when the bag was damaged (partial results)."""

    site_id: str
    policies: tuple
    samples: int = 0
    rejected: int = 0
    start: float = math.nan
    end: float = math.nan
    changes: dict = dataclasses.field(default_factory=dict)    # policy -> [Change]
    # policy -> class -> [(time, level, class fail-safe)] at every change of the class's state
    states: dict = dataclasses.field(default_factory=dict)
    series: dict = dataclasses.field(default_factory=dict)     # plot data
    error: str = ""
    outputs: dict = dataclasses.field(default_factory=dict)
    classes: tuple = ()
    recorded: int = 0     # warnings read from a recording (result_from_recording)
    wrong_type: dict = dataclasses.field(default_factory=dict)  # (topic, type) -> messages
    missing_surfaces: dict = dataclasses.field(default_factory=dict)  # class -> path
    # policy -> SkippingMonitor.counts (full and skipped engine evaluations; fast=True only)
    evaluations: dict = dataclasses.field(default_factory=dict)
    bulk_samples: int = 0   # samples applied in quiet stretches (cw_ros.batch.quiet)
    _previous: dict = dataclasses.field(default_factory=dict, repr=False)

    @classmethod
    def empty(cls, site_id, policies, classes):
        """A result to fill with :meth:`add_statistics` and :meth:`add_decision`."""
        result = cls(site_id, tuple(policies), changes={p: [] for p in policies})
        result.classes = tuple(classes)
        result.series = {"time": [], "mean_speed": [], "max_gust": [], "anemometer": [],
                         "levels": {p: {c: [] for c in classes} for p in policies},
                         "decision_time": {p: [] for p in policies}}
        result.states = {p: {c: [] for c in classes} for p in policies}
        result._previous = {p: None for p in policies}
        return result

    def add_statistics(self, time, mean_speed, max_gust, anemometer=""):
        """One statistics message (for the plot)."""
        self.series["anemometer"].append(anemometer)
        self.series["time"].append(time)
        self.series["mean_speed"].append(mean_speed)
        self.series["max_gust"].append(max_gust)
        if math.isnan(self.start):
            self.start = time
        self.end = max(time, self.end) if math.isfinite(self.end) else time

    def add_decision(self, policy, decision, time):
        """One published decision (an engine Decision or a received WindWarning)."""
        before = self._previous[policy]
        for v in decision.vehicles:
            old = None if before is None else next(
                (w for w in before.vehicles if w.vehicle_class == v.vehicle_class), None)
            old_level = 0 if old is None else old.level
            old_fail = False if old is None else before.fail_safe
            if old is None or old_level != v.level or old_fail != decision.fail_safe:
                self.changes[policy].append(Change(
                    time, v.vehicle_class, old_level, v.level, decision.fail_safe,
                    decision.mean_speed, decision.max_gust, v.failure_probability, v.reason))
            if v.vehicle_class in self.series["levels"][policy]:
                self.series["levels"][policy][v.vehicle_class].append(v.level)
                # the class's own state: (time, level, fail-safe), on every change of either
                own = getattr(v, "fail_safe", None)
                own = v.reason.startswith("FAIL-SAFE") if own is None else bool(own)
                states = self.states[policy][v.vehicle_class]
                if not states or states[-1][1:] != (v.level, own):
                    states.append((time, v.level, own))
        self.series["decision_time"][policy].append(time)
        self._previous[policy] = decision

    def first_reached(self, level, policy=None):
        """Class -> the time (s) it first stands at ``level`` or above after start-up.

        Counted once the class's start-up fail-safe is over: None where it never does in the
        record, the time the fail-safe ends where the class is already there then.  The time
        a storm raises each class, in its order.
        """
        policy = self.policies[0] if policy is None else policy
        out = {}
        for vehicle_class, states in self.states[policy].items():
            # a fail-safe raise (start-up or outage) is not the wind's
            out[vehicle_class] = next((t for t, lv, fail_safe in states
                                       if not fail_safe and lv >= level), None)
        return out

    def level_sequences(self, policy):
        """Class -> the sequence of levels it went through (starting level included)."""
        sequences = {}
        for change in self.changes[policy]:
            seq = sequences.setdefault(change.vehicle_class, [change.level_from])
            if change.level_to != seq[-1]:
                seq.append(change.level_to)
        return sequences


class _Timer:
    """A node timer on the recorded time axis, as rclpy runs it under ``use_sim_time``.

    Created before the first ``/clock`` (sim time 0), it is overdue when the replay's first
    clock arrives and fires at once, then at the multiples ``k * period`` (integer ``k``, so a
    jump over many periods lands on exactly the time the step-by-step timer would).
    """

    def __init__(self, period):
        self.period = period
        self.k = None          # index of the next firing; None: the overdue first one

    def next_due(self, now):
        """The time of the next firing if it is due by ``now``, else None."""
        if self.k is None:
            return now
        t = self.k * self.period
        return t if t <= now else None

    def fired(self, now):
        """The firing returned by :meth:`next_due` has been handled."""
        self.k = math.floor(now / self.period) + 1 if self.k is None else self.k + 1

    def skip_through(self, t):
        """Drop every firing at or before ``t`` (they are known to do nothing)."""
        k = max(self.k, math.floor(t / self.period))
        while k * self.period <= t:
            k += 1
        self.k = k

    def last_at_or_before(self, t):
        """The time of the last firing at or before ``t`` from the next one on (None: none)."""
        k = math.floor(t / self.period) + 1
        while k > self.k and k * self.period > t:
            k -= 1
        return k * self.period if k >= self.k and k * self.period <= t else None


def analyze(bag, site_file, policies=(None,), out=None, settings=StatisticsSettings(),
            surfaces_dir=None, heartbeat_period=HEARTBEAT_PERIOD, plot=True, fast=True,
            skip_repeats=None, batch_statistics=None, bulk=None):
    """Analyse ``bag`` for the site in ``site_file`` under each policy; see the module docstring.

    Parameters
    ----------
    bag : path
        rosbag2 folder, ``.mcap`` or ``.db3`` with ``cw_msgs/WindSample`` on the site's topics.
    site_file : path or Site
        Site YAML file, or a validated site (e.g. with a ``--hold-time`` override).
    policies : sequence of str or None
        Policy names (None: the site's policy).
    out : path, optional
        Output folder; nothing is written when None.
    settings : StatisticsSettings
        ``wind_stats`` parameters (defaults: the node's).
    surfaces_dir : path, optional
        Replaces the site file's surface folder.
    heartbeat_period : float
        ``wind_warning``'s heartbeat period, s.
    plot : bool
        Write ``levels.png``.
    fast : bool
        Skip the timer firings that are known to change nothing (module docstring) and the
        engine evaluations that repeat the last state (``cw_ros.warning.skipping``); False
        runs every tick and heartbeat of the node timers and evaluates the engine on every
        snapshot, for the tests that show both give the same decisions.
    skip_repeats : bool, optional
        Skip the engine evaluations that repeat the last state (default: ``fast``); False
        with ``fast=True`` is the timer jumps alone (the implementation before the skips),
        the reference the skipping monitor is tested against.
    batch_statistics : bool, optional
        Compute each anemometer's statistics in one pass over its record
        (:mod:`cw_ros.wind.batch_statistics`, bit-identical snapshots) instead of sample by
        sample (default: ``fast``).  Only for an intact bag whose every sample the nodes would
        accept; otherwise, and with False, the streaming ``RollingWindStatistics``.
    bulk : bool, optional
        Apply the quiet stretches of the record in bulk (:mod:`cw_ros.batch.quiet`; default:
        ``fast``), their statistics messages written in bulk too.  Only with the one-pass
        statistics and every policy with a raw table (risk); otherwise sample by sample.

    Returns
    -------
    AnalysisResult
    """
    # a missing or empty bag: BagError before any output is written; an MCAP bag whose files
    # are there is proved to hold messages by the bulk read below, or else checked here
    one_pass = fast if batch_statistics is None else batch_statistics
    layout = _mcap_layout(bag) if one_pass else None
    if layout is None:
        require_messages(bag)
    site = site_file if hasattr(site_file, "anemometers") else load_site(site_file)
    by_topic = {_norm(a.topic): a.id for a in site.anemometers}
    records = _bulk_records(layout, by_topic) if layout is not None else None
    if one_pass and records is None:
        require_messages(bag)
    monitors = {}
    for policy in policies:
        _, monitor = build_monitor(site, policy=policy, surfaces_dir=surfaces_dir)
        if fast if skip_repeats is None else skip_repeats:
            # the same engine, its evaluations that repeat the state skipped (exact)
            missing = monitor.missing_surfaces
            monitor = SkippingMonitor(monitor.engine, monitor.stale_after)
            monitor.missing_surfaces = missing
        monitors[monitor.engine.policy_name] = monitor
    names = tuple(monitors)
    result = AnalysisResult.empty(site.site_id, names, site.class_names)
    for monitor in monitors.values():
        result.missing_surfaces.update(monitor.missing_surfaces)
    scheduler = build_scheduler(site, settings)
    writer = None
    if out is not None:
        out = pathlib.Path(out)
        out.mkdir(parents=True, exist_ok=True)
        writer = BagWriter(out / "analysis", overwrite=True)
        writer.add_topic("/wind_statistics", "cw_msgs/msg/WindStatistics", qos(depth=200))
        for p in names:
            writer.add_topic(_warning_topic(p, names), "cw_msgs/msg/WindWarning",
                             qos(transient_local=True, depth=1))
    tick, heartbeat = _Timer(settings.publish_period), _Timer(heartbeat_period)

    def record(policy, decision, time, log_ns):
        if writer is not None:
            writer.write(_warning_topic(policy, names), "cw_msgs/msg/WindWarning", log_ns,
                         warning_fields(site.site_id, decision, time))
        result.add_decision(policy, decision, time)

    def deliver(emitted, log_ns):
        for anemometer_id, time, snapshot in emitted:
            received = as_received(snapshot, time)
            if writer is not None:
                writer.write("/wind_statistics", "cw_msgs/msg/WindStatistics", log_ns,
                             statistics_fields(site.site_id, anemometer_id, snapshot, time))
            result.add_statistics(received.stamp, received.mean_speed, received.max_gust,
                                  anemometer_id)
            row = getattr(scheduler.statistics[anemometer_id], "last_row", None)
            for p, monitor in monitors.items():
                if row is not None and isinstance(monitor, SkippingMonitor):
                    monitor.set_row(anemometer_id, received, row)
                decision, changed = monitor.on_snapshot(anemometer_id, received, received.stamp)
                if changed:
                    record(p, decision, received.stamp, log_ns)

    def run_ticks(now, log_ns):
        while (t := tick.next_due(now)) is not None:
            if fast and tick.k is not None:
                quiet = scheduler.quiet_until()
                if quiet >= t:                       # nothing silent: ticks do nothing
                    tick.skip_through(min(quiet, now))
                    continue
                # only STALE repeats, which no monitor evaluates before its deadline
                deadline = min(m.deadline for m in monitors.values())
                limit = min(now, scheduler.repeats_until(t),
                            math.nextafter(deadline, -math.inf))
                last = tick.last_at_or_before(limit) if limit > t else None
                if last is not None and last > t:
                    tick.skip_through(last)
                    deliver(scheduler.repeat_silent(last), log_ns)
                    continue
            deliver(scheduler.tick(t), log_ns)
            tick.fired(t)

    def run_heartbeats(now, log_ns):
        while (t := heartbeat.next_due(now)) is not None:
            if fast and heartbeat.k is not None:
                quiet = min(m.quiet_until() for m in monitors.values())
                if quiet >= t:
                    heartbeat.skip_through(min(quiet, now))
                    continue
            for p, monitor in monitors.items():
                decision, changed = monitor.on_heartbeat(t)
                if changed:
                    record(p, decision, t, log_ns)
            heartbeat.fired(t)

    def run_timers(now, log_ns):
        run_ticks(now, log_ns)
        run_heartbeats(now, log_ns)

    def add_sample(anemometer_id, now, log_time, stamp, speed, direction, gust, frame_id):
        run_timers(now, log_time)
        accepted, emitted = scheduler.add_sample(anemometer_id, stamp, speed, direction, gust,
                                                 now=now, frame_id=frame_id)
        result.samples += 1
        result.rejected += not accepted
        result.start = now if math.isnan(result.start) else result.start
        result.end = now
        deliver(emitted, log_time)

    try:
        rows = None
        if one_pass:
            rows = _batch_records(bag, by_topic, scheduler, weibull=writer is not None,
                                  bulk=records)
        if rows is not None:
            _raw_tables(site, scheduler, monitors.values())
            # every record all accepted: the statistics are the one-pass arrays (exact), the
            # timers, the scheduler and the monitors run as below on their snapshots
            order, local, log_times, columns = rows
            ids = [a.id for a in site.anemometers]

            def exact(i):
                a = ids[order[i]]
                logs, t, u, d, g = columns[a]
                j = local[i]
                add_sample(a, logs[j] * 1e-9, logs[j], t[j], u[j], d[j], g[j], None)

            quiet = _quiet_runs(site, scheduler, monitors.values(), tick, heartbeat, result,
                                rows, writer) if (fast if bulk is None else bulk) else None
            if quiet is not None:
                quiet.run(exact)
                result.bulk_samples = quiet.bulk_samples
            else:
                for i in range(len(order)):
                    exact(i)
            rows = ()
        for message in read_messages(bag, topics=None) if rows is None else ():
            anemometer_id = by_topic.get(_norm(message.topic))
            if anemometer_id is None:
                continue
            if message.msgtype != WIND_SAMPLE:   # a miswired topic: counted, named below
                key = (_norm(message.topic), message.msgtype)
                result.wrong_type[key] = result.wrong_type.get(key, 0) + 1
                continue
            sample = message.message
            add_sample(anemometer_id, message.log_time * 1e-9, message.log_time,
                       stamp_seconds(sample.header.stamp), float(sample.speed),
                       float(sample.direction), float(sample.gust), sample.header.frame_id)
    except BagError as exc:
        result.error = str(exc)
    finally:
        if not result.error and result.samples == 0:
            wrong = "; ".join(f"{t} carries {m} ({n} messages)"
                              for (t, m), n in result.wrong_type.items())
            result.error = (f"{bag}: no {WIND_SAMPLE} on any of the site's anemometer topics "
                            f"({', '.join(sorted(by_topic))})" + (f": {wrong}" if wrong else
                                                                   ": none is in the bag"))
        if writer is not None:
            writer.close()
            result.outputs["bag"] = writer.path
        result.evaluations = {p: m.counts for p, m in monitors.items()
                              if isinstance(m, SkippingMonitor)}
    if out is not None:
        result.outputs["timeline"] = write_timeline(result, out / "timeline.txt")
        if plot:
            from cw_ros.batch.plot import plot_levels
            result.outputs["plot"] = plot_levels(result, site.class_names, out / "levels.png")
    return result


def _batch_records(bag, by_topic, scheduler, weibull, bulk=None):
    """The site's samples as ``(anemometer, log_time, t, u, d, g)`` rows in file order, or None.

    With the rows, the scheduler's statistics are replaced by one-pass
    :class:`~cw_ros.wind.batch_statistics.RecordStatistics` of the same settings.

    None (and the scheduler untouched) unless the bag reads without damage, every message on
    the site's topics is a WindSample of its anemometer's frame_id and every sample would be
    accepted at the log time it arrives: then the streaming path must count what it rejects,
    as the nodes do.  Bags of more than ``MAX_BATCH_SAMPLES`` site samples stream too (the
    arrays hold about 110 bytes per sample, the raw messages their size).  ``bulk``: the
    bag's :func:`_bulk_records` (None: the scanner reads it).
    """
    records, order = bulk, None
    if records is None:
        records, order = _scanned_records(bag, by_topic)
        if records is None:
            return None
    else:
        records, order = records
    replacements, columns = {}, {}
    for anemometer_id, (log_times, *decoded) in records.items():
        like = scheduler.statistics[anemometer_id]
        now = np.asarray(log_times, dtype=np.int64) * 1e-9
        if not all_accepted(*decoded, now=now, future_tolerance=like.future_tolerance,
                            max_speed=like.max_speed):
            return None
        replacements[anemometer_id] = RecordStatistics(like, *decoded, weibull=weibull)
        columns[anemometer_id] = tuple(np.asarray(x).tolist() for x in (log_times, *decoded))
    scheduler.statistics.update(replacements)
    index = {a: k for k, a in enumerate(scheduler.statistics)}
    codes = order(index)
    local = np.zeros(codes.size, dtype=np.int64)
    all_logs = np.zeros(codes.size, dtype=np.int64)
    for a, (logs, *_) in columns.items():
        pos = np.flatnonzero(codes == index[a])
        local[pos] = np.arange(pos.size)
        all_logs[pos] = logs
    return codes, local, all_logs, columns


def _mcap_layout(bag):
    """``(files, metadata count)`` of an MCAP bag whose every file is there and not empty."""
    try:
        storage, files = bag_files(bag)
    except BagError:
        return None
    if storage != "mcap" or not all(f.is_file() and f.stat().st_size > 0 for f in files):
        return None
    return files, _metadata_count(bag)


def _bulk_records(layout, by_topic):
    """``(records, order)`` of an intact MCAP bag read in bulk (:mod:`cw_ros.bags.mcap_bulk`).

    ``layout``: the bag's :func:`_mcap_layout`.

    ``records``: anemometer -> ``(log_times, t, speed, direction, gust)`` arrays;
    ``order(index)``: each sample's code under ``index`` (anemometer -> code) in file order.
    None where the bulk reader does not vouch for the bag (the scanner reads it then).
    """
    files, count = layout
    found = read_wind_samples(files, dict(by_topic), metadata_count=count)
    if found is None:
        return None
    codes, columns = found
    if codes.size == 0 or codes.size > MAX_BATCH_SAMPLES:
        return None
    names = list(by_topic)
    records = {}
    for topic, value in columns.items():
        if value[0].size:
            if by_topic[topic] in records:
                return None     # two topics of one anemometer: the scanner's path merges them
            records[by_topic[topic]] = value
    ids = np.array([by_topic[t] for t in names], dtype=object)

    def order(index):
        return np.array([index[a] for a in ids], dtype=np.int64)[codes]
    return records, order


def _scanned_records(bag, by_topic):
    """``(records, order)`` as :func:`_bulk_records`, through the damage-tolerant scanner."""
    raws, order = {}, []
    try:
        for message in read_messages(bag, topics=None, deserialize=False):
            anemometer_id = by_topic.get(_norm(message.topic))
            if anemometer_id is None:
                continue
            if message.msgtype != WIND_SAMPLE or len(order) >= MAX_BATCH_SAMPLES:
                return None, None
            data, log_times = raws.setdefault(anemometer_id, ([], []))
            data.append(message.message)
            log_times.append(message.log_time)
            order.append(anemometer_id)
    except BagError:
        return None, None  # damage: the streaming path reports it (and what decodes) exactly
    records = {}
    for anemometer_id, (data, log_times) in raws.items():
        decoded = decode_wind_samples(data, anemometer_id)
        if decoded is None:
            return None, None
        records[anemometer_id] = (np.asarray(log_times, dtype=np.int64), *decoded)

    def codes(index):
        return np.array([index[a] for a in order], dtype=np.int64)
    return records, codes


def _quiet_runs(site, scheduler, monitors, tick, heartbeat, result, rows, writer=None):
    """A :class:`~cw_ros.batch.quiet.QuietRuns` over the records, or None where it does not apply.

    It does not apply where some monitor lacks a raw table for an anemometer (a policy other
    than risk, a site with sections).  ``writer``: the analysis bag (None: nothing written).
    """
    monitors = list(monitors)
    for m in monitors:
        if not (isinstance(m, SkippingMonitor) and m.enabled):
            return None
        for a in site.anemometers:
            entry = m._tables.get(a.id)
            if entry is None or entry[1] != m.engine.road_condition or \
                    set(entry[0].certain) != set(site.class_names):
                return None
    if [a.id for a in site.anemometers] != list(scheduler.statistics) or any(
            not isinstance(s, RecordStatistics) for s in scheduler.statistics.values()):
        return None
    order, local, log_times, _ = rows
    return QuietRuns(site, scheduler, monitors, tick, heartbeat, result, order, local,
                     log_times, writer)


def _raw_tables(site, scheduler, monitors):
    """Give each skipping monitor the policy's raw levels of every record's snapshots.

    The rows are the one-pass statistics after each sample, rounded to float32 as
    :func:`~cw_ros.messages.as_received` rounds them (the values the monitor decides on).
    """
    for monitor in monitors:
        if not (isinstance(monitor, SkippingMonitor) and monitor.enabled):
            continue
        engine = monitor.engine
        for a in site.anemometers:
            stats = scheduler.statistics.get(a.id)
            if not isinstance(stats, RecordStatistics):
                continue
            rows = stats.rows().astype(np.float32).astype(float)
            # only the rows that become snapshots (the sample before each boundary crossing)
            emit = emissions(stats._t, scheduler.period)[0]
            table = risk_raw_table(engine.policy, site, engine.surfaces, engine.road_condition,
                                   a, rows[:, MEAN], rows[:, TI], rows[:, DIRECTION],
                                   rows=np.flatnonzero(emit) - 1)
            if table is not None:
                monitor.set_table(a.id, table, engine.road_condition)


def result_from_recording(bag, warning_topic="/wind_warning",
                          statistics_topic="/wind_statistics"):
    """Rebuild an :class:`AnalysisResult` from warnings recorded off the live graph.

    ``make demo`` records what the live nodes publish and prints it with the same timeline and
    plot as the batch analysis.  Heartbeats repeat the current state; only changes are kept.
    """
    result = None
    error = ""
    early = []  # statistics before the first warning
    try:
        for m in read_messages(bag, topics=[warning_topic, statistics_topic]):
            msg = m.message
            time = stamp_seconds(msg.header.stamp)
            if m.topic == statistics_topic:
                values = (time, msg.mean_speed, msg.max_gust, msg.header.frame_id)
                if result is None:
                    early.append(values)
                else:
                    result.add_statistics(*values)
                continue
            if result is None:
                result = AnalysisResult.empty(msg.site_id, (msg.policy,),
                                              [v.vehicle_class for v in msg.vehicles])
                for values in early:
                    result.add_statistics(*values)
            result.recorded += 1
            previous = result._previous[msg.policy] if msg.policy in result.policies else None
            if previous is None or _state(previous) != _state(msg):
                result.add_decision(result.policies[0], msg, time)
            result.end = max(time, result.end) if math.isfinite(result.end) else time
    except BagError as exc:
        error = str(exc)
    if result is None:
        raise BagError(f"{bag}: no {warning_topic} messages recorded" + (f" ({error})"
                                                                         if error else ""))
    result.error = error
    return result


def _state(warning):
    return (warning.fail_safe, tuple((v.vehicle_class, v.level) for v in warning.vehicles))


def format_timeline(result):
    """The level changes per policy as a plain-text table."""
    what = (f"{result.recorded} warnings recorded off the live graph" if result.recorded else
            f"{result.samples} samples ({result.rejected} rejected)")
    lines = [f"site {result.site_id}: {what}, {_utc(result.start)} .. {_utc(result.end)}"]
    if result.error:
        lines.append(f"INCOMPLETE: {result.error}")
    for name, path in result.missing_surfaces.items():
        lines.append(f"WARNING: class {name}: surface file {path} not found: fail-safe")
    for (topic, msgtype), n in result.wrong_type.items():
        lines.append(f"WARNING: {topic} carries {msgtype}, not {WIND_SAMPLE}: {n} messages "
                     "ignored")
    for policy in result.policies:
        lines += ["", f"policy {policy}",
                  f"{'time (UTC)':<20} {'t+ (min)':>8}  {'class':<18} {'level':<23} "
                  f"{'u0 m/s':>6} {'gust':>6} {'P_G':>9}  reason"]
        for c in result.changes[policy]:
            if c.level_from == c.level_to:  # only the fail-safe flag changed
                level = f"{LEVEL_NAMES[c.level_to]} " + ("fail-safe" if c.fail_safe
                                                        else "fail-safe over")
            else:
                level = f"{LEVEL_NAMES[c.level_from]}->{LEVEL_NAMES[c.level_to]}"
                level += " fail-safe" if c.fail_safe else ""
            lines.append(
                f"{_utc(c.time):<20} {max(c.time - result.start, 0.0) / 60:8.1f}  "
                f"{c.vehicle_class:<18} "
                f"{level:<23} {c.mean_speed:6.1f} {c.max_gust:6.1f} "
                f"{c.failure_probability:9.2e}  {c.reason}")
        lines.append("level sequences: " + "; ".join(
            f"{k}: {' -> '.join(LEVEL_NAMES[x] for x in v)}"
            for k, v in result.level_sequences(policy).items()))
    return "\n".join(lines) + "\n"


def write_timeline(result, path):
    """Write :func:`format_timeline` atomically; return the path."""
    path = pathlib.Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(format_timeline(result))
    tmp.replace(path)
    return path


def _warning_topic(policy, names):
    return "/wind_warning" if len(names) == 1 else f"/wind_warning/{policy}"


def _norm(topic):
    return "/" + topic.lstrip("/")


def _utc(seconds):
    if not math.isfinite(seconds):
        return "-"
    return datetime.datetime.fromtimestamp(seconds, datetime.timezone.utc).strftime(
        "%Y-%m-%d %H:%M:%S")
