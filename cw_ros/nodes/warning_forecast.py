"""``warning_forecast``: forecasts of the warning levels beside ``wind_warning``.

Subscribes to ``cw_msgs/WindStatistics`` (``wind_statistics``) and ``cw_msgs/WindWarning``
(``wind_warning``) and publishes ``cw_msgs/WarningForecast`` on ``warning_forecast``
(reliable, TRANSIENT_LOCAL, depth 1: the topic is state) once per forecast period, for the
period's time ``T = k * period`` once the inputs up to ``T`` are known to have arrived
(:class:`cw_ros.warning.forecast.ForecastScheduler`).  The model and its
assumptions are in :mod:`cw_ros.warning.forecast`; ``crosswind bags backtest`` computes the
same forecasts offline.  A bad message is counted and never fatal.
"""

import dataclasses
import pathlib

from cw_msgs.msg import WarningForecast, WindStatistics, WindWarning
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from cw_ros.batch.recalibration import read_calibration
from cw_ros.messages import stamp_seconds, snapshot_from_statistics
from cw_ros.nodes.common import (WARNING_QOS, StartupError, declare,
                                 fill_rclpy, resolve_config_path, spin_node)
from cw_ros.warning.chain import build_monitor
from cw_ros.warning.forecast import ForecastScheduler, ForecastSettings, forecast_fields
from cw_ros.warning.forecast_pool import make_forecaster, read_losses, write_losses
from cw_ros.wind.statistics import WindSnapshot


#: The forecaster's inputs: every message, in order.  A forecast takes a second or more of
#: Monte Carlo while the inputs keep arriving (an accelerated replay: hundreds per second);
#: with the warning topic's own depth 1 a level change followed by a heartbeat before the
#: executor took it was lost (the level then applied at the heartbeat's later stamp), and
#: depth 200 of the statistics overflowed the same way -- the live forecasts then differed from
#: the offline ones.  Reliable and TRANSIENT_LOCAL (the latched warning of a node that started
#: first), deep enough for a long computation at any replay rate used here.
INPUT_QOS = QoSProfile(depth=100000, history=HistoryPolicy.KEEP_LAST,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
STATISTICS_INPUT_QOS = QoSProfile(depth=100000, history=HistoryPolicy.KEEP_LAST,
                                  reliability=ReliabilityPolicy.RELIABLE,
                                  durability=DurabilityPolicy.VOLATILE)


class WarningForecastNode(Node):
    """The forecaster of one site on a ROS graph."""

    def __init__(self, name="warning_forecast", **kwargs):
        """Declare the parameters, load the site and surfaces, create the topics."""
        super().__init__(name, **kwargs)
        d = ForecastSettings()
        site_file = declare(self, "site_file", "", "Site YAML file (config/sites/*.yaml).")
        policy = declare(self, "policy", "", "Policy of the wind_warning whose levels are "
                         "forecast; empty: the site file's policy.")
        surfaces_dir = declare(self, "surfaces_dir", "",
                               "Folder of the <class>.npz surfaces; empty: as the site file says.")
        statistics_topic = declare(self, "statistics_topic", "wind_statistics",
                                   "Topic of the cw_msgs/WindStatistics input.")
        warning_topic = declare(self, "warning_topic", "wind_warning",
                                "Topic of the cw_msgs/WindWarning input.")
        forecast_topic = declare(self, "forecast_topic", "warning_forecast",
                                 "Topic of the cw_msgs/WarningForecast output (TRANSIENT_LOCAL).")
        values = {
            "period": declare(self, "period", d.period, "Forecast period, s.", low=1.0,
                              high=3600.0),
            "step": declare(self, "step", d.step, "Grid step of the 10-min mean, s.",
                            low=1.0, high=3600.0),
            "model": declare(self, "model", d.model, "Time-series model: structural, "
                             "passage, bootstrap, trend_bootstrap, damped_trend, arima "
                             "or pool."),
            "order": declare(self, "order", d.order, "AR order of the differences (model "
                             "arima).", low=1, high=20),
            "history": declare(self, "history", d.history, "Sliding fit window, s.",
                               low=60.0, high=7 * 86400.0),
            "min_points": declare(self, "min_points", d.min_points,
                                  "Fit rows needed before a forecast.", low=3, high=100000),
            "n_paths": declare(self, "n_paths", d.n_paths, "Monte Carlo paths.", low=10,
                               high=100000),
            "max_horizon": declare(self, "max_horizon", d.max_horizon,
                                   "Simulated future for the lifting time, s.", low=60.0,
                                   high=86400.0),
            "seed": declare(self, "seed", d.seed, "Seed of the Monte Carlo paths.", low=0,
                            high=2**31 - 1),
        }
        losses_file = declare(self, "pool_losses_file", "",
                              "model pool: file of the members' cumulative Brier losses, read "
                              "at start if it exists and rewritten (atomically) after every "
                              "forecast; empty: the weights start equal and are not kept.")
        calibration_file = declare(self, "calibration_file", "",
                                   "The site's recalibration of the rise probabilities (a "
                                   "calibration.json that crosswind bags backtest "
                                   "--fit-calibration wrote for this site and model); empty: "
                                   "the raw probabilities.")
        if not site_file:
            raise StartupError("warning_forecast: parameter site_file is required")
        try:
            settings = ForecastSettings(**values)
            site, monitor = build_monitor(resolve_config_path(site_file),
                                          policy=policy or None,
                                          surfaces_dir=surfaces_dir or None)
            if calibration_file:
                if settings.model == "pool":
                    raise ValueError("calibration_file: not with model pool (its members "
                                     "would be recalibrated, not the pooled probability)")
                settings = dataclasses.replace(settings, calibration=read_calibration(
                    resolve_config_path(calibration_file), site, settings.horizons,
                    settings.model))
            self.losses_file = (pathlib.Path(losses_file)
                                if losses_file and settings.model == "pool" else None)
            losses = (read_losses(self.losses_file, site, settings.horizons)
                      if self.losses_file is not None and self.losses_file.exists() else None)
        except (ValueError, OSError) as exc:
            raise StartupError(f"warning_forecast: {exc}") from exc
        if losses_file and settings.model != "pool":
            self.get_logger().warning(f"pool_losses_file {losses_file!r} ignored: model "
                                      f"{settings.model!r} is not a pool")
        self.site = site
        self.forecaster = make_forecaster(site, monitor.engine.surfaces,
                                          policy=monitor.engine.policy, settings=settings,
                                          losses=losses)
        if losses is not None:
            self.get_logger().info(f"pool: weights from {self.losses_file}")
        if settings.calibration:
            self.get_logger().info(f"rise probabilities recalibrated from {calibration_file}: "
                                   + ", ".join(f"{h / 60:g} min a {a:g} b {b:g}"
                                               for h, a, b in settings.calibration))
        self.scheduler = ForecastScheduler(self.forecaster)
        self.publisher = self.create_publisher(WarningForecast, forecast_topic, WARNING_QOS)
        self.create_subscription(WindStatistics, statistics_topic, self.on_statistics,
                                 STATISTICS_INPUT_QOS)
        self.create_subscription(WindWarning, warning_topic, self.on_warning, INPUT_QOS)
        self.published = 0
        self.rejected = 0

    def on_statistics(self, msg):
        """One anemometer's statistics: buffered until the forecast time it belongs to."""
        if msg.header.frame_id not in self.site.anemometer_ids:
            return self._reject(f"header.frame_id: unknown anemometer {msg.header.frame_id!r}")
        try:
            due = self.scheduler.on_statistics(msg.header.frame_id,
                                               snapshot_from_statistics(msg, WindSnapshot))
        except Exception as exc:  # never die on a message
            return self._reject(f"statistics not processed: {exc!r}")
        self._publish(due)

    def on_warning(self, msg):
        """A warning (change or heartbeat): the levels, and the forecasts now due."""
        if msg.policy != self.forecaster.policy.name:
            return self._reject(f"policy: warning of policy {msg.policy!r}, forecasting "
                                f"{self.forecaster.policy.name!r}")
        try:
            due = self.scheduler.on_warning(stamp_seconds(msg.header.stamp),
                                            {v.vehicle_class: v.level for v in msg.vehicles})
        except Exception as exc:
            return self._reject(f"forecast failed: {exc!r}")
        self._publish(due)

    def _publish(self, due):
        for forecast in due:
            self.publisher.publish(fill_rclpy(WarningForecast(),
                                              forecast_fields(self.site.site_id, forecast)))
            self.published += 1
        if due and self.losses_file is not None:
            try:    # what the site taught survives a restart; a full disk costs only that
                write_losses(self.losses_file, self.forecaster.losses, self.site.site_id,
                             self.forecaster.settings.period)
            except OSError as exc:
                self.get_logger().warning(f"pool_losses_file {self.losses_file}: not written "
                                          f"({exc})", throttle_duration_sec=60.0)

    def _reject(self, reason):
        self.rejected += 1
        self.get_logger().warning(f"{reason} (rejected {self.rejected})",
                                  throttle_duration_sec=10.0)


def main(args=None):
    """Run ``warning_forecast``."""
    return spin_node(WarningForecastNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
