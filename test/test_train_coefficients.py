"""The train's coefficients: rolling moment sourced about the lee rail, converted once."""

import numpy as np
import pytest

from cw_ros.aero.coefficients import RailCoefficientSet, coefficients_for
from cw_ros.vehicles.catalogue import default_vehicle_directory, load_vehicle
from cw_ros.vehicles.quasi_static import GRAVITY, QuasiStaticModel, gust_loads, utilisation


def test_train_rolling_moment_is_converted_from_the_lee_rail_once():
    c = coefficients_for("train")
    assert isinstance(c, RailCoefficientSet)
    psi = np.linspace(0.0, np.pi, 37)
    # by hand: lee-rail curve of the form C90 sin(psi) (1 + b sin 2psi) on the folded angle
    p = np.where(psi > np.pi / 2, np.pi - psi, psi)
    lee = 0.65 * np.sin(p) * (1 + 0.2 * np.sin(2 * p))
    lift = 0.6 * np.sin(p) ** 2
    assert c.lee_rail_moment_coefficient(psi) == pytest.approx(lee, abs=1e-12)
    assert c.rolling_moment_coefficient(psi) == pytest.approx(lee - lift * 0.75 / 4.6, abs=1e-12)
    assert c.as_dict()["lee_rail_lever"] == 0.75


def test_quasi_static_train_unloading_counts_the_lift_once():
    train = load_vehicle(default_vehicle_directory() / "train.yaml")
    model = QuasiStaticModel.from_vehicle(train)
    c = model.coefficients
    u, v0 = 30.0, 160 / 3.6
    over, _ = utilisation(u, v0, 0.0, model, None)
    # independent: windward wheel unloading = M_lee / l_T, dQ/Q = 2 M_lee / (l_T m g)
    v_res = np.hypot(v0, u)
    psi = np.arctan2(u, v0)
    m_lee = 0.5 * 1.225 * v_res ** 2 * 73.0 * 4.6 * c.lee_rail_moment_coefficient(psi)
    expected = 2 * m_lee / (1.5 * 46000.0 * GRAVITY) / 0.9
    assert float(over) == pytest.approx(float(expected), rel=1e-12)
    # the lift counted a second time would exceed it by F_L / (0.9 m g)
    _, lift, _ = gust_loads(u, v0, 0.0, model)
    assert float(over) < float(expected + lift / (0.9 * 46000 * GRAVITY)) - 1e-3


def test_shipped_train_surface_is_built_with_the_converted_moment():
    # as test_surface_build's check of the road classes: rebuild a few nodes with the shipped
    # seed and sample count; the values must match (the surface was rebuilt after the fix)
    from cw_ros.surfaces import load_surface
    from cw_ros.surfaces.build import build_quasi_static_surface

    shipped = load_surface(default_vehicle_directory().parent / "surfaces" / "quasi_static"
                           / "train.npz")
    meta = shipped.metadata
    assert meta["parameters"]["coefficients"]["lee_rail_lever"] == 0.75
    iu, iv, ia = [8, 11], [12, 16], [4, 6]
    s = build_quasi_static_surface(load_vehicle(default_vehicle_directory() / "train.yaml"),
                                   shipped.mean_speed[iu], shipped.vehicle_speed[iv],
                                   shipped.wind_angle[ia], n_samples=meta["samples"],
                                   seed=meta["seed"])
    ref = shipped.probability_table[np.ix_(iu, iv, ia)]
    np.testing.assert_allclose(s.probability_table, ref, rtol=2e-7, atol=1e-30)
