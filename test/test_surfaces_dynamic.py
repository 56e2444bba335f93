"""Surfaces by simulation (cw_ros.surfaces.limit_state, cw_ros.surfaces.dynamic)."""

import dataclasses
import json
import subprocess
import sys
import warnings

import numpy as np
import pytest

import cw_ros
from cw_ros.reliability import line_sampling, monte_carlo, subset_simulation
from cw_ros.surfaces import dynamic
from cw_ros.surfaces.io import load_surface
from cw_ros.surfaces.limit_state import GustLimitState
from cw_ros.vehicles.catalogue import default_vehicle_directory, load_catalogue
from cw_ros.vehicles.ranking import load_model
from cw_ros.vehicles.road_vehicle import FRICTION

CATALOGUE = load_catalogue(default_vehicle_directory(), ["car", "truck"])
TINY = dict(mean_speed=np.array([20.0, 28.0]), vehicle_speed=np.array([60.0, 100.0]) / 3.6,
            wind_angle=np.deg2rad([0.0, 30.0]), conditions=("wet",),
            settings=dynamic.Settings(lines=4, max_lines=4, target_cov=0.99, check_points=2,
                                      subset_samples=20))


def test_g_of_a_sample_does_not_depend_on_its_batch_and_keeps_its_sign():
    ls = GustLimitState(load_model(CATALOGUE["truck"]), 24.0, 80 / 3.6, 0.0, 0.5)
    u = np.random.default_rng(5).standard_normal((6, ls.variables.dim))
    u[:, 0] = np.linspace(-1.0, 3.5, 6)   # from safe to failing amplitudes
    x = ls.variables.to_physical(u)
    batch = ls(x)
    alone = np.array([ls(x[i:i + 1])[0] for i in range(6)])
    np.testing.assert_array_equal(batch, alone)
    raw = ls.modes(x)["combined"]
    assert np.all((batch <= 0.0) == (raw <= 0.0))       # same failure set
    assert np.all(batch[raw <= 0.0] < 0.0)               # strictly negative inside it
    assert (raw > 0).any() and (raw <= 0).any()


@pytest.mark.slow
def test_line_sampling_and_subset_simulation_agree_with_crude_monte_carlo():
    # the car at 60 km/h, dry, u0 = 24 m/s: P_G near 1.5e-2, where 2000 crude Monte Carlo
    # samples (about 30 failures) are affordable; the reference is independent of the
    # direction, the roots and the Markov chains of the other two methods
    ls = GustLimitState(load_model(CATALOGUE["car"]), 24.0, 60 / 3.6, 0.0, 0.9)
    mc = monte_carlo(ls, ls.variables, 2000, rng=11)
    lsr = line_sampling(ls, ls.variables, 40, rng=12, direction=np.eye(ls.variables.dim)[0],
                        check_points=5, xtol=1e-3)
    ss = subset_simulation(ls, ls.variables, 400, rng=13)
    assert 3e-3 < mc.pf < 5e-2
    for r in (lsr, ss):
        # the two confidence intervals overlap
        assert r.ci[0] <= mc.ci[1] and mc.ci[0] <= r.ci[1], (r.method, r.pf, r.ci, mc.ci)
        assert np.isfinite(r.cov) and r.cov < 0.5


def _build(tmp_path, name, **options):
    return dynamic.build_dynamic_surface(CATALOGUE["truck"], tmp_path / name, TINY["mean_speed"],
                                         TINY["vehicle_speed"], TINY["wind_angle"],
                                         TINY["conditions"], TINY["settings"], seed=3,
                                         **options)


def _same(a, b):
    for key in ("probability_table", "probability_upper_table", "mean_speed"):
        np.testing.assert_array_equal(getattr(a, key), getattr(b, key))
    ma, mb = dict(a.metadata), dict(b.metadata)
    ma.pop("date")
    mb.pop("date")
    assert json.dumps(ma, sort_keys=True) == json.dumps(mb, sort_keys=True)


@pytest.mark.slow
def test_resumed_build_and_two_workers_give_the_uninterrupted_surface(tmp_path):
    whole = _build(tmp_path, "whole.npz")
    assert _build(tmp_path, "resumed.npz", max_points=1) is None   # interrupted
    progress = sorted((tmp_path / "resumed.npz.progress").glob("*.json"))
    assert len(progress) == 4
    assert all(len(json.loads(p.read_text())["points"]) == 1 for p in progress)
    _same(whole, _build(tmp_path, "resumed.npz"))
    _same(whole, _build(tmp_path, "two.npz", workers=2))
    assert whole.metadata["model"] == "dynamic"
    assert whole.metadata["samples"]["limit_state_calls"] > 0


def test_a_progress_file_of_other_settings_is_refused(tmp_path):
    _build(tmp_path, "a.npz", max_points=0)
    p = tmp_path / "a.npz.progress" / "v0_a0_c0.json"
    p.write_text(json.dumps({"key": "other", "points": {}}))
    with pytest.raises(ValueError, match="other settings"):
        _build(tmp_path, "a.npz")


@pytest.mark.slow
def test_command_line_ci_preset_writes_a_dynamic_surface(tmp_path):
    out = subprocess.run([sys.executable, "-m", "cw_ros.commands", "surfaces", "build",
                          "--model", "dynamic", "--preset", "ci", "--classes", "truck",
                          "--out", str(tmp_path), "--workers", "2"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    s = load_surface(tmp_path / "truck.npz")
    assert s.metadata["model"] == "dynamic" and s.metadata["preset"] == "ci"
    assert "reference height" in s.metadata["u0_height"]
    # what made the file: the command as typed and the code it ran
    prov = s.metadata["provenance"]
    assert prov["command"] == ("crosswind surfaces build --model dynamic --preset ci --classes "
                               f"truck --out {tmp_path} --workers 2")
    assert prov["workers"] == 2 and prov["code_version"].startswith(cw_ros.__version__)
    assert not (tmp_path / "truck.npz.progress").exists()
    # P_G grows with u0 (18 -> 30 m/s) at every (v0, alpha_w, condition)
    assert np.all(s.probability_table[1] >= s.probability_table[0])
    assert s.probability_table[1].max() > 1e-3


class _TwoBranches:
    """g = min(3 - u1, u1 + 3.5) in 3 standard normals: two branches on opposite sides."""

    def __init__(self):
        from cw_ros.reliability import StochasticModel, normal
        self.variables = StochasticModel([normal(0, 1, name=n) for n in ("A", "b", "c")])
        self.n_calls = 0

    def __call__(self, x):
        self.n_calls += len(x)
        return np.minimum(3.0 - x[:, 0], x[:, 0] + 3.5)


def test_a_point_whose_lines_cross_twice_is_handed_over_to_subset_simulation():
    from scipy import stats
    pf_exact = stats.norm.sf(3.0) + stats.norm.sf(3.5)     # closed form
    rec = dynamic.estimate_point(_TwoBranches(), np.random.default_rng(2),
                                 dynamic.Settings(lines=10, max_lines=10, check_points=5,
                                                  subset_samples=1000))
    assert rec["multiple_crossings"] == 10
    assert rec["method"] == "subset_simulation"
    # subset simulation reaches both branches here (both are among the seeds of every level)
    assert abs(rec["pf"] - pf_exact) <= 3 * rec["cov"] * rec["pf"]


def test_fast_records_keep_the_failure_set():
    # fast: each sample ends SETTLE s after its own gust or at its first failure; the full
    # 14-s record is the reference (measured: 0 sign changes in 864 samples of six classes)
    for name, u0 in (("truck", 24.0), ("car", 22.0)):
        ls = GustLimitState(load_model(CATALOGUE[name]), u0, 80 / 3.6, 0.0, 0.5)
        u = np.random.default_rng(9).standard_normal((24, ls.variables.dim))
        u[:, 0] = np.linspace(-1.0, 4.0, 24)
        x = ls.variables.to_physical(u)
        full = ls.modes(x, fast=False)["combined"]
        fast = ls(x)
        assert (full > 0).any() and (full <= 0).any()
        np.testing.assert_array_equal(fast > 0.0, full > 0.0)
        np.testing.assert_allclose(fast[full > 0], full[full > 0], rtol=0, atol=1e-12)
        assert ls.durations(x).min() < ls.t[-1]


def test_screen_gives_line_samplings_estimate_where_the_mean_wind_fails():
    # the truck at 40 m/s, 80 km/h, wet: every line fails at its near end
    ls = GustLimitState(load_model(CATALOGUE["truck"]), 40.0, 80 / 3.6, 0.0, 0.5)
    base = dynamic.Settings(lines=6, max_lines=6, check_points=3)
    screened = dynamic.estimate_point(ls, np.random.default_rng(4), base)
    plain = dynamic.estimate_point(ls, np.random.default_rng(4),
                                   dynamic.Settings(lines=6, max_lines=6, check_points=3,
                                                    screen=False))
    assert screened["method"] == "line_sampling (grid fails)"
    assert screened["n_calls"] == 6 * 3 < plain["n_calls"]
    assert plain["method"] == "line_sampling"
    assert screened["pf"] == pytest.approx(plain["pf"], abs=1e-12) and plain["pf"] > 1 - 1e-9


RAIL = load_catalogue(default_vehicle_directory(), ["train"])["train"]


def _rail_vehicle():
    from cw_ros.vehicles.rail_vehicle import RailVehicle
    return RailVehicle.from_vehicle(RAIL)


def test_rail_long_gust_unloading_is_the_quasi_static_one():
    # a 60-s gust: no dynamics left, so the rail limit state's unloading (0.9 - g, eq. 5.5)
    # is the steady one at the peak wind: the multibody model's static equilibrium
    # (rail_vehicle.static_equilibrium, same suspension) within 1 %, and the rigid
    # quasi-static model of the shipped quasi-static surfaces (rail_curve_unloading) below it
    # by the body's shift and roll on its springs (10-20 % for the coach, its docstring)
    from cw_ros.vehicles import rail_vehicle as rv
    from cw_ros.vehicles.quasi_static import QuasiStaticModel, rail_curve_unloading
    vehicle = _rail_vehicle()
    qs = QuasiStaticModel.from_vehicle(RAIL)
    for track in ("straight", "curve_inner", "curve_outer"):
        ls = dynamic.RailGustLimitState(vehicle, 16.0, 160 / 3.6, 0.0, track, t_cap=60.0)
        x = np.array([[12.0, 60.0] + [0.0] * (ls.variables.dim - 2)])
        dq = 0.9 - ls(x)[0]
        f = ls.factors(x)[0]
        # the loads of inner-side wind, flipped by hand for the outer side (Zhang 2015,
        # figure 4.28: wind from the outer side pushes towards the inner rail)
        exc = rv.excitation_from_wind(np.array([[28.0, 28.0]]), 160 / 3.6, 0.0,
                                      ls.coefficients, ls.a_y[0], ls.a_z[0], factors=f[None])
        side_force, lift, roll = exc[0, 0, :3] * np.array([ls.wind_side, 1.0, ls.wind_side])
        _, q_out, q_in = rv.static_equilibrium(vehicle, side_force, lift, roll, a_y=ls.a_y[0],
                                               a_z=ls.a_z[0])
        q_windward = q_in if ls.wind_side > 0 else q_out
        assert dq == pytest.approx(1.0 - q_windward / (0.5 * vehicle.mass * 9.80665), rel=0.01)
        rigid = rail_curve_unloading(28.0, 160 / 3.6, 0.0, qs, vehicle.cg_height,
                                     ls.curvature, ls.cant, ls.wind_side, factors=f)
        assert 1.0 < dq / rigid < 1.3, (track, dq, rigid)


def test_rail_curve_wind_side_orders_the_unloading_as_figure_6_21():
    # Zhang (2015) section 4.2 (figure 4.28, text line 2068) and figure 6.21: with cant
    # deficiency (160 km/h on R = 2000 m, 100 mm: a_y = +0.33 m/s^2) wind from the inner side
    # (blowing outwards, with the unbalanced acceleration) unloads its windward wheels more than
    # on straight track and wind from the outer side less; with cant excess (a standing or slow
    # train: a_y < 0) the other way round.  Per sample, on common random inputs.  (Until this
    # test the outer-side limit state read the leeward wheels: it never failed.)
    vehicle = _rail_vehicle()
    rng = np.random.default_rng(7)
    for v0, worse, better in ((160 / 3.6, "curve_inner", "curve_outer"),
                              (0.0, "curve_outer", "curve_inner"),
                              (80 / 3.6, "curve_outer", "curve_inner")):
        cases = {t: dynamic.RailGustLimitState(vehicle, 24.0, v0, 0.0, t)
                 for t in ("straight", "curve_inner", "curve_outer")}
        u = rng.standard_normal((12, cases["straight"].variables.dim))
        x = cases["straight"].variables.to_physical(u)
        dq = {t: 0.9 - ls(x) for t, ls in cases.items()}
        assert np.all(dq[worse] > dq["straight"] + 0.02), (v0, dq)
        assert np.all(dq[better] < dq["straight"] - 0.02), (v0, dq)


def test_rail_acceleration_raises_and_braking_lowers_the_failure_probability():
    # figure 6.3: P_G(acceleration) > P_G(constant speed) > P_G(deceleration), from the
    # higher relative wind of the faster train; per sample and for the estimate (the same
    # lines for the three: common random numbers)
    vehicle = _rail_vehicle()
    x = None
    g, pf = {}, {}
    for a in (1.0, 0.0, -1.0):
        ls = dynamic.RailGustLimitState(vehicle, 24.0, 160 / 3.6, 0.0, "straight",
                                        acceleration=a)
        if x is None:
            u = np.random.default_rng(3).standard_normal((8, ls.variables.dim))
            u[:, 0] = np.linspace(0.5, 3.5, 8)
            x = ls.variables.to_physical(u)
        g[a] = ls(x)
        pf[a] = dynamic.estimate_point(ls, np.random.default_rng(8), dynamic.Settings(
            lines=10, max_lines=10, check_points=3))["pf"]
    assert np.all(g[1.0] < g[0.0]) and np.all(g[0.0] < g[-1.0])
    assert pf[1.0] > pf[0.0] > pf[-1.0] > 0.0, pf


def test_rail_ci_build_covers_straight_track_and_both_curve_sides(tmp_path):
    p = dynamic.RAIL_PRESETS["ci"]
    s = dynamic.build_dynamic_surface(RAIL, tmp_path / "train.npz", p["mean_speed"],
                                      p["vehicle_speed"], p["wind_angle"],
                                      settings=p["settings"], seed=5)
    assert s.conditions == ("straight", "curve_inner", "curve_outer")
    assert s.metadata["model"] == "dynamic"
    assert s.metadata["parameters"]["tracks"]["curve_inner"]["cant"] == 0.1
    table = s.probability_table
    assert np.all(table[1] >= table[0])            # P_G grows with u0
    # figure 6.21: on the curve at speed (200 km/h: cant deficiency, a_y = +0.89 m/s^2) wind
    # from the inner side is worse; at 120 km/h (a_y = -0.10 m/s^2, nearly balanced) the
    # outer side fails too, as on straight track (model 0.1 read the outer side's leeward
    # wheels and never failed there)
    assert np.all(table[:, 1, :, 1] >= table[:, 1, :, 2])
    assert np.all(table[:, 0, :, 2] > 0.1 * table[:, 0, :, 0])
    with pytest.raises(ValueError, match="track case"):
        dynamic.build_dynamic_surface(RAIL, tmp_path / "x.npz", p["mean_speed"],
                                      p["vehicle_speed"], p["wind_angle"], ("wet",))


def _site_model(scale):
    from cw_ros.wind.site_calibration import GustBin, SiteGustModel
    b = GustBin(10.0, 40.0, 10, 500, 2.0, scale, 2.0, scale / 20.0, 3.0, 3.0, 0.02, 0.05,
                2.0, 0.3)
    return SiteGustModel(bins=(b,), block_s=600.0, bin_width=30.0, site={"z": 2.5, "z0": 0.05})


def test_site_gust_model_replaces_the_half_normal_amplitude(tmp_path):
    # section 7.2: the site's Weibull amplitudes (here one bin, shape 2, given scale) instead
    # of eq. 2.74; larger site gusts give larger P_G at every grid point (same lines)
    from scipy import stats
    surfaces = {}
    for scale in (6.0, 12.0):
        settings = dynamic.Settings(lines=4, max_lines=4, target_cov=0.99, check_points=2,
                                    subset_samples=20, gust_model=json.dumps(
                                        _site_model(scale).to_json()))
        amplitudes, meta = dynamic.site_amplitudes(settings, "truck", [20.0, 28.0], 0.05)
        assert meta["kind"] == "site" and meta["section"] == "7.2"
        ls = dynamic.make_limit_state("road", load_model(CATALOGUE["truck"]), 20.0, 80 / 3.6,
                                      0.0, "wet", 0.05, settings, amplitudes[0])
        q = np.array([0.1, 0.5, 0.9])
        np.testing.assert_allclose(ls.variables.variables[0].distribution.ppf(q),
                                   stats.weibull_min(2.0, scale=scale).ppf(q), rtol=1e-12)
        surfaces[scale] = dynamic.build_dynamic_surface(
            CATALOGUE["truck"], tmp_path / f"s{scale}.npz", np.array([20.0, 28.0]),
            np.array([80.0, 100.0]) / 3.6, np.deg2rad([0.0, 30.0]), ("wet",), settings, seed=3)
        assert surfaces[scale].metadata["gust_model"]["kind"] == "site"
    assert np.all(surfaces[12.0].probability_table >= surfaces[6.0].probability_table)
    assert np.any(surfaces[12.0].probability_table > surfaces[6.0].probability_table)


def test_turbulence_option_with_zero_noise_is_the_mean_gust_shape():
    # eq. 2.59 with u' = 0: u0 + A rho(t - t_B), rho the von Karman correlation along the
    # vehicle's path in the frozen field (cw_ros.wind.spectra, independent of the gust code):
    # separation r = |(u0 + v sin a, v cos a)| |tau|, c the along-wind cosine,
    # rho = c^2 f(r) + (1 - c^2) g(r)
    from cw_ros.surfaces import limit_state
    from cw_ros.wind.spectra import longitudinal_correlation, transverse_correlation
    u0, v0, a = 20.0, 80 / 3.6, 0.3
    ls = GustLimitState(load_model(CATALOGUE["truck"]), u0, v0, a, 0.5, turbulence=True)
    assert ls.variables.dim > 280 and "T" not in ls.variables.names
    x = np.zeros((1, ls.variables.dim))
    x[0, 0] = 9.0
    wind = ls.winds(x)[0]
    tau = ls.t - limit_state.T_PEAK_TURBULENT
    dx, dy = (u0 + v0 * np.sin(a)) * tau, v0 * np.cos(a) * tau
    r = np.hypot(dx, dy)
    c2 = np.divide(dx * dx, r * r, out=np.ones_like(r), where=r > 0)
    rho = (c2 * longitudinal_correlation(r / ls.length_scale)
           + (1 - c2) * transverse_correlation(r / ls.length_scale))
    ramp = np.minimum(ls.t / limit_state.RAMP, 1.0)
    np.testing.assert_allclose(wind, ramp * (u0 + 9.0 * rho), rtol=0, atol=1e-6)
    # with noise: the amplitude at t_B exactly, a stationary point there, and g depends on it
    u = np.random.default_rng(2).standard_normal((3, ls.variables.dim))
    xs = ls.variables.to_physical(u)
    w = ls.winds(xs)
    np.testing.assert_allclose(w[:, ls.i_peak], u0 + np.maximum(xs[:, 0], 0), atol=1e-9)
    np.testing.assert_allclose(w[:, ls.i_peak + 1], w[:, ls.i_peak - 1], atol=1e-9)
    assert w.std(axis=1).min() > 0.2 * ls.sigma_u
    assert np.all(np.isfinite(ls(xs)))


def test_rail_point_with_turbulence_is_estimated():
    # the rail limit state with ~290 inputs: line sampling along A still works, P_G in (0, 1)
    vehicle = _rail_vehicle()
    settings = dynamic.Settings(lines=6, max_lines=6, check_points=3, turbulence=True)
    ls = dynamic.make_limit_state("rail", vehicle, 26.0, 160 / 3.6, 0.0, "straight", 0.05,
                                  settings)
    assert ls.variables.dim > 280
    rec = dynamic.estimate_point(ls, np.random.default_rng(1), settings)
    assert 0.0 < rec["pf"] < 1.0 and rec["method"] == "line_sampling"


def test_bisection_of_the_saturated_top_gives_the_point_by_point_column(tmp_path):
    # reference: the column point by point from the largest u0 down, each point with its upper
    # neighbour (the algorithm before the bisection, written out here); the build bisects the
    # run of P_G = 1 at the top and must give every point's estimate, and the same records
    # below the run
    vehicle = CATALOGUE["truck"]
    u0 = np.array([16.0, 20.0, 24.0, 28.0, 32.0, 36.0, 40.0, 44.0, 48.0])
    settings = dynamic.Settings(lines=6, max_lines=6, target_cov=0.9, check_points=3,
                                subset_samples=50)
    s = dynamic.build_dynamic_surface(vehicle, tmp_path / "t.npz", u0,
                                      np.array([80.0, 90.0]) / 3.6, np.array([0.0, 0.1]),
                                      ("wet",), settings, seed=5)
    points = json.loads((tmp_path / "t.npz.progress" / "v0_a0_c0.json").read_text())["points"]
    model = load_model(vehicle)
    rng_seed = dynamic.point_seed(5, "truck", (0, 0, 0))
    neighbour, reference = None, {}
    for iu in range(u0.size - 1, -1, -1):
        if neighbour is not None and neighbour["pf"] < dynamic.SKIP_BELOW:
            break
        ls = GustLimitState(model, u0[iu], 80 / 3.6, 0.0, FRICTION["wet"], 0.05)
        rec = dynamic.estimate_point(ls, np.random.default_rng(rng_seed), settings, neighbour)
        reference[iu] = neighbour = rec
    saturated = [iu for iu, r in reference.items() if r["pf"] >= 1.0]
    assert len(saturated) >= 3, "the case must have a run of P_G = 1 to bisect"
    methods = {points[str(iu)]["method"] for iu in saturated}
    assert dynamic.SATURATED in methods      # some were not simulated
    calls_build = sum(points[str(iu)]["n_calls"] for iu in saturated)
    assert calls_build < sum(reference[iu]["n_calls"] for iu in saturated)
    for iu, ref in reference.items():
        got = points[str(iu)]
        assert got["pf"] == ref["pf"], iu
        if iu < min(saturated):
            for key in ("pf", "cov", "upper", "method", "n_calls", "roots"):
                assert got[key] == ref[key], (iu, key)
    assert s.probability_table[-1, 0, 0, 0] == 1.0


class _Oblique:
    """g = beta - (u1 cos t + u2 sin t): linear, its design direction t off the amplitude axis."""

    def __init__(self, beta=2.5, angle=np.deg2rad(50.0)):
        from cw_ros.reliability import StochasticModel, normal
        self.variables = StochasticModel([normal(0, 1, name=n) for n in ("A", "b", "c")])
        self.beta, self.angle, self.n_calls = beta, angle, 0

    def __call__(self, x):
        self.n_calls += len(x)
        return self.beta - (x[:, 0] * np.cos(self.angle) + x[:, 1] * np.sin(self.angle))


def test_adaptive_lines_find_the_design_direction_the_amplitude_axis_misses():
    # along the amplitude axis, 50 deg off the design direction, 10 lines say 1.8e-4 at cov
    # 0.44 where the closed form is 6.2e-3 (heavy-tailed line probabilities: the cov is
    # no guard); adaptive line sampling turns to the normal of the crossings after each batch
    from scipy import stats
    exact = stats.norm.sf(2.5)
    fixed = dynamic.Settings(lines=10, max_lines=10, check_points=3, screen=False,
                             target_cov=0.5, relaxed_cov=0.5, adapt_direction=False)
    rec = dynamic.estimate_point(_Oblique(), np.random.default_rng(3), fixed)
    assert rec["method"] == "line_sampling"
    assert rec["pf"] < exact / 10 and rec["cov"] < 0.5       # the failure the option is for
    # the default settings with batches of 10: the plane through the first batch's crossings
    # is the limit state itself, so the next batch runs along the design direction and every
    # line gives the closed form (to the root's xtol); along the axis the cov target is
    # missed and subset simulation takes over (500-1070 calls over seeds 3-8)
    adaptive = dynamic.Settings(lines=10, check_points=3, screen=False)
    g = _Oblique()
    rec = dynamic.estimate_point(g, np.random.default_rng(3), adaptive)
    design = np.array([np.cos(np.deg2rad(50.0)), np.sin(np.deg2rad(50.0)), 0.0])
    assert float(np.dot(rec["direction"], design)) > 1.0 - 1e-9
    assert rec["method"] == "line_sampling" and "adaptive" in rec["direction_source"]
    assert rec["cov"] <= adaptive.target_cov
    assert rec["pf"] == pytest.approx(exact, rel=3 * 2.5 * adaptive.xtol)
    # the lines along the axis were a pilot, 50 deg off: not in the estimate
    assert rec["lines"] == 2 * adaptive.lines and rec["cov"] < 1e-3
    g_fixed = _Oblique()
    along_axis = dynamic.estimate_point(g_fixed, np.random.default_rng(3),
                                        dataclasses.replace(adaptive, adapt_direction=False))
    assert along_axis["method"] == "subset_simulation" and g_fixed.n_calls > g.n_calls
    # the roots handed to a lower neighbour are only those of lines along the final direction
    assert rec["roots"][0] is None
    # while the estimate is above adapt_below the direction stays (the first batch says 1.8e-4)
    kept = dynamic.estimate_point(_Oblique(), np.random.default_rng(3),
                                  dataclasses.replace(adaptive, adapt_below=1e-5))
    assert kept["direction"] == [1.0, 0.0, 0.0] and "adaptive" not in kept["direction_source"]


class _Paraboloid:
    """g = beta - v1 + kappa / 2 sum_{j >= 2} v_j^2 with v = R u, R turning (u1, u2) by 50 deg.

    Curved (concave for kappa < 0) and off the amplitude axis; P_G = E[Phi(-beta - kappa q /
    2)] over q chi-square with d - 1 degrees of freedom (rotation invariance), by quadrature.
    """

    def __init__(self, beta=3.0, kappa=-0.1, dim=7):
        from cw_ros.reliability import StochasticModel, normal
        self.variables = StochasticModel([normal(0, 1, name=f"u{i}") for i in range(dim)])
        self.beta, self.kappa, self.dim, self.n_calls = beta, kappa, dim, 0

    def __call__(self, x):
        self.n_calls += len(x)
        c, s = np.cos(np.deg2rad(50.0)), np.sin(np.deg2rad(50.0))
        v1, v2 = c * x[:, 0] + s * x[:, 1], c * x[:, 1] - s * x[:, 0]
        return self.beta - v1 + 0.5 * self.kappa * (v2 ** 2 + np.sum(x[:, 2:] ** 2, axis=1))

    def exact(self):
        from scipy import integrate, stats
        return integrate.quad(lambda q: stats.norm.sf(self.beta + 0.5 * self.kappa * q)
                              * stats.chi2.pdf(q, self.dim - 1), 0.0, np.inf)[0]


def test_plane_adaptive_lines_on_a_curved_limit_state_off_the_axis():
    # closed form 3.98e-3 (below adapt_below); measured over seeds 3-12 with the default
    # settings: the plane rule 0.50-1.17 x exact (mean 0.92) at cov 0.17, all by line sampling,
    # 438 calls; the nearest crossing (the previous rule) 0.35-1.12 x (mean 0.78), 6 of 10 handed
    # over to subset simulation, 1007 calls.  A curved domain keeps line probabilities
    # heavy-tailed, so one seed in ten stops low (0.50 at cov 0.17): the reason the stored
    # upper bound, not the estimate, is what the policies read near the levels
    exact = _Paraboloid().exact()
    ratios, calls = {}, {}
    for rule in ("plane", "nearest"):
        settings = dynamic.Settings(check_points=3, screen=False, adapt_rule=rule)
        ratios[rule], calls[rule] = [], 0
        for seed in range(3, 13):
            g = _Paraboloid()
            rec = dynamic.estimate_point(g, np.random.default_rng(seed), settings)
            ratios[rule].append(rec["pf"] / exact)
            calls[rule] += g.n_calls
            if rule == "plane":
                assert rec["method"] == "line_sampling", seed
    assert 0.8 < np.mean(ratios["plane"]) < 1.2 and min(ratios["plane"]) > 0.4
    assert calls["plane"] < 0.6 * calls["nearest"]
    assert np.mean(np.abs(np.log(ratios["plane"]))) < np.mean(np.abs(np.log(ratios["nearest"])))


def test_no_crossing_is_no_evidence_of_a_small_probability():
    # along the axis, 50 deg off a convex paraboloid's vertex, no line of 20 crosses within
    # |c| <= 8 for seed 3: P_G = 0 from line sampling, where the closed form is 1.5e-4; without
    # an upper neighbour that bounds it, the point goes to subset simulation
    g = _Paraboloid(kappa=0.3)
    settings = dynamic.Settings(check_points=3, screen=False, adapt_direction=False)
    rec = dynamic.estimate_point(g, np.random.default_rng(3), settings)
    assert rec["method"] == "subset_simulation" and rec["pf"] > 0.0
    # with an upper neighbour far below the levels (monotone in u0) the zero stands
    neighbour = {"pf": 1e-6, "upper": 2e-6, "direction": [1.0] + [0.0] * 6, "beta": 4.7,
                 "slope": 0.0, "roots": None}
    rec = dynamic.estimate_point(_Paraboloid(kappa=0.3), np.random.default_rng(3), settings,
                                 neighbour)
    assert rec["method"] == "line_sampling" and rec["pf"] == 0.0


def test_inputs_stay_finite_far_beyond_the_amplitude_axis_lower_end():
    # adaptive lines cross u_A < -8.3, where double precision puts the half-normal amplitude
    # at exactly 0; the duration given A must stay finite there (it was NaN at 1e-300)
    ls = GustLimitState(load_model(CATALOGUE["truck"]), 20.0, 80 / 3.6, 0.0, FRICTION["wet"])
    u = np.zeros((4, ls.variables.dim))
    u[:, 0] = [-8.0, -9.0, -20.0, -38.0]
    x = ls.variables.to_physical(u)
    assert np.all(np.isfinite(x)) and np.all(x[1:, 0] == 0.0)
    assert np.all(np.isfinite(ls(x)))


def test_wind_along_the_road_is_exactly_safe_and_its_bound_is_zero():
    # alpha_w = -90 deg (tailwind): no cross component, so g is the same for every input; no
    # line crosses, the point has no upper neighbour, subset simulation sees one g value:
    # P_G = 0 exactly, bound 0 (it was stored as 1.0, which a policy reading the bound would
    # take for certain failure and spread over the neighbouring wind angles)
    ls = GustLimitState(load_model(CATALOGUE["truck"]), 50.0, 80 / 3.6, -np.pi / 2,
                        FRICTION["dry"])
    rec = dynamic.estimate_point(ls, np.random.default_rng(1), dynamic.Settings(lines=6))
    assert rec["pf"] == 0.0 and rec["upper"] == 0.0
    assert rec["method"] == "subset_simulation (g constant)"
    # the smaller u0 below it are bounded by it (monotone in u0), not reset to 1
    below = dynamic.estimate_point(
        GustLimitState(load_model(CATALOGUE["truck"]), 48.0, 80 / 3.6, -np.pi / 2,
                       FRICTION["dry"]), np.random.default_rng(1), dynamic.Settings(lines=6),
        rec)
    assert below["pf"] == 0.0 and below["upper"] == 0.0


def test_a_margin_one_ulp_apart_still_counts_as_constant(monkeypatch):
    # the car with trailer, wind from ahead (alpha_w +90 deg), 80 km/h, dry, u0 50 m/s, the
    # staged build's seed and settings: its samples give the margin 0.2 or 0.19999999999999998
    # (the kernel's rounding).  Exact equality took that for a stagnated subset simulation and
    # stored the zero-failure bound 3 / 200 = 1.5e-2 for the whole column (monotone in u0),
    # which the risk policy reads as a warning at any wind along the road (seen in a backtest:
    # the car advised at alpha_w 89 deg with P_G 1e-12 and the bound 5e-3)
    ls = GustLimitState(load_model(load_catalogue(default_vehicle_directory(),
                                                  ["car_trailer"])["car_trailer"]),
                        50.0, 80 / 3.6, np.pi / 2, FRICTION["dry"])

    def estimate():
        rng = np.random.default_rng(dynamic.point_seed(20150101, "car_trailer", (4, 12, 0)))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)     # the stagnation, on purpose
            return dynamic.estimate_point(ls, rng, dynamic.Settings())

    with monkeypatch.context() as m:
        m.setattr(dynamic, "G_CONSTANT_RTOL", 0.0)             # exact equality, as before
        exact = estimate()
    assert exact["method"] == "subset_simulation" and exact["upper"] > 1e-2
    rec = estimate()
    assert rec["pf"] == 0.0 and rec["upper"] == 0.0
    assert rec["method"] == "subset_simulation (g constant)"


class _NeverFails:
    """g = 10 + 0.01 u1: varies, never fails within 1000 standard deviations."""

    def __init__(self):
        from cw_ros.reliability import StochasticModel, normal
        self.variables = StochasticModel([normal(0, 1, name=n) for n in ("A", "b")])
        self.n_calls = 0

    def __call__(self, x):
        self.n_calls += len(x)
        return 10.0 + 0.01 * x[:, 0]


def test_no_failure_found_gives_the_bound_of_zero_failures_not_certainty():
    # subset simulation without a failing sample: the bound is that of 0 failures among the
    # last level's N samples (-ln 0.05 / N, the "rule of three") times the levels' probability
    # -- stopped at the first level whose bound is below the surface's floor (about 11 at
    # N = 100: 0.1^11 x 3.0 / 100 = 3e-13), with no "poor estimate" warning: a bound, on
    # purpose, and no calls spent on levels the surface would not keep
    settings = dynamic.Settings(lines=6, subset_samples=100)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        rec = dynamic.estimate_point(_NeverFails(), np.random.default_rng(2), settings)
    assert rec["method"] == "subset_simulation" and rec["pf"] == 0.0
    assert 0.1 * dynamic.PROBABILITY_FLOOR < rec["upper"] <= dynamic.PROBABILITY_FLOOR
    assert rec["n_calls"] < 20 * 100 * 0.7, rec["n_calls"]     # 20 levels: about 1 900
