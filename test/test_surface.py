"""Tests of cw_ros.surfaces.surface: validation, log interpolation, edges, inverse queries."""

import pathlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from cw_ros.surfaces import PROBABILITY_FLOOR, Surface

U = np.array([10.0, 20.0, 30.0, 40.0])
V = np.array([0.0, 10.0, 20.0])
A = np.array([-np.pi / 2, 0.0, np.pi / 2])
META = {"model": "test", "model_version": "0", "reference_height": 4.0,
        "roughness_length": 0.05}


def _loglinear(u, v, a, c=(0.3, 0.05, -0.4, -16.0)):
    """log P linear in (u, v, alpha): multilinear interpolation of log P reproduces it exactly."""
    return np.exp(c[0] * u + c[1] * v + c[2] * a + c[3])


def _surface(p=None, up=None, meta=None, conditions=("dry", "wet")):
    if p is None:
        uu, vv, aa = np.meshgrid(U, V, A, indexing="ij")
        dry = _loglinear(uu, vv, aa)
        p = np.stack([dry, np.minimum(3 * dry, 1.0)], axis=-1)[..., :len(conditions)]
    if up is None:
        up = np.minimum(2 * p, 1.0)
    return Surface("truck", U, V, A, conditions, p, up, dict(META if meta is None else meta))


def test_grid_nodes_are_returned_exactly():
    s = _surface()
    p, up = s.probability(20.0, 10.0, 0.0, "dry")
    assert p == pytest.approx(_loglinear(20.0, 10.0, 0.0), rel=1e-12)
    assert up == pytest.approx(2 * p, rel=1e-12)


def test_interpolation_is_multilinear_in_log_probability():
    # reference: the closed-form log-linear function the grid was sampled from
    s = _surface()
    rng = np.random.default_rng(1)
    u, v, a = rng.uniform(10, 40, 50), rng.uniform(0, 20, 50), rng.uniform(-1.5, 1.5, 50)
    p, _ = s.probability(u, v, a, "dry")
    np.testing.assert_allclose(p, _loglinear(u, v, a), rtol=1e-10)


def test_inputs_broadcast_and_scalars_give_floats():
    s = _surface()
    p, up = s.probability(np.array([[15.0], [25.0]]), np.array([0.0, 5.0, 10.0]), 0.0, "wet")
    assert p.shape == (2, 3) and up.shape == (2, 3)
    assert isinstance(s.probability(15.0, 0.0, 0.0, "wet")[0], float)


def test_floor_keeps_the_log_finite_and_is_reported_as_the_floor():
    p = np.zeros((4, 3, 3, 1))
    p[3] = 0.5
    s = _surface(p=p, up=p.copy(), conditions=("dry",))
    assert s.probability(10.0, 0.0, 0.0, "dry")[0] == pytest.approx(PROBABILITY_FLOOR)
    # halfway between 1e-12 and 0.5 in log space
    assert s.probability(35.0, 0.0, 0.0, "dry")[0] == pytest.approx(np.sqrt(1e-12 * 0.5))


def test_above_the_grid_the_file_value_is_used_default_one():
    s = _surface()
    assert s.probability(41.0, 5.0, 0.0, "dry") == (1.0, 1.0)
    low = _surface().probability_table * 0.1        # the grid tops out below 0.2
    meta = dict(META, above_range_probability=0.3)
    s = _surface(p=low, up=np.minimum(2 * low, 1.0), meta=meta)
    p, up = s.probability(100.0, 5.0, 0.0, "dry")
    assert p == 0.3 and up >= 0.3


@pytest.mark.parametrize("above", [0.0, 0.05])
def test_above_range_probability_below_the_top_of_the_grid_is_refused(above):
    """Issue 15 item 8: "conservative outside the grid" -- a file may not declare a wind above
    the grid safer than the grid's own top (P_G grows with u0)."""
    low = _surface().probability_table * 0.1
    with pytest.raises(ValueError, match="above_range_probability.*below the grid's largest"):
        _surface(p=low, up=np.minimum(2 * low, 1.0),
                 meta=dict(META, above_range_probability=above))


def test_below_the_grid_the_smallest_mean_speed_holds():
    s = _surface()
    assert s.probability(3.0, 10.0, 0.5, "dry") == s.probability(10.0, 10.0, 0.5, "dry")


def test_vehicle_speed_or_angle_outside_take_the_worst_over_that_axis():
    s = _surface()
    # log P rises with v0 and falls with alpha in the test function: the worst v0 is 20, the
    # worst alpha is -pi/2
    p, _ = s.probability(25.0, 50.0, 0.3, "dry")
    assert p == pytest.approx(_loglinear(25.0, 20.0, 0.3), rel=1e-10)
    p, _ = s.probability(25.0, 5.0, 2.0, "dry")
    assert p == pytest.approx(_loglinear(25.0, 5.0, -np.pi / 2), rel=1e-10)


def test_nan_queries_give_nan_not_a_safe_value():
    s = _surface()
    p, up = s.probability(np.nan, 5.0, 0.0, "dry")
    assert np.isnan(p) and np.isnan(up)


def test_unknown_condition_names_it_and_the_known_ones():
    with pytest.raises(ValueError, match=r"unknown condition 'icy'.*known: dry, wet"):
        _surface().probability(20.0, 0.0, 0.0, "icy")


def test_negative_speeds_are_refused():
    with pytest.raises(ValueError, match="u0 and v0"):
        _surface().probability(-1.0, 0.0, 0.0, "dry")


def test_decreasing_estimates_are_raised_to_the_cumulative_maximum_and_recorded():
    s0 = _surface()
    p = s0.probability_table.copy()
    p[2, 1, 1, 0] = p[1, 1, 1, 0] / 10.0     # a noisy dip along u0
    s = _surface(p=p, up=np.minimum(2 * p, 1.0))
    assert s.probability_table[2, 1, 1, 0] == pytest.approx(p[1, 1, 1, 0])
    record = s.metadata["monotone_enforced"]
    assert record["applied"] is True and record["cells"] == 1
    assert record["where"] == [[2, 1, 1, 0]]
    assert record["max_increase"] == pytest.approx(p[1, 1, 1, 0] * 0.9)
    assert np.all(np.diff(s.probability_table, axis=0) >= 0.0)
    assert _surface().metadata["monotone_enforced"]["applied"] is False


@pytest.mark.parametrize("kw, match", [
    (dict(mean_speed=[10.0, 10.0, 30.0, 40.0]), "mean_speed must be strictly increasing"),
    (dict(vehicle_speed=[0.0, np.nan, 20.0]), "vehicle_speed must be finite"),
    (dict(wind_angle=[0.0]), "wind_angle must be a 1-d axis"),
    (dict(probability=np.full((4, 3, 3, 2), 1.5)), r"probability must lie in \[0, 1\]"),
    (dict(probability=np.full((4, 3, 2, 2), 0.1)), "probability must have shape"),
    (dict(probability_upper=np.full((4, 3, 3, 2), np.inf)), "probability_upper must be finite"),
    (dict(probability_upper=np.zeros((4, 3, 3, 2))), "probability_upper must be >="),
    (dict(conditions=("dry", "dry")), "conditions must be unique"),
    (dict(metadata={"model": "x", "model_version": "0", "roughness_length": 0.05}),
     "reference_height"),
    (dict(metadata=dict(META, roughness_length=-1.0)), "roughness_length"),
    (dict(metadata=dict(META, above_range_probability=2.0)), "above_range_probability"),
    (dict(metadata=dict(META, seed=object())), "JSON-serialisable"),
])
def test_constructor_refuses_bad_data_naming_the_problem(kw, match):
    base = dict(vehicle_class="truck", mean_speed=U, vehicle_speed=V, wind_angle=A,
                conditions=("dry", "wet"), probability=np.full((4, 3, 3, 2), 0.1),
                probability_upper=np.full((4, 3, 3, 2), 0.2), metadata=dict(META))
    base.update(kw)
    with pytest.raises(ValueError, match=match):
        Surface(**base)


def test_critical_wind_speed_inverts_the_log_linear_interpolant_exactly():
    # log P = 0.3 u + 0.05 v - 0.4 a - 16  ->  u = (log p - 0.05 v + 0.4 a + 16) / 0.3
    s = _surface()
    for p in (1e-4, 1e-3, 1e-2):
        expected = (np.log(p) - 0.05 * 10.0 + 16.0) / 0.3
        assert s.critical_wind_speed(p, 10.0, 0.0, "dry") == pytest.approx(expected, rel=1e-10)
    v = np.array([0.0, 10.0, 20.0])
    out = s.critical_wind_speed(1e-3, v, 0.0, "dry")
    np.testing.assert_allclose(out, (np.log(1e-3) - 0.05 * v + 16.0) / 0.3, rtol=1e-10)


def test_critical_wind_speed_edges_are_conservative():
    s = _surface()
    # already reached at the smallest u0 -> 0 (the value at u0 = 10 m/s holds below it)
    assert s.critical_wind_speed(1e-7, 20.0, -np.pi / 2, "dry") == 0.0
    # never reached inside the grid -> the top of the grid, since P = 1 above it
    assert s.critical_wind_speed(0.9, 0.0, np.pi / 2, "dry") == 40.0
    low = s.probability_table * 0.1
    s = _surface(p=low, up=np.minimum(2 * low, 1.0),
                 meta=dict(META, above_range_probability=0.5))
    assert np.isnan(s.critical_wind_speed(0.9, 0.0, np.pi / 2, "dry"))
    # the upper bound reaches a level earlier than the estimate
    s = _surface()
    assert s.critical_wind_speed(1e-3, 10.0, 0.0, "dry", upper=True) < \
        s.critical_wind_speed(1e-3, 10.0, 0.0, "dry")
    with pytest.raises(ValueError, match="p must be in"):
        s.critical_wind_speed(0.0, 10.0, 0.0, "dry")


def test_max_vehicle_speed_stops_before_a_non_monotone_bump():
    # P_G low at v0 = 0 and 20 m/s but high at 10 m/s: a limit of 20 m/s would let vehicles
    # drive at 10 m/s, so the answer must lie below 10 m/s.
    p = np.full((4, 3, 3, 1), 1e-4)
    p[:, 1, :, 0] = 1e-1
    s = _surface(p=p, up=p.copy(), conditions=("dry",))
    v = s.max_vehicle_speed(1e-2, 20.0, 0.0, "dry")
    # log-linear from 1e-4 at 0 to 1e-1 at 10: P = 1e-2 at v = 20/3 m/s; scan step 0.25
    assert 20.0 / 3.0 - 0.25 <= v <= 20.0 / 3.0
    assert s.max_vehicle_speed(1.0, 20.0, 0.0, "dry") == 20.0
    p[:, 0, :, 0] = 0.5
    s = _surface(p=p, up=p.copy(), conditions=("dry",))
    assert np.isnan(s.max_vehicle_speed(1e-2, 20.0, 0.0, "dry"))


@settings(max_examples=40, deadline=None)
@given(hnp.arrays(np.float64, (4, 3, 3, 1), elements=st.floats(0.0, 1.0)),
       st.floats(0.0, 60.0), st.floats(0.0, 30.0), st.floats(-2.0, 2.0))
def test_any_valid_table_gives_bounded_ordered_probabilities(table, u0, v0, alpha):
    s = _surface(p=table, up=np.minimum(table * 1.5 + 1e-3, 1.0), conditions=("dry",))
    p, up = s.probability(u0, v0, alpha, "dry")
    assert PROBABILITY_FLOOR * (1 - 1e-9) <= p <= up * (1 + 1e-12) <= 1.0 + 1e-12
    # monotone in u0 after enforcing
    assert s.probability(u0 + 1.0, v0, alpha, "dry")[0] >= p * (1 - 1e-12)


def test_interpolation_agrees_with_scipy_regular_grid_interpolator_on_log_p():
    # independent reference: scipy.interpolate.RegularGridInterpolator (method "linear") on
    # log max(P, 1e-12) of a random monotone table
    from scipy.interpolate import RegularGridInterpolator

    rng = np.random.default_rng(42)
    table = np.sort(10.0 ** rng.uniform(-14, 0, (4, 3, 3, 1)), axis=0)
    s = _surface(p=table, up=table.copy(), conditions=("dry",))
    ref = RegularGridInterpolator((U, V, A), np.log(np.maximum(table[..., 0], 1e-12)))
    pts = np.column_stack([rng.uniform(10, 40, 200), rng.uniform(0, 20, 200),
                           rng.uniform(-np.pi / 2, np.pi / 2, 200)])
    p, _ = s.probability(pts[:, 0], pts[:, 1], pts[:, 2], "dry")
    np.testing.assert_allclose(np.log(p), ref(pts), rtol=1e-12, atol=1e-12)


SHIPPED = pathlib.Path(__file__).resolve().parents[1] / "config" / "surfaces"


@settings(max_examples=300, deadline=None)
@given(name=st.sampled_from(["car", "van", "bus", "truck", "car_trailer", "car_light_trailer",
                             "train"]),
       u=st.floats(0.0, 60.0), v=st.floats(0.0, 80.0), a=st.floats(-3.5, 3.5),
       wet=st.booleans())
def test_scalar_fast_path_equals_the_array_path_at_random_points(name, u, v, a, wet):
    """Issue 11 item 4: the live engine asks single points (the plain-Python scalar path);
    it must give what the array path (the reference-tested one) gives, inside and outside
    the grid, to rounding."""
    s = _shipped(name)
    condition = s.conditions[-1] if wet else s.conditions[0]
    scalar = s.probability(u, v, a, condition)
    array = s.probability(np.array([u]), np.array([v]), np.array([a]), condition)
    assert isinstance(scalar[0], float)
    for x, y in zip(scalar, array):
        assert x == pytest.approx(float(y[0]), rel=1e-12, abs=1e-300)


@settings(max_examples=300, deadline=None)
@given(name=st.sampled_from(["car", "van", "bus", "truck", "car_trailer", "car_light_trailer",
                             "train"]),
       u=st.floats(0.0, 60.0), a=st.floats(-np.pi / 2, np.pi / 2), level=st.floats(-5.0, 0.0),
       wet=st.booleans(), upper=st.booleans())
def test_speed_limit_scan_agrees_with_scipy_on_the_shipped_surfaces(name, u, a, level, wet,
                                                                    upper):
    """max_vehicle_speed (its node-column fast path inside the grid, the array path outside)
    against the scan done with scipy's RegularGridInterpolator on log P: the speed before
    the first scanned speed (0.25 m/s apart, plus the grid's nodes) where P_G > p.  Angles
    as the engine asks them, folded into the surfaces' [-pi/2, pi/2]."""
    from scipy.interpolate import RegularGridInterpolator

    s = _shipped(name)
    condition = s.conditions[-1] if wet else s.conditions[0]
    p = 10.0 ** level
    got = s.max_vehicle_speed(p, u, a, condition, upper=upper)
    scan = np.union1d(np.arange(s.vehicle_speed[0], s.vehicle_speed[-1], 0.25), s.vehicle_speed)
    table = (s.probability_upper_table if upper else s.probability_table)[
        ..., s.conditions.index(condition)]
    if u > s.mean_speed[-1]:   # above the grid: the surface's documented conservative value
        values = np.maximum(s.above_range_probability, np.exp(RegularGridInterpolator(
            (s.mean_speed, s.vehicle_speed, s.wind_angle),
            np.log(np.maximum(table, PROBABILITY_FLOOR)))((s.mean_speed[-1], scan, a)))) \
            if upper else np.full(scan.size, s.above_range_probability)
    else:
        ref = RegularGridInterpolator((s.mean_speed, s.vehicle_speed, s.wind_angle),
                                      np.log(np.maximum(table, PROBABILITY_FLOOR)))
        values = np.exp(ref(np.column_stack([np.full(scan.size, max(u, s.mean_speed[0])),
                                             scan, np.full(scan.size, a)])))
    above = np.nonzero(values > p)[0]
    expected = float(s.vehicle_speed[-1]) if above.size == 0 else \
        (np.nan if above[0] == 0 else float(scan[above[0] - 1]))
    assert got == expected or (np.isnan(got) and np.isnan(expected))


_SHIPPED_CACHE = {}


def _shipped(name):
    if name not in _SHIPPED_CACHE:
        from cw_ros.surfaces import load_surface
        _SHIPPED_CACHE[name] = load_surface(SHIPPED / f"{name}.npz")
    return _SHIPPED_CACHE[name]
