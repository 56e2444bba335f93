"""``wind_warning``: rolling wind statistics in, warning levels per vehicle class out.

Subscribes to ``cw_msgs/WindStatistics``, runs the decision engine of ``cw_ros.warning`` with
the site file and the failure-probability surfaces, and publishes ``cw_msgs/WindWarning``
(reliable, TRANSIENT_LOCAL, depth 1: the topic is state) on every change and as a heartbeat,
plus diagnostics.  The road condition can change at run time on a ``std_msgs/String`` topic.
A site file or surface that cannot be used leaves the node unconfigured with a message naming
the problem (``exit_on_error:=true``: exit status 2); a bad message at run time is counted and
never fatal.

A managed (lifecycle) node (``cw_ros.nodes.lifecycle``): ``configure`` reads the parameters,
loads and validates the site file and the surfaces, opens the audit log and creates the
publishers; ``activate`` subscribes and starts the heartbeat; ``cleanup`` closes the audit
log.  While inactive the last warning stays in the TRANSIENT_LOCAL history of the topic (with
its stamp); ``cleanup`` removes the publisher and with it that history.
"""

from cw_msgs.msg import SurfaceUpdate, WindStatistics, WindWarning
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from std_msgs.msg import String

from cw_ros.nodes.common import (CONDITION_QOS, STATISTICS_QOS, SURFACE_UPDATE_QOS, WARNING_QOS,
                                 StartupError,
                                 clock_seconds, declare, seconds_to_stamp, warning_message,
                                 resolve_config_path, spin_node)
from cw_ros.messages import LEVEL_NAMES, snapshot_from_statistics
from cw_ros.nodes.lifecycle import ManagedNode
from cw_ros.nodes.safety_timers import SafetyTimer
from cw_ros.warning.chain import build_monitor
from cw_ros.warning.surface_reload import SurfaceReloader
from cw_ros.wind.statistics import WindSnapshot


class WindWarningNode(ManagedNode):
    """Decision engine of one site on a ROS graph."""

    def __init__(self, name="wind_warning", statistics_source=None, **kwargs):
        """A lifecycle node in unconfigured; ``configure`` and ``activate`` do the rest.

        ``statistics_source``: a ``WindStatsNode`` of the same process (``bringup``) whose
        statistics are taken directly, without the DDS hop, when it is configured at this
        node's activation and publishes on this node's statistics topic; the topic itself is
        still published for every other subscriber.
        """
        super().__init__(name, **kwargs)
        self.statistics_source = statistics_source
        self.audit = None

    def configure(self):
        """Parameters, site file, surfaces, audit log, publishers (lifecycle ``configure``)."""
        site_file = declare(self, "site_file", "", "Site YAML file (config/sites/*.yaml).")
        policy = declare(self, "policy", "",
                         "Decision policy: risk, baker, us_three_level, wyoming, great_belt, "
                         "jr_east; empty: the site file's policy.")
        surfaces_dir = declare(self, "surfaces_dir", "",
                               "Folder of the <class>.npz surfaces; empty: as the site file says.")
        statistics_topic = declare(self, "statistics_topic", "wind_statistics",
                                   "Topic of the cw_msgs/WindStatistics input.")
        warning_topic = declare(self, "warning_topic", "wind_warning",
                                "Topic of the cw_msgs/WindWarning output (TRANSIENT_LOCAL).")
        condition_topic = declare(self, "road_condition_topic", "road_condition",
                                  "std_msgs/String topic that changes the road condition at run "
                                  "time (e.g. dry, wet).")
        heartbeat = declare(self, "heartbeat_period", 1.0,
                            "Republish the current warning this often, s of node-clock time.",
                            low=0.05, high=600.0)
        self.audit_dir = declare(self, "audit_log_dir", "",
                                 "Folder of the rotating MCAP audit log of every decision; "
                                 "empty: no audit log.")
        self.audit_max_bytes = declare(self, "audit_log_max_bytes", 64 * 1024 * 1024,
                                       "Size at which the audit log rotates to a new file, bytes.",
                                       low=64 * 1024, high=2**40)
        updates_topic = declare(self, "surface_updates_topic", "/crosswind/surface_updates",
                                "cw_msgs/SurfaceUpdate topic announcing regenerated surfaces; "
                                "a valid one replaces the class's surface at once.")
        self.require_valid_parameters()
        if not site_file:
            raise StartupError("wind_warning: parameter site_file is required (a site YAML file)")
        try:
            self.site, self.monitor = build_monitor(
                resolve_config_path(site_file), policy=policy or None,
                surfaces_dir=resolve_config_path(surfaces_dir) if surfaces_dir else None)
        except (ValueError, OSError) as exc:  # SiteConfigError, SurfaceError, unknown policy
            raise StartupError(f"wind_warning: {exc}") from exc
        self.audit = None
        if self.audit_dir:
            from cw_ros.bags.audit import AuditLog
            try:
                self.audit = AuditLog(self.audit_dir, self.audit_max_bytes, site=self.site)
            except OSError as exc:  # not creatable, not a folder, no permission
                raise StartupError(f"wind_warning: audit_log_dir {self.audit_dir!r}: cannot be "
                                   f"created or written: {exc}") from exc
        self._audit_lost_reported = 0
        self.publisher = self.create_lifecycle_publisher(WindWarning, warning_topic, WARNING_QOS)
        self.diagnostics = self.create_lifecycle_publisher(DiagnosticArray, "/diagnostics", 10)
        self._topics = (statistics_topic, condition_topic, heartbeat, updates_topic)
        # live reload of regenerated surfaces (surface_generator's announcements)
        self.reloader = SurfaceReloader(self.site, self.monitor)
        self._surface_refused = False
        self.rejected = 0
        self.last_rejection = ""
        self.published = 0
        self.get_logger().info(
            f"site {self.site.site_id}: policy {self.monitor.engine.policy_name}, "
            f"{statistics_topic} -> {warning_topic}")
        for name, path in self.monitor.missing_surfaces.items():
            self.get_logger().error(
                f"class {name}: surface file {path} not found: the class is FAIL-SAFE "
                f"(held at least at {LEVEL_NAMES[self.site.fail_safe_level]}) until it is provided")

    def activate(self):
        """Subscribe to the statistics and road condition, start the heartbeat."""
        statistics_topic, condition_topic, heartbeat, updates_topic = self._topics
        topic = self.resolve_topic_name(statistics_topic)
        source = self.statistics_source
        if source is not None and getattr(source, "resolved_topic", None) == topic:
            # same process, same topic: the message object wind_stats just published, at once
            # (a warning is what the signs act on; the executor's queue is not in the way)
            source.local_listeners.append(self.on_statistics)
            self.get_logger().info(f"statistics taken directly from {source.get_name()}"
                                   " in this process")
        else:  # standalone, or wind_stats of this process not configured (yet): through DDS
            self.create_subscription(WindStatistics, statistics_topic, self.on_statistics,
                                     STATISTICS_QOS)
        self.create_subscription(String, condition_topic, self.on_road_condition, CONDITION_QOS)
        self.create_subscription(SurfaceUpdate, updates_topic, self.on_surface_update,
                                 SURFACE_UPDATE_QOS)
        # the heartbeat and its fail-safe are not held back by a flood of messages in this
        # process (cw_ros.nodes.safety_timers)
        self.heartbeat_timer = SafetyTimer(self, heartbeat, self.on_heartbeat)
        self._caught_up_reported = 0

    def deactivate(self):
        """Stop taking statistics directly from wind_stats (the base drops the rest)."""
        listeners = getattr(self.statistics_source, "local_listeners", [])
        if self.on_statistics in listeners:
            listeners.remove(self.on_statistics)

    def cleanup(self):
        """Close the audit log (lifecycle ``cleanup``, also after a failed configure)."""
        self._close_audit()

    def on_statistics(self, msg):
        """One anemometer's statistics: evaluate, publish if the decision changed."""
        try:
            anemometer_id = msg.header.frame_id
            if anemometer_id not in self.site.anemometer_ids:
                return self._reject(f"header.frame_id: unknown anemometer {anemometer_id!r}")
            snapshot = snapshot_from_statistics(msg, WindSnapshot)
            decision, changed = self.monitor.on_snapshot(anemometer_id, snapshot,
                                                         snapshot.stamp)
        except Exception as exc:  # never die on a message
            return self._reject(f"statistics not processed: {exc!r}")
        if changed:   # the warning first: the audit log's write must not delay the signs
            self._publish(decision, snapshot.stamp)
        self._audit(snapshot.stamp, anemometer_id, snapshot, decision)

    def on_heartbeat(self):
        """Republish the current warning; fail-safe when the statistics went silent."""
        now = clock_seconds(self)
        try:
            decision, changed = self.monitor.on_heartbeat(now)
        except Exception as exc:
            return self._reject(f"heartbeat evaluation failed: {exc!r}")
        if changed:
            self._audit(now, "", None, decision)
        self._publish(decision, now)
        self._publish_diagnostics(now)

    def on_road_condition(self, msg):
        """Change the road condition at run time (validated against the site)."""
        try:
            self.monitor.set_road_condition(msg.data.strip())
            self.get_logger().info(f"road condition now {msg.data.strip()!r}")
        except ValueError as exc:
            self._reject(f"road_condition: {exc}")

    def on_surface_update(self, msg):
        """A regenerated surface: swap it in, or keep the old one (``surface_reload``)."""
        result = self.reloader.apply(msg.vehicle_class, msg.path, msg.sha256)
        if result.refused:
            self._surface_refused = True
            self.get_logger().error(result.message)
            return
        self.get_logger().info(result.message)
        if result.accepted:
            self._surface_refused = False
            if result.changed:
                self._publish(result.decision, clock_seconds(self))

    def _audit(self, time, anemometer_id, snapshot, decision):
        """Log the decision; a failing log (disk full, folder gone) never stops the warnings."""
        if self.audit is None:
            return
        try:
            self.audit.record(time, anemometer_id, snapshot, decision)
        except (OSError, ValueError) as exc:
            self._reject(f"audit log: record not written: {exc!r}")

    def destroy_node(self):
        """Close the audit log (its last file gets its final name), then the node."""
        self._close_audit()
        return super().destroy_node()

    def _close_audit(self):
        # getattr: rclpy destroys a node whose constructor failed too (the context tracks it)
        audit = getattr(self, "audit", None)
        if audit is not None:
            audit.close()   # never raises; on a full disk the file stays .part
            self.audit = None
            if audit.lost:
                self.get_logger().error(f"audit log: {audit.lost} message(s) lost in all "
                                        f"({audit.last_error})")

    def _publish(self, decision, stamp):
        self.publisher.publish(warning_message(self.site.site_id, decision, stamp))
        self.published += 1

    def _reject(self, reason):
        self.rejected += 1
        self.last_rejection = reason
        self.get_logger().warn(reason, throttle_duration_sec=5.0)

    def _publish_diagnostics(self, now):
        decision = self.monitor.decision
        status = DiagnosticStatus(name=f"wind_warning: {self.site.site_id}",
                                  hardware_id=self.site.site_id)
        if decision is None:
            status.level, status.message = DiagnosticStatus.STALE, "no decision yet"
        elif decision.fail_safe:
            status.level, status.message = DiagnosticStatus.ERROR, "fail-safe"
        else:
            status.level, status.message = DiagnosticStatus.OK, f"level {decision.level}"
        if decision is not None and decision.degraded:
            # sections covered by their neighbours (cw_ros.warning.sections): WARN, not ERROR
            status.level = max(status.level, DiagnosticStatus.WARN)
            status.message += f"; DEGRADED sections: {', '.join(decision.degraded)}"
        values = {"rejected": str(self.rejected), "last_rejection": self.last_rejection,
                  "published": str(self.published),
                  "road_condition": str(self.monitor.engine.road_condition)}
        values.update(surface_reloads=str(self.reloader.accepted),
                      surface_refusals=str(self.reloader.refused),
                      surface_last_refusal=self.reloader.last_refusal)
        if self._surface_refused:   # until a later announcement of the class is accepted
            status.level = max(status.level, DiagnosticStatus.WARN)
            status.message += "; new surface refused, old one kept"
        if self.audit is not None:
            # WARN while audit records are being lost (since the last report or right now)
            lost = self.audit.lost
            if self.audit.failing or lost > self._audit_lost_reported:
                status.level = max(status.level, DiagnosticStatus.WARN)
                status.message += (f"; audit log losing records ({lost} lost: "
                                   f"{self.audit.last_error})")
                self.get_logger().warn(f"audit log: {lost} message(s) lost so far: "
                                       f"{self.audit.last_error}", throttle_duration_sec=5.0)
            self._audit_lost_reported = lost
            values.update(audit_written=str(self.audit.written), audit_lost=str(lost),
                          audit_error=self.audit.last_error)
        caught_up = self.heartbeat_timer.caught_up
        if caught_up > self._caught_up_reported:
            # the executor's queue held the heartbeat back (a flood of messages in this
            # process, or a long callback): the spin loop ran it (cw_ros.nodes.safety_timers)
            status.level = max(status.level, DiagnosticStatus.WARN)
            late = caught_up - self._caught_up_reported
            status.message += (f"; heartbeat held back in the executor's queue ({late} runs "
                               "made by the spin loop)")
        self._caught_up_reported = caught_up
        values["heartbeats_caught_up"] = str(caught_up)
        if decision is not None and self.site.sections:
            values["degraded_sections"] = ", ".join(decision.degraded)
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        array = DiagnosticArray(status=[status])
        seconds_to_stamp(array.header.stamp, now)
        self.diagnostics.publish(array)


def main(args=None):
    """Run ``wind_warning``."""
    return spin_node(WindWarningNode, args, events=True)


if __name__ == "__main__":
    raise SystemExit(main())

