"""FORM with restarts (cw_ros.reliability.form.form_restarts): several design points.

References: closed forms for unions of half-spaces in standard normal space (independent
half-spaces: ``1 - prod(1 - Phi(-beta_i))``; the symmetric pair ``|u_1| >= b``: ``2 Phi(-b)``),
and a seeded Monte Carlo estimate for correlated half-spaces.
"""

import numpy as np
import pytest
from scipy import stats

from cw_ros.reliability.form import form, form_restarts, union_probability
from cw_ros.reliability.variables import normal


def _std(d):
    return [normal(0.0, 1.0, name=f"u{i}") for i in range(d)]


def test_series_of_two_planes_finds_both_design_points_and_the_union():
    # g = min(2.5 - u0, 3.0 - u1): two modes, orthogonal; plain FORM sees only the first
    def g(x):
        return np.minimum(2.5 - x[:, 0], 3.0 - x[:, 1])
    single = form(g, _std(3))
    r = form_restarts(g, _std(3))
    assert r.genuine == (True, True)
    np.testing.assert_allclose([p.beta for p in r.points], [2.5, 3.0], atol=1e-6)
    np.testing.assert_allclose(r.points[1].design_point_u, [0.0, 3.0, 0.0], atol=1e-5)
    exact = 1.0 - (1.0 - stats.norm.sf(2.5)) * (1.0 - stats.norm.sf(3.0))
    assert r.pf == pytest.approx(exact, rel=1e-5)
    assert single.pf == pytest.approx(stats.norm.sf(2.5), rel=1e-6) and single.pf < r.pf
    assert r.n_calls == sum(p.n_calls for p in r.points)
    assert abs(r.correlation[0, 1]) < 1e-6


def test_symmetric_branches_are_found_from_the_mirror_image():
    # g = 2.2 - |u0|: the design points +-2.2 e0 (a crosswind from either side); union 2 Phi(-b)
    def g(x):
        return 2.2 - np.abs(x[:, 0])
    r = form_restarts(g, _std(2))
    assert r.genuine == (True, True)
    u = np.array([p.design_point_u for p in r.points])
    np.testing.assert_allclose(np.sort(u[:, 0]), [-2.2, 2.2], atol=1e-6)
    assert r.correlation[0, 1] == pytest.approx(-1.0, abs=1e-9)
    assert r.pf == pytest.approx(2.0 * stats.norm.sf(2.2), rel=1e-6)


def test_a_single_design_point_is_not_counted_twice():
    # one plane: the restart from the mirror image runs into the bulge, so it is no genuine
    # design point and the union stays Phi(-beta)
    def g(x):
        return 2.0 - (x[:, 0] + x[:, 1]) / np.sqrt(2.0)
    r = form_restarts(g, _std(2), max_iter=40)
    assert r.genuine[0] and not r.genuine[1]
    assert r.pf == pytest.approx(stats.norm.sf(2.0), rel=1e-6)
    assert "1 design point" in r.method


def test_union_of_correlated_half_spaces_matches_monte_carlo():
    a1 = np.array([1.0, 0.0])
    a2 = np.array([np.cos(0.6), np.sin(0.6)])
    betas = (2.0, 2.3)
    pf = union_probability(betas, np.stack([a1, a2]))
    u = np.random.default_rng(11).standard_normal((2_000_000, 2))
    hit = (u @ a1 >= betas[0]) | (u @ a2 >= betas[1])
    mc = hit.mean()
    se = np.sqrt(mc * (1 - mc) / hit.size)
    assert abs(pf - mc) < 4.0 * se
    assert stats.norm.sf(2.0) < pf < stats.norm.sf(2.0) + stats.norm.sf(2.3)


@pytest.mark.parametrize("kwargs,field", [(dict(n_points=0), "n_points"),
                                          (dict(start="left"), "start"),
                                          (dict(bulge_radius=0.0), "bulge_radius"),
                                          (dict(bulge_height=np.nan), "bulge_height")])
def test_bad_arguments_are_refused_naming_them(kwargs, field):
    with pytest.raises(ValueError, match=field):
        form_restarts(lambda x: 1.0 - x[:, 0], _std(1), **kwargs)
