"""The MCAP log of a dynamic surface build: what each grid point did and why it failed.

A rosbag2 bag (MCAP storage, ``cw_ros.bags.writer.BagWriter``, written atomically) per class,
with two topics:

``/surface_build/points`` (``cw_msgs/SurfaceBuildPoint``)
    one message per grid point: the method, the direction, the estimate with its cov and
    one-sided upper bound, the limit-state calls, and the first ``recording.MAX_ROWS``
    evaluated samples (physical inputs) with their ``g`` values;
``/surface_build/histories`` (``cw_msgs/SurfaceBuildHistory``)
    the full time histories (wind, loads, lateral offset, yaw, steering, wheel loads: the
    kernel's ``HISTORY`` channels, SI units) of the point's *design point* and of its first
    ``FAILING`` failing samples.

The design point recorded is the failing sample, among those recorded, nearest the origin in
standard normal space (the most likely failure seen): line sampling never evaluates the exact
design point, and FORM is not run per point (``cw_ros.surfaces.dynamic``, step 1).  Its
histories are simulated again here from its inputs (the limit state of a sample does not
depend on the batch it is evaluated in, ``GustLimitState``), at the kernels' step
rows every ``RECORD_DT`` = 0.02 s.  Points estimated by the monotone bound
have no samples and no histories (so have the points between two screened at P_G = 1,
``dynamic.SATURATED``).  The log time of the messages of grid point number ``k``
(in the order u0, v0, alpha_w, condition) is ``k`` s after ``LOG_EPOCH``, so the log is the
same for every run of the same build.  Foxglove opens it; ``crosswind surfaces explain``
prints and plots one point.
"""

import json
import math
from pathlib import Path

import numpy as np

from cw_ros.bags.writer import BagWriter, qos

POINTS_TOPIC = "/surface_build/points"
HISTORIES_TOPIC = "/surface_build/histories"
POINT_TYPE = "cw_msgs/msg/SurfaceBuildPoint"
HISTORY_TYPE = "cw_msgs/msg/SurfaceBuildHistory"
FAILING = 2            # failing samples whose histories are logged, beside the design point
RECORD_DT = 0.02       # s between recorded history rows (road: every RECORD_DT / ls.dt steps)
RAIL_RECORD_EVERY = 8  # rail kernel steps (2.5 ms): 0.02 s
LOG_EPOCH = 1_420_070_400  # 2015-01-01T00:00:00Z, s: the log time of grid point 0


def _nan(v):
    return math.nan if v is None else float(v)


def _header(k, frame):
    return {"stamp": {"sec": LOG_EPOCH + k, "nanosec": 0}, "frame_id": frame}


def write_build_log(folder, vehicle, progress_dir, grid, metadata):
    """Write the build log of one class from its progress files; return the bag folder.

    Parameters
    ----------
    folder : path
        The bag folder to write (replaced when complete).
    vehicle : cw_ros.vehicles.catalogue.Vehicle
    progress_dir : path
        ``<surface>.npz.progress`` of the finished build.
    grid : dict
        The preset (``mean_speed``, ``vehicle_speed``, ``wind_angle``, ``conditions``).
    metadata : dict
        The surface's metadata (confidence level, roughness length).
    """
    from cw_ros.surfaces import dynamic
    from cw_ros.vehicles import car_trailer, rail_vehicle, road_vehicle
    from cw_ros.vehicles.ranking import load_model

    folder = Path(folder)
    folder.parent.mkdir(parents=True, exist_ok=True)
    if vehicle.kind == "rail":
        model = rail_vehicle.RailVehicle.from_vehicle(vehicle)
        channels = ["t", "u"] + list(rail_vehicle.HISTORY)
    else:
        model = load_model(vehicle)
        channels = list(car_trailer.HISTORY if isinstance(model, car_trailer.CarTrailer)
                        else road_vehicle.HISTORY)
    u0s, v0s, alphas = grid["mean_speed"], grid["vehicle_speed"], grid["wind_angle"]
    conditions = grid["conditions"]
    # the build's own limit states: its settings (acceleration, turbulence, site gust
    # amplitudes) as recorded in the metadata, so a history is the one the estimate saw
    settings = dynamic.Settings(**metadata["samples"]["settings"])
    roughness = metadata["roughness_length"]
    amplitudes, _ = dynamic.site_amplitudes(settings, vehicle.vehicle_class, u0s, roughness)
    with BagWriter(folder, overwrite=True) as bag:
        bag.add_topic(POINTS_TOPIC, POINT_TYPE, qos())
        bag.add_topic(HISTORIES_TOPIC, HISTORY_TYPE, qos())
        k = 0
        for iu, u0 in enumerate(u0s):
            for iv, v0 in enumerate(v0s):
                for ia, alpha in enumerate(alphas):
                    for ic, cond in enumerate(conditions):
                        column = Path(progress_dir) / f"v{iv}_a{ia}_c{ic}.json"
                        rec = json.loads(column.read_text())["points"][str(iu)]
                        where = dict(vehicle_class=vehicle.vehicle_class, u0=float(u0),
                                     v0=float(v0), wind_angle=float(alpha), condition=cond)
                        ls = dynamic.make_limit_state(vehicle.kind, model, u0, v0, alpha,
                                                      cond, roughness, settings,
                                                      amplitudes[iu])
                        point, stories = _point(ls, rec, where, metadata, channels)
                        t = (LOG_EPOCH + k) * 1_000_000_000
                        bag.write(POINTS_TOPIC, POINT_TYPE, t, dict(point, header=_header(
                            k, vehicle.vehicle_class)))
                        for story in stories:
                            bag.write(HISTORIES_TOPIC, HISTORY_TYPE, t, dict(
                                story, header=_header(k, vehicle.vehicle_class), **where))
                        k += 1
    return folder


def _point(ls, rec, where, metadata, channels):
    """The SurfaceBuildPoint fields of one record and the histories to log with it."""
    samples = rec.get("samples") or {"x": [], "g": []}
    x = np.array([[_nan(v) for v in row] for row in samples["x"]], dtype=float)
    x = x.reshape(-1, ls.variables.dim)
    g = np.array([_nan(v) for v in samples["g"]], dtype=float)
    design, beta, stories = np.empty(0), math.nan, []
    failing = np.flatnonzero(g <= 0.0)
    if failing.size:
        u = ls.variables.to_standard(x[failing])
        norms = np.linalg.norm(u, axis=1)
        best = int(failing[int(np.argmin(norms))])
        design, beta = x[best], float(norms.min())
        chosen = [("design_point", best)] + [("failing_sample", int(i))
                                             for i in failing[:FAILING] if i != best]
        rows = np.array([x[i] for _, i in chosen])
        hist = _histories(ls, rows)
        for (kind, i), h in zip(chosen, hist):
            n = _steps(h)
            stories.append({"kind": kind, "x": _f64(x[i]), "g": float(g[i]),
                            "channels": channels, "n_steps": n,
                            "values": _f64(h[:n].T.reshape(-1))})
    point = dict(where, method=rec["method"], direction_source=rec.get("direction_source", ""),
                 pf=float(rec["pf"]), cov=_nan(rec.get("cov")), upper=float(rec["upper"]),
                 confidence=float(metadata["confidence_level"]), n_calls=int(rec["n_calls"]),
                 lines=int(rec["lines"]), multiple_crossings=int(rec["multiple_crossings"]),
                 variable_names=list(ls.variables.names),
                 direction=_f64(rec.get("direction", [])),
                 n_samples=int(g.size), samples=_f64(x.reshape(-1)), g=_f64(g),
                 design_point=_f64(design), design_beta=beta)
    return point, stories


def _histories(ls, rows):
    """Recorded histories (n, n_rec, channels) of ``rows``, road or rail.

    Rail: the coach's ``rail_vehicle.HISTORY`` behind the time and the wind at the train
    (the kernel records neither), every ``RAIL_RECORD_EVERY`` steps of 2.5 ms.
    """
    from cw_ros.surfaces.limit_state import RailGustLimitState
    if isinstance(ls, RailGustLimitState):
        result = ls.simulate(rows, record_every=RAIL_RECORD_EVERY)
        h = result.history
        t = np.arange(h.shape[1]) * result.record_dt
        wind = np.stack([np.interp(t, ls.t, w) for w in ls.winds(rows)])
        return np.concatenate([np.broadcast_to(t, h.shape[:2])[..., None], wind[..., None], h],
                              axis=2)
    # the road step is 2 ms / k (road_vehicle.integration_step), so this is a whole number
    return ls.simulate(rows, record_every=max(1, round(RECORD_DT / ls.dt)))[1]


def _f64(values):
    return np.ascontiguousarray(values, dtype=np.float64).reshape(-1)


def _steps(h):
    """Rows of a recorded history before it stopped (later rows stay zero, column t = 0)."""
    t = h[:, 0]
    stopped = np.flatnonzero((t == 0.0) & (np.arange(t.size) > 0))
    return int(stopped[0]) if stopped.size else int(t.size)
