"""``surface_generator``: regenerate P_G surfaces by simulation, offline, on a ROS graph.

Runs the same code as ``crosswind surfaces build --model dynamic`` (``cw_ros.batch.generate``)
in a worker thread -- local processes or a Dask cluster do the simulation -- and publishes

- ``cw_msgs/SurfaceBuildProgress`` on ``progress_topic`` after every finished grid point (one
  worker) or column (several workers, Dask): class, points done and total, the point just
  finished, elapsed time and ETA; ``state`` finished or failed at the end;
- ``cw_msgs/SurfaceUpdate`` on ``updates_topic`` (reliable, TRANSIENT_LOCAL, depth 10) when a
  class's surface file is in place (written atomically): class, absolute path, sha256 of the
  bytes written, model.  A running ``wind_warning`` reloads it (``cw_ros.warning.surface_reload``).

Each build also writes its MCAP log (``cw_ros.batch.build_log``) unless ``write_log`` is false,
and resumes from its progress files after an interruption.

A managed (lifecycle) node (``cw_ros.nodes.lifecycle``): ``configure`` reads and checks the
parameters, loads the vehicle files and creates the (lifecycle) publishers; ``activate`` starts
the build (once: activating again after a finished or running build starts nothing).  A bad
parameter or vehicle file leaves it unconfigured with the reason logged; with ``exit_on_error``
(scripts) the process stops with ``[FATAL]`` and exit status 2.  Deactivating silences the
topics but does not stop a running build (the simulation runs in worker processes; a build is
resumable, so stopping the process loses at most the grid points in flight).

The node keeps running after the build (its announcements stay latched for late subscribers)
unless ``exit_when_done``; a failed build is logged, published as ``state: failed`` with the
reason, and the process exits 1 with ``exit_when_done``.
"""

import math
import threading

import rclpy
from cw_msgs.msg import SurfaceBuildProgress, SurfaceUpdate
from rclpy.duration import Duration

from cw_ros.nodes.common import (PROGRESS_QOS, SURFACE_UPDATE_QOS, StartupError, clock_seconds,
                                 declare, resolve_config_path, seconds_to_stamp, short_message,
                                 spin_nodes)
from cw_ros.nodes.lifecycle import ManagedNode

ROAD_CLASSES = ["car", "van", "bus", "truck", "car_trailer", "car_light_trailer"]


class SurfaceGeneratorNode(ManagedNode):
    """Declares the build's parameters, runs it in a thread, publishes progress and updates."""

    def __init__(self, name="surface_generator", **kwargs):
        """A lifecycle node in unconfigured; ``configure`` and ``activate`` do the rest."""
        super().__init__(name, **kwargs)
        self.failed = None
        self.done = threading.Event()
        self.thread = None

    def configure(self):
        """Declare and check the parameters, load the vehicle files, create the publishers."""
        from cw_ros.surfaces import dynamic
        from cw_ros.surfaces.build import DEFAULT_SEED
        self.classes = declare(self, "classes", list(ROAD_CLASSES),
                               "Vehicle classes to build (road classes).")
        self.model = declare(self, "model", "dynamic",
                             "Surface model: dynamic (simulation, cw_ros.surfaces.dynamic).")
        self.preset = declare(self, "preset", "default",
                              "Grid and method settings: " + ", ".join(dynamic.PRESETS) + ".")
        self.out_dir = declare(self, "out_dir", "",
                               "Folder the <class>.npz surfaces are written to (required).")
        self.vehicles_dir = declare(self, "vehicles_dir", "",
                                    "Folder of <class>.yaml vehicle files; empty: "
                                    "config/vehicles.")
        self.workers = declare(self, "workers", 1, "Local worker processes (no scheduler).",
                               low=1, high=256)
        self.scheduler = declare(self, "scheduler", "",
                                 "Dask distributed scheduler address (tcp://host:8786); empty: "
                                 "local processes.")
        self.seed = declare(self, "seed", DEFAULT_SEED, "Seed of the build (recorded).",
                            low=0, high=2**62)
        self.roughness_length = declare(self, "roughness_length", 0.05,
                                        "z0 in m of the terrain defining u0 (eq. 2.76).",
                                        low=1e-4, high=2.0)
        self.write_log = declare(self, "write_log", True, "Write the MCAP build log.")
        self.log_dir = declare(self, "log_dir", "",
                               "Folder of the build logs; empty: <out_dir>/build_logs.")
        grid = {
            "mean_speed": declare(self, "mean_speed", [0.0],
                                  "u0 grid in m/s replacing the preset's ([0.0]: the preset's)."),
            "vehicle_speed_kmh": declare(self, "vehicle_speed_kmh", [0.0],
                                         "v0 grid in km/h ([0.0]: the preset's)."),
            "wind_angle_deg": declare(self, "wind_angle_deg", [0.0],
                                      "alpha_w grid in degrees ([0.0]: the preset's)."),
            "conditions": declare(self, "conditions", [""],
                                  "Road conditions ([\"\"]: the preset's)."),
        }
        progress_topic = declare(self, "progress_topic", "/crosswind/surface_build_progress",
                                 "cw_msgs/SurfaceBuildProgress output.")
        updates_topic = declare(self, "updates_topic", "/crosswind/surface_updates",
                                "cw_msgs/SurfaceUpdate output (TRANSIENT_LOCAL).")
        self.exit_when_done = declare(self, "exit_when_done", False,
                                      "Shut down when the build is over (else keep the "
                                      "announcements available).")
        self.require_valid_parameters()
        if self.model != "dynamic":
            raise StartupError(f"surface_generator: parameter model: only 'dynamic' is built "
                               f"by this node, got {self.model!r}")
        if self.preset not in dynamic.PRESETS:
            raise StartupError(f"surface_generator: parameter preset: one of "
                               f"{', '.join(dynamic.PRESETS)}, got {self.preset!r}")
        if not self.out_dir:
            raise StartupError("surface_generator: parameter out_dir is required")
        self.grid = {
            "mean_speed": None if list(grid["mean_speed"]) == [0.0] else list(grid["mean_speed"]),
            "vehicle_speed": None if list(grid["vehicle_speed_kmh"]) == [0.0] else
            [v / 3.6 for v in grid["vehicle_speed_kmh"]],
            "wind_angle": None if list(grid["wind_angle_deg"]) == [0.0] else
            [math.radians(a) for a in grid["wind_angle_deg"]],
            "conditions": None if list(grid["conditions"]) == [""] else list(grid["conditions"]),
        }
        try:
            from cw_ros.vehicles.catalogue import default_vehicle_directory, load_catalogue
            directory = (resolve_config_path(self.vehicles_dir) if self.vehicles_dir
                         else default_vehicle_directory())
            self.catalogue = load_catalogue(directory, list(self.classes))
        except (ValueError, OSError) as exc:
            raise StartupError(f"surface_generator: {exc}") from exc
        self.progress_pub = self.create_lifecycle_publisher(SurfaceBuildProgress,
                                                            progress_topic, PROGRESS_QOS)
        self.updates_pub = self.create_lifecycle_publisher(SurfaceUpdate, updates_topic,
                                                           SURFACE_UPDATE_QOS)
        self.get_logger().info(
            f"configured to build {', '.join(self.catalogue)} ({self.model}, preset "
            f"{self.preset}) into {self.out_dir} on "
            + (f"Dask scheduler {self.scheduler}" if self.scheduler
               else f"{self.workers} local worker(s)"))

    def activate(self):
        """Start the build in a worker thread (once)."""
        if self.thread is not None:
            self.get_logger().info("the build was started before: not started again")
            return
        self.thread = threading.Thread(target=self._build, name="surface_build", daemon=True)
        self.thread.start()

    def _build(self):
        from pathlib import Path

        from cw_ros.batch.generate import generate
        # output folders as given (relative: to the working directory), never under share/
        out = Path(self.out_dir).expanduser().resolve()
        log_dir = None
        if self.write_log:
            log_dir = Path(self.log_dir).expanduser().resolve() if self.log_dir else \
                out / "build_logs"
        try:
            generate(self.catalogue, out, preset=self.preset, seed=self.seed,
                     workers=self.workers, scheduler=self.scheduler or None,
                     roughness_length=self.roughness_length, log_dir=log_dir,
                     on_progress=self._on_progress, on_written=self._on_written,
                     grid=self.grid,
                     provenance={"node": self.get_fully_qualified_name(),
                                 "workers": self.workers})
        except Exception as exc:  # a failed build is reported, the node stays up
            self.failed = f"{type(exc).__name__}: {short_message(exc)}"
            self.get_logger().error(f"build failed: {self.failed}")
            msg = SurfaceBuildProgress(state="failed", message=self.failed, model=self.model,
                                       preset=self.preset, u0=math.nan, v0=math.nan,
                                       wind_angle=math.nan, eta=math.nan)
            seconds_to_stamp(msg.header.stamp, clock_seconds(self))
            self.progress_pub.publish(msg)
        else:
            self.get_logger().info("build finished")
        finally:
            self.done.set()
            if self.exit_when_done:
                # the last announcement must reach the subscribers before the process goes
                for pub in (self.updates_pub, self.progress_pub):
                    pub.wait_for_all_acked(Duration(seconds=5.0))
                rclpy.try_shutdown(context=self.context)

    def _on_progress(self, p):
        msg = SurfaceBuildProgress(
            vehicle_class=p.vehicle_class, model=self.model, preset=p.preset, state=p.state,
            points_done=int(p.points_done), points_total=int(p.points_total),
            classes_done=int(p.classes_done), classes_total=int(p.classes_total),
            u0=float(p.u0), v0=float(p.v0), wind_angle=float(p.wind_angle),
            condition=p.condition, elapsed=float(p.elapsed), eta=float(p.eta),
            message=p.message)
        seconds_to_stamp(msg.header.stamp, clock_seconds(self))
        self.progress_pub.publish(msg)

    def _on_written(self, w):
        msg = SurfaceUpdate(vehicle_class=w.vehicle_class, path=w.path, sha256=w.sha256,
                            model=w.model, model_version=w.model_version, preset=w.preset,
                            seed=int(w.seed))
        seconds_to_stamp(msg.header.stamp, clock_seconds(self))
        self.updates_pub.publish(msg)
        self.get_logger().info(f"class {w.vehicle_class}: {w.path} written (sha256 "
                               f"{w.sha256[:12]}, {w.seconds:.0f} s)"
                               + (f", log {w.log}" if w.log else ""))


def main(args=None):
    """Run ``surface_generator``; exit status 1 when the build failed (``exit_when_done``).

    The process is ``spin_nodes``'s (its start-up errors, signals and shutdown); a finished
    build that failed turns its status 0 into 1.
    """
    built = []

    def node():
        built.append(SurfaceGeneratorNode())
        return built[-1]

    status = spin_nodes([node], args)
    return 1 if status == 0 and built and built[0].failed else status

if __name__ == "__main__":
    raise SystemExit(main())
