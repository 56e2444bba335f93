"""The surface generator: the same file whatever runs the columns (one process, two local
processes, a Dask ``LocalCluster``), and the MCAP build log read back by the independent
``mcap_ros2`` decoder with its time histories (cw_ros.surfaces.scheduling,
cw_ros.batch.generate, cw_ros.batch.build_log, ``crosswind surfaces explain``)."""

import json
import math
import shutil
import subprocess
import sys

import numpy as np
import pytest

from cw_ros.batch.build_log import HISTORIES_TOPIC, POINTS_TOPIC, write_build_log
from cw_ros.surfaces import dynamic
from cw_ros.surfaces.io import load_surface, save_surface
from cw_ros.vehicles.road_vehicle import HISTORY

from test_surfaces_dynamic import CATALOGUE, TINY

pytestmark = pytest.mark.slow


def _build(folder, name, **options):
    return dynamic.build_dynamic_surface(CATALOGUE["truck"], folder / name, TINY["mean_speed"],
                                         TINY["vehicle_speed"], TINY["wind_angle"],
                                         TINY["conditions"], TINY["settings"], seed=3,
                                         **options)


def _file(surface, path):
    save_surface(surface, path)
    s = load_surface(path)
    meta = dict(s.metadata)
    meta.pop("date")
    return s, json.dumps(meta, sort_keys=True)


@pytest.fixture(scope="module")
def one_worker(tmp_path_factory):
    """The TINY truck build in this process, with its progress folder kept for the log."""
    folder = tmp_path_factory.mktemp("one")
    reports = []
    surface = _build(folder, "one.npz", on_progress=lambda *r: reports.append(r))
    return folder, surface, reports


def test_progress_is_reported_after_every_point(one_worker):
    _, surface, reports = one_worker
    total = surface.probability_table.size
    assert reports[0] == (0, total, None)
    assert [r[0] for r in reports] == list(range(total + 1))
    assert all(r[1] == total for r in reports)
    (iv, ia, ic), iu = reports[1][2]
    assert (iv, ia, ic) == (0, 0, 0) and iu == TINY["mean_speed"].size - 1  # largest u0 first


def test_one_worker_two_workers_and_a_dask_local_cluster_give_the_same_file(one_worker,
                                                                            tmp_path):
    from distributed import LocalCluster
    folder, surface, _ = one_worker
    ref, ref_meta = _file(surface, tmp_path / "one.npz")
    two, two_meta = _file(_build(tmp_path, "two.npz", workers=2), tmp_path / "two.npz")
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        reports = []
        dask = _build(tmp_path, "dask.npz", scheduler=cluster.scheduler_address,
                      on_progress=lambda *r: reports.append(r))
    dask, dask_meta = _file(dask, tmp_path / "dask.npz")
    for other, meta in ((two, two_meta), (dask, dask_meta)):
        for key in ("probability_table", "probability_upper_table", "mean_speed",
                    "vehicle_speed", "wind_angle"):
            np.testing.assert_array_equal(getattr(other, key), getattr(ref, key))
        assert meta == ref_meta
    # a column's worth of points per report, ending at the total
    assert reports[-1][0] == reports[-1][1] == ref.probability_table.size
    # the Dask columns' progress files are written here, as a local worker writes them
    for p in (tmp_path / "dask.npz.progress").glob("*.json"):
        assert json.loads(p.read_text()) == json.loads(
            (folder / "one.npz.progress" / p.name).read_text())


def test_the_build_log_opens_with_mcap_ros2_and_holds_the_time_histories(one_worker,
                                                                         tmp_path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    folder, surface, _ = one_worker
    grid = dict(TINY, settings=None)
    bag = write_build_log(tmp_path / "log", CATALOGUE["truck"], folder / "one.npz.progress",
                          grid, surface.metadata)
    points, histories = [], []
    with open(next(bag.glob("*.mcap")), "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for schema, channel, _, msg in reader.iter_decoded_messages():
            assert channel.topic in (POINTS_TOPIC, HISTORIES_TOPIC)
            (points if channel.topic == POINTS_TOPIC else histories).append((schema.name, msg))
    assert len(points) == surface.probability_table.size
    assert {s for s, _ in points} == {"cw_msgs/msg/SurfaceBuildPoint"}
    by_point = {}
    for _, p in points:
        iu = int(np.flatnonzero(TINY["mean_speed"] == p.u0)[0])
        iv = int(np.flatnonzero(TINY["vehicle_speed"] == p.v0)[0])
        ia = int(np.flatnonzero(TINY["wind_angle"] == p.wind_angle)[0])
        # the logged estimate is the surface's (before float rounding; monotone fixes aside)
        assert math.isclose(max(p.pf, 1e-12), surface.probability_table[iu, iv, ia, 0],
                            rel_tol=1e-12) or surface.metadata["monotone_enforced"]["applied"]
        assert p.method in ("line_sampling", "subset_simulation", "monotone bound")
        assert p.upper >= p.pf and p.confidence == 0.95
        if p.method != "monotone bound":
            assert p.n_samples > 0 and len(p.samples) == p.n_samples * len(p.variable_names)
            assert len(p.g) == p.n_samples
        by_point[(p.u0, p.v0, p.wind_angle)] = p
    failing = [p for p in by_point.values() if p.n_samples and min(p.g) <= 0.0]
    assert failing, "the TINY grid has failing samples at 28 m/s"
    assert {s for s, _ in histories} == {"cw_msgs/msg/SurfaceBuildHistory"}
    kinds = {}
    for _, h in histories:
        kinds.setdefault((h.u0, h.v0, h.wind_angle), []).append(h.kind)
        assert list(h.channels) == list(HISTORY)
        values = np.asarray(h.values).reshape(len(HISTORY), h.n_steps)
        t, u = values[HISTORY.index("t")], values[HISTORY.index("u")]
        assert h.n_steps > 100 and np.all(np.diff(t) > 0)
        # the wind history is the sample's: mean u0 after the ramp, peak u0 + A of the 1-cos
        assert math.isclose(u[np.searchsorted(t, 4.0)], h.u0, rel_tol=1e-9)
        assert u.max() == pytest.approx(h.u0 + h.x[0], rel=2e-2)
        assert h.g <= 0.0      # design point and failing samples are failures
        for c in ("side_force", "y", "psi", "steer", "fz_lf", "fz_rr"):
            assert np.any(values[HISTORY.index(c)] != 0.0), c
    for p in failing:
        assert kinds[(p.u0, p.v0, p.wind_angle)][0] == "design_point"
        assert math.isfinite(p.design_beta) and len(p.design_point) == len(p.variable_names)


def test_explain_prints_one_points_story_and_plots_it(one_worker, tmp_path):
    folder, surface, _ = one_worker
    bag = write_build_log(tmp_path / "log", CATALOGUE["truck"], folder / "one.npz.progress",
                          dict(TINY), surface.metadata)
    png = tmp_path / "point.png"
    out = subprocess.run([sys.executable, "-m", "cw_ros.commands", "surfaces", "explain",
                          str(bag), "--u0", "27", "--v0", "99", "--alpha", "2",
                          "--plot", str(png)], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    text = out.stdout
    assert "u0 28 m/s, v0 100 km/h, alpha_w 0 deg, wet" in text   # the nearest grid point
    assert "P_G = " in text and "upper bound" in text and "design point" in text
    assert " m/s, T = " in text            # the design point in physical units
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    shutil.rmtree(bag)


def test_the_rail_build_log_holds_the_coachs_histories_and_explain_reads_it(tmp_path):
    # the train's build writes its log too (it raised for rail before: the log rebuilt road
    # limit states); the histories are the coach's, with the time and the wind at the train,
    # and a failing sample's windward wheels (the outer rail, wind from the outer side)
    # unload by at least the limit of eq. 5.1 in the sliding mean
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from cw_ros.vehicles.rail_vehicle import HISTORY as RAIL_HISTORY
    from test_surfaces_dynamic import RAIL
    grid = dict(mean_speed=np.array([24.0, 28.0]), vehicle_speed=np.array([60.0, 80.0]) / 3.6,
                wind_angle=np.deg2rad([0.0, 15.0]), conditions=("curve_outer",))
    settings = dynamic.RAIL_PRESETS["ci"]["settings"]
    surface = dynamic.build_dynamic_surface(RAIL, tmp_path / "train.npz", grid["mean_speed"],
                                            grid["vehicle_speed"], grid["wind_angle"],
                                            grid["conditions"], settings, seed=5)
    bag = write_build_log(tmp_path / "log", RAIL, tmp_path / "train.npz.progress",
                          dict(grid, settings=None), surface.metadata)
    channels = ["t", "u"] + list(RAIL_HISTORY)
    histories = []
    with open(next(bag.glob("*.mcap")), "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for _, channel, _, msg in reader.iter_decoded_messages(topics=[HISTORIES_TOPIC]):
            histories.append(msg)
    assert histories and histories[0].kind == "design_point"
    static = 0.5 * RAIL.parameters["mass"] * 9.80665
    for h in histories:
        assert list(h.channels) == channels and h.g <= 0.0
        values = np.asarray(h.values).reshape(len(channels), h.n_steps)
        t, u = values[0], values[1]
        assert np.all(np.diff(t) > 0) and t[-1] > 8.0
        assert u.max() == pytest.approx(h.u0 + h.x[0], rel=2e-2)   # u0 + A of the 1-cos
        q_out = values[channels.index("q_out")]
        window = int(round(2.0 / 0.02))                           # the 2-s sliding mean
        sliding = np.convolve(q_out, np.ones(window) / window, mode="valid")
        assert 1.0 - sliding.min() / static >= 0.85                 # dQ/Q >= 0.9 in the kernel
    png = tmp_path / "rail.png"
    out = subprocess.run([sys.executable, "-m", "cw_ros.commands", "surfaces", "explain",
                          str(bag), "--u0", "28", "--v0", "80", "--plot", str(png)],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "train: grid point u0 28 m/s, v0 80 km/h, alpha_w 0 deg, curve_outer" in out.stdout
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
