"""``wind_stats``: anemometer samples in, rolling wind statistics and diagnostics out.

Subscribes to each anemometer's ``cw_msgs/WindSample`` topic of the site file (sensor-data
QoS), keeps a :class:`cw_ros.wind.statistics.RollingWindStatistics` per anemometer and
publishes ``cw_msgs/WindStatistics`` (reliable) each ``publish_period`` of sample time, plus
``diagnostic_msgs/DiagnosticArray`` (rate, staleness and rejections per sensor) on the node
clock, so a replay under ``use_sim_time`` behaves like live data.  A bad sample is rejected and
counted, never fatal.

A managed (lifecycle) node (``cw_ros.nodes.lifecycle``): ``configure`` reads the parameters,
loads and validates the site file and creates the publishers; ``activate`` subscribes to the
anemometers and starts the timers.  A bad site file or parameter leaves it unconfigured with
the reason logged (``exit_on_error:=true``: exit status 2).
"""

import collections
import math
import statistics

from cw_msgs.msg import WindSample, WindStatistics
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.event_handler import SubscriptionEventCallbacks

from cw_ros.messages import stamp_seconds
from cw_ros.nodes.lifecycle import ManagedNode
from cw_ros.nodes.safety_timers import SafetyTimer
from cw_ros.nodes.common import (SENSOR_QOS, STATISTICS_QOS, StartupError, clock_seconds,
                                 declare, resolve_config_path, seconds_to_stamp, spin_node,
                                 statistics_message)
from cw_ros.warning.chain import StatisticsSettings, build_scheduler
from cw_ros.warning.site import SiteConfigError, load_site
from cw_ros.wind import weibull
from cw_ros.wind.statistics import QUALITY_OK, QUALITY_STALE


class WindStatsNode(ManagedNode):
    """Rolling statistics per anemometer of one site."""

    def __init__(self, name="wind_stats", **kwargs):
        super().__init__(name, **kwargs)
        self.local_listeners = []  # callables taking each published message (bringup)

    def configure(self):
        """Parameters, the site file, the publishers (lifecycle ``configure``)."""
        default = StatisticsSettings()
        site_file = declare(self, "site_file", "", "Site YAML file (config/sites/*.yaml).")
        self.period = declare(self, "publish_period", default.publish_period,
                              "Statistics publication period, s of sample time.",
                              low=0.05, high=600.0)
        window = declare(self, "window", default.window,
                         "Averaging window of mean, std, gust and direction, s (10-min mean).",
                         low=10.0, high=86400.0)
        weibull_window = declare(self, "weibull_window", default.weibull_window,
                                 "Window of the Weibull fit, s (default 24 h).",
                                 low=600.0, high=30 * 86400.0)
        gust_window = declare(self, "gust_window", default.gust_window,
                              "Moving-mean duration of the peak gust of raw sensors, s (WMO: 3 s).",
                              low=0.25, high=60.0)
        stale_after = declare(self, "stale_after", default.stale_after,
                              "Quality STALE after this many s without a sample; 0: the site "
                              "file's value.", low=0.0, high=86400.0)
        future_tolerance = declare(self, "future_tolerance", default.future_tolerance,
                                   "Samples stamped more than this many s after the node clock "
                                   "are rejected.", low=0.0, high=3600.0)
        self.topic = declare(self, "statistics_topic", "wind_statistics",
                             "Topic of the cw_msgs/WindStatistics output.")
        diagnostics_period = declare(self, "diagnostics_period", 1.0,
                                     "Diagnostics publication period, s of node-clock time.",
                                     low=0.1, high=60.0)
        self.require_valid_parameters()
        if not site_file:
            raise StartupError("wind_stats: parameter site_file is required (a site YAML file)")
        try:
            self.site = load_site(resolve_config_path(site_file))
            self.scheduler = build_scheduler(self.site, StatisticsSettings(
                self.period, window, weibull_window, gust_window, stale_after,
                future_tolerance))
        except (SiteConfigError, OSError, ValueError) as exc:
            raise StartupError(f"wind_stats: {exc}") from exc
        weibull.warm_up()   # the compiled fit now, not in the first minute of samples
        stats = self.scheduler.statistics
        self.publisher = self.create_lifecycle_publisher(WindStatistics, self.topic,
                                                         STATISTICS_QOS)
        self.resolved_topic = self.resolve_topic_name(self.topic)
        self.diagnostics = self.create_lifecycle_publisher(DiagnosticArray, "/diagnostics", 10)
        self._accepted_since = dict.fromkeys(stats, 0)
        self._errors = 0
        # samples that never arrived: gaps in a sensor's stamps beyond its typical interval
        # (history overflow in a burst, transport, the sensor itself), transport losses the
        # middleware reports, and publishers of another message type on the topic
        self.missing = dict.fromkeys(stats, 0)
        self.received = dict.fromkeys(stats, 0)
        self.lost_in_transport = dict.fromkeys(stats, 0)
        self.wrong_type = dict.fromkeys(stats, 0)
        self._missing_reported = dict.fromkeys(stats, 0)
        self._intervals = {a: collections.deque(maxlen=64) for a in stats}
        self._diag_period = diagnostics_period
        self._last_diag = None
        self.get_logger().info(
            f"site {self.site.site_id}: {len(stats)} anemometer(s) "
            f"{', '.join(a.topic for a in self.site.anemometers)} -> {self.topic}")

    def activate(self):
        """Subscribe to the anemometers, start the timers (lifecycle ``activate``)."""
        for anemometer in self.site.anemometers:
            events = SubscriptionEventCallbacks(
                message_lost=lambda info, a=anemometer.id: self._lost(a, info))
            self.create_subscription(
                WindSample, anemometer.topic,
                lambda msg, a=anemometer.id: self.on_sample(a, msg), SENSOR_QOS,
                event_callbacks=events)
        # not held back by a flood of samples (cw_ros.nodes.safety_timers): a silent sensor
        # turns STALE on time while another one babbles
        SafetyTimer(self, self.period, self.on_tick)
        SafetyTimer(self, self._diag_period, self.on_diagnostics)

    def on_sample(self, anemometer_id, msg):
        """One WindSample: update the statistics, publish snapshots whose boundary passed."""
        stats = self.scheduler.statistics[anemometer_id]
        previous = stats.stamp
        try:
            accepted, emitted = self.scheduler.add_sample(
                anemometer_id, stamp_seconds(msg.header.stamp), msg.speed, msg.direction,
                msg.gust, now=clock_seconds(self), frame_id=msg.header.frame_id)
        except Exception as exc:  # never die on a message: count it and go on
            self._errors += 1
            self.get_logger().error(f"{anemometer_id}: sample not processed: {exc!r}",
                                    throttle_duration_sec=5.0)
            return
        if accepted:
            self._accepted_since[anemometer_id] += 1
            self.received[anemometer_id] += 1
            gap = stats.stamp - previous
            recent = self._intervals[anemometer_id]
            # the median only when the gap could exceed 1.5 x the median: the median is never
            # below the smallest interval, so a gap within 1.5 x that cannot count (the same
            # counts, without a sort of 64 intervals on every one of 1000 samples/s)
            if len(recent) >= 8 and gap > 1.5 * min(recent):
                typical = self._typical_interval(anemometer_id)
                if typical > 0 and gap > 1.5 * typical:
                    self.missing[anemometer_id] += int(round(gap / typical)) - 1
            if gap > 0:     # the median shrugs off a gap and follows a real change of rate
                self._intervals[anemometer_id].append(gap)
        else:
            self.get_logger().warn(
                f"{anemometer_id}: sample rejected: "
                f"{self.scheduler.statistics[anemometer_id].last_rejection}",
                throttle_duration_sec=5.0)
        self._publish(emitted)

    def _typical_interval(self, anemometer_id):
        """Median of the sensor's last 64 sample intervals, s; NaN before 8 of them."""
        recent = self._intervals[anemometer_id]
        return statistics.median(recent) if len(recent) >= 8 else math.nan

    def _lost(self, anemometer_id, info):
        self.lost_in_transport[anemometer_id] = int(info.total_count)
        self.get_logger().warn(f"{anemometer_id}: {info.total_count_change} sample(s) lost in "
                               "transport", throttle_duration_sec=5.0)

    def _check_types(self):
        """Count publishers of another message type on each anemometer topic.

        From the ROS graph: Fast DDS reports no incompatible-type event for them.
        """
        for anemometer in self.site.anemometers:
            others = [info.topic_type for info in
                      self.get_publishers_info_by_topic(anemometer.topic)
                      if info.topic_type != "cw_msgs/msg/WindSample"]
            if others and not self.wrong_type[anemometer.id]:
                self.get_logger().error(
                    f"{anemometer.id}: {anemometer.topic} has {len(others)} publisher(s) of "
                    f"{', '.join(sorted(set(others)))}, not cw_msgs/msg/WindSample (miswired?)")
            self.wrong_type[anemometer.id] = len(others)

    def on_tick(self):
        """Clock tick: snapshots of silent anemometers (they turn STALE)."""
        self._publish(self.scheduler.tick(clock_seconds(self)))

    def _publish(self, emitted):
        for anemometer_id, time, snapshot in emitted:
            msg = statistics_message(self.site.site_id, anemometer_id, snapshot, time)
            # the local listeners first (bringup's wind_warning): the decision the signs act on
            # does not wait for the DDS write of the statistics (same message, same order)
            for listener in self.local_listeners:
                listener(msg)
            self.publisher.publish(msg)

    def on_diagnostics(self):
        """Rate, age and rejections of every sensor."""
        now = clock_seconds(self)
        elapsed = self._diag_period if self._last_diag is None else max(now - self._last_diag,
                                                                       1e-9)
        self._last_diag = now
        self._check_types()
        array = DiagnosticArray()
        seconds_to_stamp(array.header.stamp, now)
        for anemometer_id, stats in self.scheduler.statistics.items():
            quality = stats.quality(now)
            age = now - stats.stamp if math.isfinite(stats.stamp) else math.inf
            status = DiagnosticStatus()
            status.name = f"wind_stats: {anemometer_id}"
            status.hardware_id = anemometer_id
            status.level = {QUALITY_OK: DiagnosticStatus.OK,
                            QUALITY_STALE: DiagnosticStatus.STALE}.get(quality,
                                                                      DiagnosticStatus.WARN)
            status.message = {QUALITY_OK: "ok", QUALITY_STALE: "stale"}.get(quality, "degraded")
            rate = self._accepted_since[anemometer_id] / elapsed
            self._accepted_since[anemometer_id] = 0
            typical = self._typical_interval(anemometer_id)
            new_missing = self.missing[anemometer_id] - self._missing_reported[anemometer_id]
            self._missing_reported[anemometer_id] = self.missing[anemometer_id]
            if quality != QUALITY_STALE and new_missing:
                status.level = DiagnosticStatus.WARN
                status.message = f"{new_missing} samples missing since the last report"
            if self.wrong_type[anemometer_id]:   # said whatever the level (often STALE then)
                if status.level == DiagnosticStatus.OK:
                    status.level = DiagnosticStatus.WARN
                status.message += "; another message type on the topic"
            values = {"rate_hz": f"{rate:.3f}", "age_s": f"{age:.3f}",
                      "expected_rate_hz": f"{1.0 / typical:.3f}" if typical > 0 else "nan",
                      "accepted_samples": str(self.received[anemometer_id]),
                      "missing_samples": str(self.missing[anemometer_id]),
                      "lost_in_transport": str(self.lost_in_transport[anemometer_id]),
                      "wrong_type_publishers": str(self.wrong_type[anemometer_id]),
                      "rejected": str(stats.rejected_count),
                      "last_rejection": stats.last_rejection,
                      "processing_errors": str(self._errors)}
            values.update({f"rejected_{k}": str(v) for k, v in stats.rejection_counts.items()})
            status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
            array.status.append(status)
        self.diagnostics.publish(array)


def main(args=None):
    """Run ``wind_stats``."""
    return spin_node(WindStatsNode, args, events=True)


if __name__ == "__main__":
    raise SystemExit(main())
