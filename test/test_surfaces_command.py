"""Tests of ``crosswind surfaces build|show`` (tiny grids, so they run in seconds)."""

import numpy as np
import pytest

from cw_ros.commands import main
from cw_ros.surfaces import load_surface

TINY = ["--samples", "40", "--mean-speed-step", "12", "--mean-speed-max", "38",
        "--vehicle-speed-step-kmh", "60", "--vehicle-speed-max-kmh", "120",
        "--wind-angle-step-deg", "90"]


def test_build_writes_a_loadable_surface_per_class(tmp_path, capsys):
    rc = main(["surfaces", "build", "--model", "quasi-static", "--classes", "car", "truck",
               "--out", str(tmp_path), "--seed", "7"] + TINY)
    assert rc == 0
    out = capsys.readouterr().out
    assert "car" in out and "truck" in out
    s = load_surface(tmp_path / "truck.npz")
    np.testing.assert_allclose(s.mean_speed, [2.0, 14.0, 26.0, 38.0])
    np.testing.assert_allclose(s.vehicle_speed * 3.6, [0.0, 60.0, 120.0])
    np.testing.assert_allclose(np.degrees(s.wind_angle), [-90.0, 0.0, 90.0])
    assert s.metadata["samples"] == 40 and s.metadata["seed"] == 7
    assert s.metadata["model"] == "quasi-static"


def test_a_quasi_static_build_never_overwrites_the_shipped_defaults(tmp_path, monkeypatch):
    # the defaults in config/surfaces are built by simulation (hours of CPU); without --out a
    # quasi-static build goes to config/surfaces/quasi_static beside them
    monkeypatch.chdir(tmp_path)
    default = tmp_path / "config" / "surfaces"
    default.mkdir(parents=True)
    (default / "van.npz").write_bytes(b"the shipped default")
    assert main(["surfaces", "build", "--classes", "van"] + TINY) == 0
    assert (default / "van.npz").read_bytes() == b"the shipped default"
    assert load_surface(default / "quasi_static" / "van.npz").metadata["model"] == "quasi-static"


def test_build_is_reproducible_from_its_seed(tmp_path):
    for sub in ("a", "b"):
        assert main(["surfaces", "build", "--classes", "van", "--out", str(tmp_path / sub),
                     "--seed", "3"] + TINY) == 0
    a, b = (load_surface(tmp_path / s / "van.npz") for s in ("a", "b"))
    np.testing.assert_array_equal(a.probability_table, b.probability_table)
    assert main(["surfaces", "build", "--classes", "van", "--out", str(tmp_path / "c"),
                 "--seed", "4"] + TINY) == 0
    c = load_surface(tmp_path / "c" / "van.npz")
    assert not np.array_equal(a.probability_table, c.probability_table)


def test_build_of_the_rail_class_uses_the_track_case(tmp_path):
    assert main(["surfaces", "build", "--classes", "train", "--out", str(tmp_path)] + TINY) == 0
    assert load_surface(tmp_path / "train.npz").conditions == ("straight",)


def test_show_prints_axes_in_kmh_and_degrees_metadata_and_a_table(tmp_path, capsys):
    main(["surfaces", "build", "--classes", "car", "--out", str(tmp_path)] + TINY)
    capsys.readouterr()
    assert main(["surfaces", "show", str(tmp_path / "car.npz")]) == 0
    out = capsys.readouterr().out
    assert "v0 (km/h): 0 60 120" in out
    assert "alpha_w (deg): -90 0 90" in out
    assert '"model": "quasi-static"' in out
    assert "P_G at alpha_w = 0 deg, wet" in out
    assert "critical u0 at P_G=0.005" in out


def test_show_of_a_corrupt_file_fails_with_a_message_naming_it(tmp_path, capsys):
    bad = tmp_path / "car.npz"
    bad.write_bytes(b"PK\x03\x04 not really a zip")
    assert main(["surfaces", "show", str(bad)]) == 1
    assert str(bad) in capsys.readouterr().err


def test_build_refuses_an_unknown_class_and_too_few_samples(tmp_path, capsys):
    with pytest.raises(SystemExit) as info:
        main(["surfaces", "build", "--classes", "tram", "--out", str(tmp_path)])
    assert info.value.code == 2
    assert main(["surfaces", "build", "--classes", "car", "--samples", "1",
                 "--out", str(tmp_path)]) == 1
    assert "--samples" in capsys.readouterr().err


def test_build_reports_a_bad_vehicle_file(tmp_path, capsys):
    (tmp_path / "car.yaml").write_text("vehicle_class: car\nkind: road\nparameters: {}\n")
    rc = main(["surfaces", "build", "--classes", "car", "--vehicles", str(tmp_path),
               "--out", str(tmp_path / "out")] + TINY)
    assert rc == 1
    assert "parameters.mass: required" in capsys.readouterr().err
