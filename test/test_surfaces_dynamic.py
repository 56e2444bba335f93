"""Surfaces by simulation (cw_ros.surfaces.limit_state, cw_ros.surfaces.dynamic)."""

import json
import subprocess
import sys

import numpy as np
import pytest

from cw_ros.reliability import line_sampling, monte_carlo, subset_simulation
from cw_ros.surfaces import dynamic
from cw_ros.surfaces.io import load_surface
from cw_ros.surfaces.limit_state import GustLimitState
from cw_ros.vehicles.catalogue import default_vehicle_directory, load_catalogue
from cw_ros.vehicles.ranking import load_model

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
