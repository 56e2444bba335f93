"""Tests of cw_ros.surfaces.io: round trips, atomic writes, refusal of bad or corrupt files."""

import json
import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cw_ros.surfaces import FORMAT_VERSION, Surface, SurfaceError, load_surface, save_surface
from cw_ros.surfaces.io import KEYS

SHIPPED = Path(__file__).resolve().parents[1] / "config" / "surfaces"
ROAD = ("car", "van", "bus", "truck", "car_trailer", "car_light_trailer")
META = {"model": "test", "model_version": "0", "reference_height": 4.0,
        "roughness_length": 0.05, "seed": 1}


def _surface():
    rng = np.random.default_rng(0)
    p = np.sort(rng.uniform(0, 0.5, (3, 2, 3, 2)), axis=0)
    return Surface("van", [5.0, 10.0, 20.0], [0.0, 20.0], [-1.5, 0.0, 1.5], ("dry", "wet"),
                   p, np.minimum(p * 1.3 + 1e-4, 1.0), dict(META))


def _arrays(surface):
    return {
        "format_version": np.asarray(FORMAT_VERSION), "vehicle_class": np.asarray("van"),
        "mean_speed": surface.mean_speed, "vehicle_speed": surface.vehicle_speed,
        "wind_angle": surface.wind_angle, "conditions": np.asarray(surface.conditions),
        "probability": surface.probability_table,
        "probability_upper": surface.probability_upper_table,
        "metadata": np.asarray(json.dumps(surface.metadata)),
    }


def _write(path, arrays):
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)
    return path


def test_round_trip_keeps_every_value(tmp_path):
    s = _surface()
    path = tmp_path / "van.npz"
    save_surface(s, path)
    r = load_surface(path)
    assert r.vehicle_class == "van" and r.conditions == ("dry", "wet")
    for name in ("mean_speed", "vehicle_speed", "wind_angle", "probability_table",
                 "probability_upper_table"):
        np.testing.assert_array_equal(getattr(r, name), getattr(s, name))
    assert r.metadata == s.metadata


def test_float32_storage_keeps_order_and_seven_digits(tmp_path):
    s = _surface()
    path = tmp_path / "van.npz"
    save_surface(s, path, probability_dtype=np.float32)
    r = load_surface(path)
    np.testing.assert_allclose(r.probability_table, s.probability_table, rtol=1e-7)
    assert np.all(r.probability_upper_table >= r.probability_table)


def test_save_is_atomic_and_leaves_no_temporary_file(tmp_path):
    path = tmp_path / "van.npz"
    path.write_bytes(b"old")
    save_surface(_surface(), path)
    assert sorted(os.listdir(tmp_path)) == ["van.npz"]
    assert load_surface(path).vehicle_class == "van"


def test_a_failed_save_keeps_the_old_file(tmp_path):
    path = tmp_path / "van.npz"
    save_surface(_surface(), path)
    before = path.read_bytes()
    with pytest.raises(ValueError, match="probability_dtype"):
        save_surface(_surface(), path, probability_dtype=np.int8)
    assert path.read_bytes() == before and sorted(os.listdir(tmp_path)) == ["van.npz"]


def test_truncated_file_gives_surface_error_naming_the_file(tmp_path):
    path = tmp_path / "van.npz"
    save_surface(_surface(), path)
    data = path.read_bytes()
    for cut in (10, len(data) // 2, len(data) - 30):
        bad = tmp_path / f"cut{cut}.npz"
        bad.write_bytes(data[:cut])
        with pytest.raises(SurfaceError, match=str(bad)):
            load_surface(bad)


def test_garbage_and_missing_files_give_surface_error(tmp_path):
    junk = tmp_path / "junk.npz"
    junk.write_bytes(os.urandom(2000))
    with pytest.raises(SurfaceError, match="junk.npz"):
        load_surface(junk)
    with pytest.raises(SurfaceError, match="no such file"):
        load_surface(tmp_path / "none.npz")
    npy = tmp_path / "bare.npz"
    with open(npy, "wb") as fh:
        np.save(fh, np.zeros(3))
    with pytest.raises(SurfaceError, match="not an .npz archive"):
        load_surface(npy)


def test_flipped_bytes_inside_the_archive_give_surface_error(tmp_path):
    path = tmp_path / "van.npz"
    save_surface(_surface(), path)
    data = bytearray(path.read_bytes())
    for i in range(200, 220):
        data[i] ^= 0xFF
    path.write_bytes(bytes(data))
    with pytest.raises(SurfaceError, match="van.npz"):
        load_surface(path)


@pytest.mark.parametrize("edit, match", [
    (lambda a: a.pop("metadata"), "missing key.*metadata"),
    (lambda a: a.update(extra=np.zeros(1)), "unknown key.*extra"),
    (lambda a: a.update(format_version=np.asarray(2)), "unknown format_version 2"),
    (lambda a: a.update(metadata=np.asarray("{not json")), "not valid JSON"),
    (lambda a: a.update(metadata=np.asarray("[1, 2]")), "JSON object"),
    (lambda a: a.update(metadata=np.asarray(json.dumps({"model": "x"}))), "model_version"),
    (lambda a: a.update(mean_speed=np.array([5.0, 20.0, 10.0])), "strictly increasing"),
    (lambda a: a.update(wind_angle=np.array([-1.5, np.nan, 1.5])), "wind_angle must be finite"),
    (lambda a: a.update(probability=np.full((3, 2, 3, 2), np.nan)), "probability must be finite"),
    (lambda a: a.update(probability=np.full((3, 2, 3, 2), -0.1)), r"\[0, 1\]"),
    (lambda a: a.update(probability_upper=np.zeros((3, 2, 3, 2))), "probability_upper must be >="),
    (lambda a: a.update(probability=np.zeros((3, 2, 3))), "must have shape"),
    (lambda a: a.update(conditions=np.array([1, 2])), "conditions must be a 1-d unicode"),
    (lambda a: a.update(vehicle_class=np.array(["a", "b"])), "vehicle_class must be a unicode"),
    (lambda a: a.update(mean_speed=np.array([5, 10, 20])), "mean_speed must be floating"),
])
def test_invalid_contents_are_refused_naming_file_and_problem(tmp_path, edit, match):
    arrays = _arrays(_surface())
    edit(arrays)
    path = _write(tmp_path / "van.npz", arrays)
    with pytest.raises(SurfaceError, match=match) as info:
        load_surface(path)
    assert str(path) in str(info.value)


def test_object_arrays_are_refused_without_unpickling(tmp_path):
    arrays = _arrays(_surface())
    arrays["metadata"] = np.array([{"model": "x"}], dtype=object)   # would need pickle
    path = tmp_path / "van.npz"
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)
    with pytest.raises(SurfaceError, match="van.npz"):
        load_surface(path)


def test_format_keys_are_the_documented_ones():
    assert set(KEYS) == set(_arrays(_surface()))


@pytest.mark.parametrize("folder, model", [("", "dynamic"), ("quasi_static", "quasi-static")])
@pytest.mark.parametrize("name", ROAD)
def test_shipped_road_surfaces_load_and_describe_themselves(name, folder, model):
    path = SHIPPED / folder / f"{name}.npz"
    s = load_surface(path)
    assert s.vehicle_class == name and s.conditions == ("dry", "wet")
    assert s.wind_angle[0] == pytest.approx(-np.pi / 2) and s.wind_angle[-1] == pytest.approx(
        np.pi / 2)
    meta = s.metadata
    for key in ("model", "model_version", "method", "samples", "seed", "date",
                "confidence_level", "reference_height", "roughness_length",
                "monotone_enforced", "above_range_probability", "parameters"):
        assert key in meta, key
    assert meta["model"] == model and meta["above_range_probability"] == 1.0
    assert np.all(np.diff(s.probability_table, axis=0) >= 0.0)
    if model == "quasi-static":
        # a wet road is never safer than a dry one in the quasi-static balance (the friction
        # limit only adds a mode); float32 storage: tiny tolerance.  Not asserted of the
        # dynamic files: their dry and wet columns are separate estimates (wet below dry by
        # noise at small P_G), and one column of the van is dry above wet throughout (80
        # km/h, 45 deg: P_G 0.18 dry, 0.09 wet at 14 m/s; docs/engineer.md)
        assert np.all(s.probability_table[..., 1] >= s.probability_table[..., 0] * (1 - 1e-6))


def test_shipped_surfaces_are_small():
    total = sum((SHIPPED / f"{n}.npz").stat().st_size for n in ROAD)
    assert total < 400_000


@settings(max_examples=150, deadline=None)
@given(st.integers(0, 10 ** 9), st.lists(st.tuples(st.integers(0, 10 ** 9), st.integers(0, 255)),
                                         min_size=0, max_size=6), st.booleans())
def test_any_corruption_gives_a_surface_or_surface_error_never_a_raw_exception(
        tmp_path_factory, cut, flips, from_end):
    # property: truncating the shipped truck surface anywhere and overwriting a few bytes
    # (near the start or in the central directory at the end) never lets a zipfile, zlib,
    # numpy or tokenize exception escape load_surface
    data = bytearray((SHIPPED / "truck.npz").read_bytes())
    for pos, byte in flips:
        pos %= len(data)
        data[len(data) - 1 - pos % 2000 if from_end else pos] = byte
    data = data[:len(data) - cut % len(data)] if cut % 3 == 0 else data
    path = tmp_path_factory.mktemp("c") / "truck.npz"
    path.write_bytes(bytes(data))
    try:
        s = load_surface(path)
    except SurfaceError as exc:
        assert str(path) in str(exc)
    else:
        assert s.vehicle_class == "truck"
