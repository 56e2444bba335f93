"""A storm passing a site, fitted to the site's 10-min mean speed and direction history.

The storm model of section 6.1.3 (``cw_ros.wind.storm``: Holland's axisymmetric vortex,
eq. 6.1-6.7) translates on a straight track at constant speed ``v`` and passes the site at the
distance ``d`` at the time ``t_c``.  Seen from the site, the centre's bearing turns as
``atan((t - t_c) / tau)`` with ``tau = d / v``, and the wind, tangential to the vortex (or at a
constant inflow angle to the tangent), turns with it::

    theta(t) = theta_0 + s atan((t - t_c) / tau)                      (s = +-1: the side)

(180 degrees over the whole passage, fastest at ``t_c``).  The distance to the centre is
``r(t) = d sqrt(1 + ((t - t_c) / tau)^2)``; the speed, a function of ``r`` only in the
axisymmetric model, is taken as a power of it, ``u ~ r^(c / 2)`` (the Holland profile well
outside the radius of maximum wind decays about as a power of ``r``)::

    ln u(t) = a + c ln(1 + ((t - t_c) / tau)^2)

The 10-min mean at ``t`` is the mean over ``(t - W, t]``: both curves are evaluated at its
centre ``t - W / 2``.

Fit (:meth:`StormPassage.fit`): ``(t_c, tau, s)`` on a grid (``t_c`` every ``step`` from the
start of the history to ``TC_AHEAD`` ahead, ``tau`` log-spaced ``TAUS``), ``theta_0``, ``a``,
``c`` by least squares at each grid point; the posterior of the grid point is the product of
the speed's and the direction's marginal likelihoods with their scales and linear parameters
integrated out under flat priors (``SSE^(-(n_eff - p) / 2) |X'X|^(-1/2)``), flat in ``t_c``
and in ``ln tau``.  (The direction's alone, tried because its geometry is exact and the
speed's profile is not, left the passage too uncertain: on passages that are what the model
assumes the forecast's spread was 1.2-1.4 times its error at 10-60 min, against 1.0-1.2
jointly.)
The residuals of a 10-min
mean sampled every ``step`` are a moving average
over ``m = W / step`` steps (the turbulence of a period stays in the mean for ``m`` steps), so
the likelihood counts ``n_eff = n / m`` independent errors (not ``n``: the first model's
overconfidence, docs/engineer.md, Forecast).

Forecast (:meth:`StormPassage.simulate`): each path draws ``(t_c, tau, s)`` from the
posterior, the scales from their scaled inverse chi-square, the linear parameters from their
normal posterior (covariance ``s^2 (X'X)^-1`` times ``m``, for the correlated residuals), and
adds the 10-min mean's turbulence: a moving average over ``m`` steps of independent normal
period values (variance ``m s^2``, so the mean's variance is ``s^2``), whose values still in
the window at ``T`` are the last residual (what is known of them: their mean).

Assumptions and validity: one storm centre passing on a straight track at constant speed and
strength over the fit window and the horizon (hours; section 6.1.3's assumptions); a constant
inflow angle; the speed a power of the distance to the centre (no translation asymmetry, not
inside the radius of maximum wind); turbulence independent between periods of ``step``.
A wind that is not a passing vortex (a front, a steady gradient) is fitted as a far passage
(``tau`` large, ``c`` near 0: a steady mean with the turbulence), which the posterior carries.
Estimate: real storms are neither axisymmetric nor straight-tracked; the model has been
scored only on ``synth-storm`` records, which follow exactly this geometry, and is not
calibrated on them (too wide a spread; docs/engineer.md, Forecast): a candidate, not the
forecaster's default.
"""

import math

import numpy as np
from scipy import stats

#: ``tau = d / v`` grid, s: log-spaced 300 s to 30 000 s (a track 6 km at 20 m/s to 600 km at
#: 20 m/s: beyond it the passage is a steady wind within hours); 61 points, 8 % apart (a
#: coarser grid, 22 %, put the posterior on one point and shifted t_c to make up for it).
TAUS = tuple(float(x) for x in np.geomspace(300.0, 30000.0, 61))
#: How far beyond ``T`` the closest approach may lie, in units of the fit history (a passage
#: whose closest approach is more than one history ahead shows no curvature yet; the far
#: end is then a steady rise, which a ``t_c`` at one history ahead represents).
TC_AHEAD = 1.0
#: Grid points per chunk of the fit's arrays (memory: chunk x history points).
CHUNK = 2048


class StormPassage:
    """The fitted passage of :mod:`cw_ros.wind.passage` (module docstring)."""

    name = "storm passage (section 6.1.3 geometry)"

    def __init__(self, t_c, tau, side, weights, speed, direction, n_eff, window_steps,
                 residuals):
        self.t_c, self.tau, self.side = t_c, tau, side
        self.weights = weights
        self.speed, self.direction = speed, direction       # (coef, xtx_inv, sse, last)
        self.n_eff, self.window_steps = n_eff, window_steps
        self.residuals = residuals          # speed residuals at the most probable point

    @classmethod
    def fit(cls, x, log_u, direction, window, min_points):
        """Fit to grid times ``x`` (s from ``T``, <= 0), ``ln u0`` and unwrapped direction.

        ``window``: the mean's averaging time ``W`` (s); ``x`` on a regular grid of ``step``.
        NaN values are gaps.  None when fewer than ``min_points`` complete points or fewer
        than three windows of them (``n_eff < 3``: the speed's two linear parameters and one
        degree of freedom for its scale).
        """
        x = np.asarray(x, float)
        log_u = np.asarray(log_u, float)
        direction = np.asarray(direction, float)
        ok = np.isfinite(x) & np.isfinite(log_u) & np.isfinite(direction)
        n = int(ok.sum())
        if n < max(min_points, 4) or not ok[-1]:
            return None
        step = float(np.median(np.diff(x)))
        m = max(int(round(window / step)), 1)
        n_eff = n / m
        if n_eff < 3:        # the speed's two linear parameters and one degree of freedom
            return None
        xs, yu, yd = x[ok] - window / 2.0, log_u[ok], direction[ok]
        tc = np.arange(x[0], TC_AHEAD * (x[-1] - x[0]) + step / 2, step)
        tc, tau = (g.ravel() for g in np.meshgrid(tc, np.array(TAUS), indexing="ij"))
        # per (t_c, tau), in chunks (memory): the sums of the two least-squares fits, from
        # which both sides s = +-1 follow (the speed's regression does not depend on s)
        du, dd = yu - yu.mean(), yd - yd.mean()
        sums = np.empty((6, tc.size))
        for lo in range(0, tc.size, CHUNK):
            q = (xs[None, :] - tc[lo:lo + CHUNK, None]) / tau[lo:lo + CHUNK, None]
            turn = np.arctan(q)
            am = turn.mean(axis=1)
            turn -= am[:, None]
            g = np.log1p(q * q)
            gm = g.mean(axis=1)
            g -= gm[:, None]
            sums[:, lo:lo + CHUNK] = (turn @ dd, (turn * turn).sum(axis=1), g @ du,
                                      (g * g).sum(axis=1), gm, am)
        s_ad, s_aa, s_gu, s_gg, gm, turn_mean = sums
        # direction: theta = theta_0 + s atan(q); SSE = S_dd - 2 s S_ad + S_aa
        side = np.concatenate([np.ones(tc.size), -np.ones(tc.size)])
        s_ad2, s_aa2 = np.concatenate([s_ad, s_ad]), np.concatenate([s_aa, s_aa])
        sse_d = np.maximum(float(dd @ dd) - 2.0 * side * s_ad2 + s_aa2, 1e-300)
        turn_mean = np.concatenate([turn_mean, turn_mean])
        theta0 = yd.mean() - side * turn_mean
        # speed: ln u = a + c g
        sgg = np.maximum(s_gg, 1e-300)
        c = s_gu / sgg
        a = yu.mean() - c * gm
        sse_u = np.maximum(float(du @ du) - s_gu * c, 1e-300)
        tc, tau = np.concatenate([tc, tc]), np.concatenate([tau, tau])
        a, c, gm, sgg, sse_u = (np.concatenate([v, v]) for v in (a, c, gm, sgg, sse_u))
        # marginal likelihoods (flat priors on the linear parameters and ln scale), with
        # n_eff errors; |X'X| of the speed's (1, g) is n sgg, of the direction's (1) n
        logw = (-0.5 * (n_eff - 2) * np.log(sse_u) - 0.5 * np.log(sgg / m)
                - 0.5 * (n_eff - 1) * np.log(sse_d))
        w = np.exp(logw - logw.max())
        w /= w.sum()
        speed = (a, c, gm, sgg, sse_u, float(yu[-1]))
        dirn = (theta0, sse_d, float(yd[-1]))
        best = int(np.argmax(w))
        residuals = np.full(x.size, np.nan)
        q = (xs - tc[best]) / tau[best]
        residuals[ok] = yu - a[best] - c[best] * np.log1p(q * q)
        model = cls(tc, tau, side, w, speed, dirn, n_eff, m, residuals)
        model.n = n
        model.x_last = float(xs[-1])
        return model

    def simulate(self, steps, step, speed_normals, direction_normals, uniforms, normals3):
        """Paths ``(ln u0, direction)``, each (paths, steps), at ``step`` s after ``T``.

        ``speed_normals``, ``direction_normals`` (paths, steps): the period values' standard
        normals; ``uniforms`` (paths, 3) in (0, 1): the grid point's draw and the two scales'
        quantiles; ``normals3`` (paths, 3): the linear parameters' draws.
        """
        idx = np.minimum(np.searchsorted(np.cumsum(self.weights), uniforms[:, 0]),
                         self.weights.size - 1)
        tc, tau, side = self.t_c[idx], self.tau[idx], self.side[idx]
        a, c, gm, sgg, sse_u, last_u = self.speed
        theta0, sse_d, last_d = self.direction
        m, n = self.window_steps, self.n
        # the residual variance of one mean: the SSE of n values of a moving average over m
        # steps holds as much as n_var = n / (1 + 2 sum_k rho_k^2) independent ones (Bartlett
        # 1946: the variance of a sample variance; rho_k = (m - k) / m), so the scale is SSE
        # n_var / n over a chi-square with n_var - p degrees of freedom
        n_var = n / (1.0 + 2.0 * sum(((m - k) / m) ** 2 for k in range(1, m)))
        dof_u, dof_d = max(n_var - 2, 1.0), max(n_var - 1, 1.0)
        s_u = np.sqrt(sse_u[idx] * n_var / n / stats.chi2.ppf(uniforms[:, 1], dof_u))
        s_d = np.sqrt(sse_d[idx] * n_var / n / stats.chi2.ppf(uniforms[:, 2], dof_d))
        # linear parameters: (a, c) with covariance s^2 m (X'X)^-1, X = (1, g); theta_0 s^2 m / n
        var_c = m / sgg[idx]
        var_a = m * (1.0 / n + gm[idx] ** 2 / sgg[idx])
        cov_ac = -m * gm[idx] / sgg[idx]
        l11 = np.sqrt(var_a)
        l21 = cov_ac / l11
        l22 = np.sqrt(np.maximum(var_c - l21 * l21, 0.0))
        a_p = a[idx] + s_u * l11 * normals3[:, 0]
        c_p = c[idx] + s_u * (l21 * normals3[:, 0] + l22 * normals3[:, 1])
        th_p = theta0[idx] + s_d * math.sqrt(m / n) * normals3[:, 2]
        xf = self.x_last + step * np.arange(1, steps + 1)
        q = (xf[None, :] - tc[:, None]) / tau[:, None]
        u_curve = a_p[:, None] + c_p[:, None] * np.log1p(q * q)
        d_curve = th_p[:, None] + side[:, None] * np.arctan(q)
        # the turbulence of the mean: a moving average over m periods; the m - 1 periods still
        # in the window at T carry the last residual (their mean), one leaves per step
        q0 = (self.x_last - tc) / tau
        r_u = last_u - (a[idx] + c[idx] * np.log1p(q0 * q0))
        r_d = last_d - (theta0[idx] + side * np.arctan(q0))
        return (u_curve + _moving_noise(r_u, s_u, speed_normals, m),
                d_curve + _moving_noise(r_d, s_d, direction_normals, m))


def _moving_noise(last, scale, normals, m):
    """The mean over ``m`` periods: values ``scale sqrt(m) N`` entering, ``last`` leaving."""
    paths, steps = normals.shape
    entries = np.concatenate([np.repeat(last[:, None], m - 1, axis=1),
                              scale[:, None] * math.sqrt(m) * normals], axis=1)
    csum = np.concatenate([np.zeros((paths, 1)), np.cumsum(entries, axis=1)], axis=1)
    # value at future step t (1-based): mean of entries t-1 .. t+m-2 (0-based)
    return (csum[:, m:m + steps] - csum[:, 0:steps]) / m
