"""The shipped surfaces built by simulation are what the code builds (issue 10, item 5).

A column of each shipped dynamic surface is rebuilt here with the settings, seed and roughness
its metadata records, through the build's own column code (``dynamic._column``), and must give
the file's values (stored as float32; the monotone enforcement is along u0 within a column).
"""

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from cw_ros.surfaces import dynamic, load_surface
from cw_ros.vehicles.catalogue import default_vehicle_directory, load_catalogue

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "config" / "surfaces"

pytestmark = pytest.mark.slow


def _dynamic_files():
    return sorted(p for p in SHIPPED.glob("*.npz")
                  if load_surface(p).metadata.get("model") == "dynamic")


def test_the_shipped_train_surface_is_dynamic_with_its_quasi_static_one_beside_it():
    s = load_surface(SHIPPED / "train.npz")
    meta = s.metadata
    assert meta["model"] == "dynamic" and meta["model_version"] == dynamic.model_version("rail")
    assert s.conditions == ("straight", "curve_inner", "curve_outer")
    assert meta["preset"] == "default" and meta["seed"] == 20150101
    assert meta["provenance"]["command"].startswith("crosswind surfaces build --model dynamic")
    assert "(" in meta["provenance"]["code_version"]          # the commit it was built at
    grid = dynamic.RAIL_PRESETS["default"]
    np.testing.assert_allclose(s.mean_speed, grid["mean_speed"])
    np.testing.assert_allclose(s.vehicle_speed, grid["vehicle_speed"])
    assert load_surface(SHIPPED / "quasi_static" / "train.npz").metadata["model"] == \
        "quasi-static"


@pytest.mark.parametrize("index", [(8, 6, 1), (4, 7, 2)])   # 160 km/h 0 deg inner, 80 15 outer
def test_a_column_of_the_shipped_train_surface_rebuilds_to_the_same_values(index, tmp_path):
    s = load_surface(SHIPPED / "train.npz")
    meta = s.metadata
    vehicle = load_catalogue(default_vehicle_directory(), ["train"])["train"]
    iv, ia, ic = index
    progress = tmp_path / "column.json"
    job = (str(vehicle.path), "train", list(map(float, s.mean_speed)),
           float(s.vehicle_speed[iv]), float(s.wind_angle[ia]), s.conditions[ic], index,
           int(meta["seed"]), meta["samples"]["settings"], float(meta["roughness_length"]),
           str(progress), None, 0)
    dynamic._column(job)
    points = {int(k): v for k, v in json.loads(progress.read_text())["points"].items()}
    pf = np.array([min(max(points[i]["pf"], dynamic.PROBABILITY_FLOOR), 1.0)
                   for i in range(s.mean_speed.size)])
    expected = np.maximum.accumulate(pf)                       # enforce_monotone along u0
    np.testing.assert_allclose(s.probability_table[:, iv, ia, ic], expected, rtol=1e-6)
    assert any(1e-3 < p < 3e-2 for p in expected)              # the column crosses the band


def test_every_shipped_dynamic_surface_records_what_made_it():
    files = _dynamic_files()
    assert files, "no shipped dynamic surface"
    for path in files:
        meta = load_surface(path).metadata
        settings = dynamic.Settings(**meta["samples"]["settings"]).check()
        assert dataclasses.asdict(settings) == meta["samples"]["settings"]
        assert meta["samples"]["limit_state_calls"] > 0 and meta["max_cov"] >= 0
        assert {"command", "code_version", "workers"} <= set(meta["provenance"])
