"""Tests of cw_ros.surfaces.build: grid values, confidence bounds, provenance, seeds."""

import numpy as np
import pytest
from scipy import stats

from cw_ros.surfaces.build import build_quasi_static_surface, build_surface, class_seed
from cw_ros.vehicles.catalogue import load_catalogue
from cw_ros.vehicles.quasi_static import FRICTION, QuasiStaticModel, failure_probability

U = np.array([8.0, 16.0, 24.0, 32.0])
V = np.array([0.0, 15.0, 30.0])
A = np.deg2rad([-90.0, -30.0, 0.0, 30.0, 90.0])


@pytest.fixture(scope="module")
def van(catalogue):
    return build_quasi_static_surface(catalogue["van"], U, V, A, n_samples=300, seed=5)


def test_grid_values_equal_the_point_model_with_the_same_samples(catalogue, van):
    # Reference: the single-point estimator with the same seed sequence, hence the same
    # coefficient samples (the grid path and the point path share only the physics).
    model = QuasiStaticModel.from_vehicle(catalogue["van"])
    for iu, iv, ia, cond in [(1, 1, 2, "dry"), (2, 0, 3, "wet"), (3, 2, 1, "dry")]:
        rng = np.random.default_rng(class_seed(5, "van"))
        ref = failure_probability(U[iu], V[iv], A[ia], model, FRICTION[cond], 300, rng)
        ic = van.conditions.index(cond)
        assert van.probability_table[iu, iv, ia, ic] == pytest.approx(ref.estimate, rel=1e-9)
        assert van.probability_upper_table[iu, iv, ia, ic] == pytest.approx(ref.upper, rel=1e-9)


def test_upper_bound_is_the_one_sided_clt_bound(van):
    z = stats.norm.ppf(van.metadata["confidence_level"])
    assert z == pytest.approx(1.6448536, rel=1e-6)
    assert np.all(van.probability_upper_table >= van.probability_table)
    assert np.all(van.probability_upper_table <= 1.0)


def test_provenance_is_complete(van):
    meta = van.metadata
    assert meta["model"] == "quasi-static" and meta["samples"] == 300 and meta["seed"] == 5
    assert meta["reference_height"] == 3.0 and meta["roughness_length"] == 0.05
    assert meta["parameters"]["friction"] == {"dry": 0.9, "wet": 0.5}
    assert meta["parameters"]["vehicle"]["parameters"]["mass"] == 1900.0
    assert meta["parameters"]["coefficients"]["estimate"] is True
    assert "date" in meta and "method" in meta
    # the record says what enforcement did: applied exactly when cells were raised, and then
    # how many and where (a raised cell is one the table holds above its raw neighbour below)
    record = meta["monotone_enforced"]
    assert record["applied"] == (record["cells"] + record.get("upper_cells", 0) > 0)
    if record["applied"]:
        table = van.probability_table
        for i_u, i_v, i_a, i_c in record["where"]:
            assert i_u > 0 and table[i_u, i_v, i_a, i_c] == table[i_u - 1, i_v, i_a, i_c]
    assert 0.0 <= meta["max_relative_standard_error"] < 1.0


def test_surface_is_monotone_in_mean_speed_and_wet_is_worse(van):
    p = van.probability_table
    assert np.all(np.diff(p, axis=0) >= 0.0)
    assert np.all(p[..., 1] >= p[..., 0] * (1 - 1e-9))   # rounding where P ~ 1e-99


def test_different_classes_get_different_samples_from_one_seed():
    a = np.random.default_rng(class_seed(1, "car")).standard_normal(3)
    b = np.random.default_rng(class_seed(1, "van")).standard_normal(3)
    assert not np.allclose(a, b)


def test_rail_surface_has_the_track_case(catalogue):
    s = build_quasi_static_surface(catalogue["train"], U, V, A, n_samples=20)
    assert s.conditions == ("straight",)
    assert s.metadata["parameters"]["unloading_limit"] == 0.9


@pytest.mark.parametrize("kw, match", [
    (dict(n_samples=1), "n_samples"),
    (dict(confidence_level=0.4), "confidence_level"),
    (dict(roughness_length=0.0), "roughness_length"),
    (dict(conditions=("icy",)), "unknown road condition 'icy'"),
])
def test_bad_options_are_refused(catalogue, kw, match):
    with pytest.raises(ValueError, match=match):
        build_quasi_static_surface(catalogue["car"], U, V, A, **kw)


def test_unknown_model_names_the_known_ones(catalogue):
    with pytest.raises(ValueError, match="known: quasi-static"):
        build_surface("dynamic", catalogue["car"])


@pytest.mark.parametrize("name", ["car", "truck", "car_light_trailer"])
def test_shipped_quasi_static_surfaces_are_what_the_code_builds(catalogue, name):
    # Rebuild a few nodes with the shipped seed and sample count: the samples do not depend on
    # the grid, so the values must match the shipped file (stored as float32).  The quasi-
    # static surfaces are in config/surfaces/quasi_static/ since the default road files are
    # built by simulation (those are rebuilt in test_shipped_dynamic_surfaces.py).
    from pathlib import Path

    from cw_ros.surfaces import load_surface

    shipped = load_surface(Path(__file__).resolve().parents[1] / "config" / "surfaces"
                           / "quasi_static" / f"{name}.npz")
    meta = shipped.metadata
    iu, iv, ia = [5, 11, 14], [0, 6], [4, 6, 9]
    s = build_quasi_static_surface(catalogue[name], shipped.mean_speed[iu],
                                   shipped.vehicle_speed[iv], shipped.wind_angle[ia],
                                   n_samples=meta["samples"], seed=meta["seed"])
    ref = shipped.probability_table[np.ix_(iu, iv, ia)]
    np.testing.assert_allclose(s.probability_table, ref, rtol=2e-7, atol=1e-30)


@pytest.mark.xfail(strict=True, reason=(
    "known gap: on the shipped surfaces (built by simulation) the bus comes out less "
    "sensitive than the car at 80 km/h (5e-3 on the bound, at 10 m: bus 31.8, car 30.9 m/s), "
    "whereas the dissertation (section 7.4.2, figs. 7.8-7.9) finds the car far less sensitive "
    "than every other road class; the bus's coefficients are estimates (docs/engineer.md); "
    "the quasi-static set put the bus 3.3 m/s above the car"))
def test_shipped_surfaces_rank_the_passenger_car_least_sensitive():
    import math
    from pathlib import Path
    from cw_ros.surfaces import load_surface
    root = Path(__file__).resolve().parents[1] / "config" / "surfaces"
    critical = {}
    for name in ("car", "van", "bus", "truck", "car_trailer", "car_light_trailer"):
        s = load_surface(root / f"{name}.npz")
        u = s.critical_wind_speed(5e-3, 80 / 3.6, 0.0, "dry", upper=True)
        z = s.metadata["reference_height"]
        critical[name] = u * math.log(10 / 0.05) / math.log(z / 0.05)  # at a 10-m anemometer
    assert max(critical, key=critical.get) == "car", critical


def test_a_site_gust_model_replaces_the_half_normal_amplitudes():
    """With a calibrated site model the surface is E[weibull.sf(A_crit)] over the coefficient
    samples; checked against the slow per-sample root finding with scipy's Weibull."""
    from scipy import stats
    from cw_ros.aero.coefficients import coefficients_for
    from cw_ros.surfaces.build import build_quasi_static_surface, class_seed
    from cw_ros.vehicles import quasi_static as qs
    from cw_ros.wind.profile import convert_height
    from cw_ros.wind.site_calibration import GustBin, SiteGustModel

    from pathlib import Path
    root = Path(__file__).resolve().parents[1]
    vehicle = load_catalogue(root / "config" / "vehicles", ["van"])["van"]
    bins = tuple(GustBin(lo, lo + 5.0, 50, 500, 1.8, 0.2 * (lo + 2.5), 1.8, 0.2, 0.19 * lo,
                         0.2 * lo, 0.02, 0.05, 2.0, 0.25) for lo in (5.0, 10.0, 15.0, 20.0))
    model = SiteGustModel(bins, 600.0, 5.0, {"file": "synthetic"}, {"z": 10.0, "z0": 0.05})
    u0 = np.array([8.0, 14.0, 19.0])
    v0, alpha = np.array([0.0, 25.0]), np.array([0.0, 0.5])
    surface = build_quasi_static_surface(vehicle, mean_speed=u0, vehicle_speed=v0,
                                         wind_angle=alpha, n_samples=40, seed=3,
                                         gust_model=model)
    assert surface.metadata["gust_model"]["kind"] == "site"
    assert "site gust model" in surface.metadata["method"]
    coeff = coefficients_for("van")
    factors = coeff.sample_factors(40, np.random.default_rng(class_seed(3, "van")))
    m = qs.QuasiStaticModel.from_vehicle(vehicle, coeff)
    z = coeff.reference_height
    for iu, u in enumerate(u0):
        u_site = float(convert_height(float(u), z, 10.0, 0.05))
        b = model.bin_for(u_site)
        dist = stats.weibull_min(b.weibull_shape, scale=b.weibull_scale)
        for j, v in enumerate(v0):
            for k, a in enumerate(alpha):
                slow = []
                for f in factors:
                    uc = qs.critical_total_wind(v, a, m, 0.9, factors=f, u_start=u, u_max=200)
                    slow.append(dist.sf(max(uc - u, 0.0)))
                p, _ = surface.probability(u, v, a, "dry")
                assert p == pytest.approx(max(np.mean(slow), 1e-12), rel=5e-4, abs=1e-12)


def test_a_gust_model_without_its_height_is_refused():
    from pathlib import Path
    from cw_ros.surfaces.build import build_quasi_static_surface
    from cw_ros.wind.site_calibration import GustBin, SiteGustModel
    root = Path(__file__).resolve().parents[1]
    vehicle = load_catalogue(root / "config" / "vehicles", ["van"])["van"]
    model = SiteGustModel((GustBin(5.0, 10.0, 50, 500, 1.8, 1.5, 1.8, 0.2, 1.4, 1.5, 0.02,
                                   0.05, 2.0, 0.25),), 600.0, 5.0, {}, {})
    with pytest.raises(ValueError, match="site.z"):
        build_quasi_static_surface(vehicle, mean_speed=[5.0, 8.0], vehicle_speed=[0.0, 10.0],
                                   wind_angle=[0.0, 0.5], n_samples=4, gust_model=model)
