"""Synthesis of along-wind turbulence ``u'(t)``: stationary, evolutionary and NONAR (section 2.3).

Three generators, all Gaussian, zero mean, seeded by a ``numpy.random.Generator`` or a seed:

- :func:`spectral_synthesis`: stationary, spectral representation eq. 2.20 by one inverse FFT;
  exact target spectrum on the FFT grid, periodic with the record length.
- :func:`evolutionary_synthesis`: uniformly modulated process ``a(t) Psi(t)`` (eq. 2.21-2.24),
  a stationary series times a modulating function; the time scale stays fixed.
- :func:`nonar`: the nonstationary autoregressive method of Deodatis & Shinozuka (1988) [67],
  eq. 2.50-2.55, for a time-varying mean wind and a vehicle that accelerates.  Its target
  covariance is Taylor's frozen isotropic von Karman turbulence sampled along the path that the
  vehicle travels relative to the air (the separations of eq. 2.61-2.64, 3.49-3.50), with the
  variance set by ``sigma_u'(t)``::

      R(t1, t2) = s(t1) s(t2) [c^2 f(r) + (1 - c^2) g(r)],   r = |x(t1) - x(t2)|,

  ``x(t) = integral (u0 + v sin a, v cos a) dt`` the position in the frozen field, ``c`` the
  along-wind direction cosine of the separation and ``f``, ``g`` the longitudinal and
  transverse correlations (:mod:`cw_ros.wind.spectra`).  For a standing point and a constant
  mean it is the inverse transform of the von Karman spectrum, for a constant vehicle speed that
  of Cooper's spectrum (eq. 3.38 with ``L_u' = L_u'x``), and for a constant mean with a varying
  ``sigma_u'`` it is eq. 2.52 with the modulating function ``a(t) = sigma_u'(t)``.

The NONAR recursion reproduces the target covariance exactly for lags up to its order ``p``
(the first ``p`` samples are drawn from the exact joint distribution); beyond ``p`` lags it
extrapolates as an AR(p) model does.
"""

import numpy as np
from numba import njit
from scipy import fft as sp_fft
from scipy.integrate import cumulative_trapezoid

from cw_ros.wind.spectra import longitudinal_correlation, transverse_correlation

DEFAULT_ORDER = 30        # AR order p; see nonar() Notes for the choice
_TABLE_SIZE = 1 << 15     # correlation table points, uniform in (r/L)^(2/3)
_TABLE_MAX = 60.0 ** (2.0 / 3.0)  # (r/L)^(2/3) beyond which f, g < 1e-24
_JITTER = 1e-12           # relative diagonal load when a covariance matrix is singular


def _rng(rng):
    return rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)


def _n_samples(duration, dt):
    if not np.isfinite(dt) or dt <= 0.0:
        raise ValueError(f"dt must be finite and > 0 s, got {dt!r}")
    if not np.isfinite(duration) or duration < 2.0 * dt:
        raise ValueError(f"duration must be finite and >= 2 dt, got {duration!r} s")
    return int(round(duration / dt))


def _psd_on(psd, f):
    if callable(psd):
        values = np.asarray(psd(f), dtype=float)
    else:
        try:
            f_tab, s_tab = (np.asarray(a, dtype=float) for a in psd)
        except (TypeError, ValueError) as err:
            raise ValueError("psd must be a callable S(f) or a pair (f, S) of arrays") from err
        if f_tab.ndim != 1 or f_tab.shape != s_tab.shape or np.any(np.diff(f_tab) <= 0.0):
            raise ValueError("psd table (f, S) must be 1-D, equal length, f increasing")
        values = np.interp(f, f_tab, s_tab, left=0.0, right=0.0)
    if values.shape != f.shape or not np.all(np.isfinite(values)) or np.any(values < 0.0):
        raise ValueError("psd must give finite values >= 0 of the frequencies' shape")
    return values


def synthesis_frequencies(n, dt):
    """Frequencies in Hz of the harmonics that :func:`spectral_synthesis` uses for ``n`` samples.

    ``f_k = k / (n dt)`` for ``k = 1 .. ceil(n/2) - 1``: no mean term and no Nyquist term, as in
    Shinozuka & Deodatis (1991) [182].  Spectral moments on this grid give the exact moments of
    the synthesised process.
    """
    return np.arange(1, (n + 1) // 2) / (n * dt)


def spectral_synthesis(psd, duration, dt, rng, n_realisations=None, random_amplitude=False,
                       cutoff=None):
    """Stationary Gaussian turbulence by the spectral representation, eq. 2.20, with one FFT.

    Parameters
    ----------
    psd : callable or (array_like, array_like)
        One-sided target spectrum in (m/s)^2/Hz: ``S(f)`` for an array of Hz, or a table
        ``(f, S)`` interpolated linearly (zero outside it), e.g. ``lambda f: von_karman(f, ...)``.
    duration : float
        Record length in s; the series is periodic with this period.
    dt : float
        Time step in s; frequencies up to ``1 / (2 dt)`` are represented.
    rng : numpy.random.Generator or int
        Random source or seed.
    n_realisations : int, optional
        Number of independent records; ``None`` returns one 1-D record.
    random_amplitude : bool, optional
        ``False``: random phases only, as eq. 2.20 (each record's periodogram equals the target;
        Gaussian only as the number of harmonics grows).  ``True``: complex Gaussian harmonics
        (Rayleigh amplitudes), an exactly Gaussian process whose periodogram scatters as a
        measured one does -- use it for statistics of extremes and gusts.
    cutoff : float, optional
        Upper cut-off ``f_c`` in Hz (eq. 2.20); harmonics above it are zero.

    Returns
    -------
    ndarray
        ``u'`` in m/s at ``t = 0, dt, ...``, shape ``(n,)`` or ``(n_realisations, n)``.

    Notes
    -----
    ``u'(t) = sum_k sqrt(2 S(f_k) df) cos(2 pi f_k t + phi_k)``, ``df = 1 / duration``.  The
    factor 2 under the root is needed for a one-sided ``S``: eq. 2.20 as printed gives half the
    variance.  The mean (k = 0) and Nyquist harmonics are left out; see
    :func:`synthesis_frequencies`.  Cost ``O(n log n)``: two hours at 10 Hz take milliseconds.
    """
    n = _n_samples(duration, dt)
    rng = _rng(rng)
    f = synthesis_frequencies(n, dt)
    s = _psd_on(psd, f)
    if cutoff is not None:
        s = np.where(f <= cutoff, s, 0.0)
    amplitude = np.sqrt(2.0 * s / (n * dt))
    shape = (1 if n_realisations is None else int(n_realisations), f.size)
    if random_amplitude:
        coeff = (rng.standard_normal(shape) + 1j * rng.standard_normal(shape)) / np.sqrt(2.0)
    else:
        coeff = np.exp(1j * rng.uniform(0.0, 2.0 * np.pi, shape))
    spectrum = np.zeros((shape[0], n // 2 + 1), dtype=complex)
    spectrum[:, 1:f.size + 1] = 0.5 * n * amplitude * coeff  # irfft: x = (2/n) Re sum X e^{..}
    u = sp_fft.irfft(spectrum, n=n, axis=-1)
    return u[0] if n_realisations is None else u


def evolutionary_synthesis(psd, modulation, dt, rng, n_realisations=None, random_amplitude=True):
    """Uniformly modulated nonstationary turbulence ``u'(t) = a(t) Psi(t)`` (eq. 2.21-2.24).

    Parameters
    ----------
    psd : callable or (array_like, array_like)
        Spectrum of the stationary process ``Psi`` (as in :func:`spectral_synthesis`).  With a
        unit-variance ``Theta`` (eq. 2.23) ``a(t)`` is the standard deviation in m/s; with a
        spectrum for ``sigma_ref`` use ``a(t) = sigma_u'(t) / sigma_ref``.
    modulation : array_like
        ``a(t)`` at ``t = 0, dt, ...`` (one value per sample), real; e.g. ``sigma_u'(u0(t))``
        of eq. 2.76 over a storm, or 0.08-0.11 times the mean speed in a downburst (Chen [36]).
    dt : float
        Time step in s.
    rng : numpy.random.Generator or int
        Random source or seed.
    n_realisations : int, optional
        Number of independent records.
    random_amplitude : bool, optional
        See :func:`spectral_synthesis`; Gaussian harmonics by default.

    Returns
    -------
    ndarray
        ``u'`` in m/s, shape ``(n,)`` or ``(n_realisations, n)``.

    Notes
    -----
    The evolutionary spectrum is ``S(f, t) = |a(t)|^2 Theta(f)`` (eq. 2.24) and the covariance
    ``a(t1) a(t2) R_Psi(t1 - t2)`` (eq. 2.52).  Only the level changes with time, not the time
    scale ``L / u0``; for that use :func:`nonar`.  ``a`` should vary slowly against the
    correlation time of ``Psi`` for ``S(f, t)`` to be read as a local spectrum (Priestley 1965).
    """
    a = np.asarray(modulation, dtype=float)
    if a.ndim != 1 or a.size < 2 or not np.all(np.isfinite(a)):
        raise ValueError(f"modulation must be a finite 1-D array of >= 2 samples, got {a.shape}")
    psi = spectral_synthesis(psd, a.size * dt, dt, rng, n_realisations=n_realisations,
                             random_amplitude=random_amplitude)
    return a * psi


# --------------------------------------------------------------------------------------------
# NONAR (eq. 2.50-2.55)


def _history(name, value, n):
    arr = np.broadcast_to(np.asarray(value, dtype=float), (n,)).astype(float)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return arr


def frozen_path(mean_speed_history, dt, vehicle_speed_history=None, alpha_w=0.0):
    """Position in m of the vehicle (or anemometer) in the frozen turbulence field.

    Parameters
    ----------
    mean_speed_history : array_like
        ``u0(t)`` in m/s at ``t = 0, dt, ...``.
    dt : float
        Time step in s.
    vehicle_speed_history : array_like or float, optional
        ``v(t)`` in m/s (``None``: a fixed point).  A constant acceleration ``a_c`` is
        ``v0 + a_c t`` (eq. 3.6).
    alpha_w : array_like or float, optional
        Wind angle in rad (0: crosswind, +pi/2: headwind).

    Returns
    -------
    ndarray
        ``(n, 2)``: along-wind ``integral (u0 + v sin a) dt`` and crosswind ``integral v cos a dt``
        (trapezoid rule), the separations of eq. 2.63 and 3.49.
    """
    u0 = np.asarray(mean_speed_history, dtype=float)
    if u0.ndim != 1 or u0.size < 2:
        raise ValueError(f"mean_speed_history must be 1-D with >= 2 samples, got {u0.shape}")
    if not np.all(np.isfinite(u0)) or np.any(u0 < 0.0):
        raise ValueError("mean_speed_history must be finite and >= 0 m/s")
    if not np.isfinite(dt) or dt <= 0.0:
        raise ValueError(f"dt must be finite and > 0 s, got {dt!r}")
    n = u0.size
    v = np.zeros(n) if vehicle_speed_history is None else _history(
        "vehicle_speed_history", vehicle_speed_history, n)
    alpha = _history("alpha_w", alpha_w, n)
    along = u0 + v * np.sin(alpha)
    across = v * np.cos(alpha)
    return np.column_stack([cumulative_trapezoid(along, dx=dt, initial=0.0),
                            cumulative_trapezoid(across, dx=dt, initial=0.0)])


def _component_path(path, component):
    # the crosswind component's correlation is the along-wind one with the separation's
    # components exchanged: R22(dx, dy) = R11(dy, dx) in isotropic turbulence
    if component == "u":
        return path
    if component == "v":
        return path[:, ::-1]
    raise ValueError(f"component must be 'u' (along-wind) or 'v' (crosswind), got {component!r}")


def path_covariance(path, sigma, length_scale, i1, i2, component="u"):
    """Target covariance ``R(t1, t2)`` in (m/s)^2 of :func:`nonar` for sample indices i1, i2.

    ``path`` from :func:`frozen_path`, ``sigma`` the per-sample standard deviation in m/s,
    ``length_scale`` the along-wind integral length ``L_u'x`` in m, ``component`` ``"u"``
    (along-wind) or ``"v"`` (crosswind).  Evaluated with scipy's Bessel functions (the NONAR
    kernel uses a table of the same functions).
    """
    path = _component_path(np.asarray(path, dtype=float), component)
    sigma = np.asarray(sigma, dtype=float)
    i1, i2 = np.broadcast_arrays(np.asarray(i1), np.asarray(i2))
    d = path[i1] - path[i2]
    r = np.hypot(d[..., 0], d[..., 1])
    with np.errstate(invalid="ignore", divide="ignore"):
        c2 = np.where(r > 0.0, d[..., 0] ** 2 / np.where(r > 0.0, r, 1.0) ** 2, 1.0)
    rho = c2 * longitudinal_correlation(r / length_scale) + (1.0 - c2) * transverse_correlation(
        r / length_scale)
    return sigma[i1] * sigma[i2] * rho


def _correlation_tables():
    q = np.linspace(0.0, _TABLE_MAX, _TABLE_SIZE)
    r = q ** 1.5
    return q[1] - q[0], longitudinal_correlation(r), transverse_correlation(r)


@njit(cache=True)
def _table_rho(dx, dy, inv_length, q_step, f_tab, g_tab):
    r2 = dx * dx + dy * dy
    if r2 == 0.0:
        return 1.0
    r = np.sqrt(r2) * inv_length
    q = r ** (2.0 / 3.0) / q_step
    k = int(q)
    if k >= f_tab.size - 1:
        return 0.0
    w = q - k
    f = f_tab[k] + w * (f_tab[k + 1] - f_tab[k])
    g = g_tab[k] + w * (g_tab[k + 1] - g_tab[k])
    c2 = dx * dx / r2
    return c2 * f + (1.0 - c2) * g


@njit(cache=True)
def _cholesky_solve(mat, rhs, m, jitter, out):
    """Solve ``mat[:m,:m] out = rhs`` in place (mat is overwritten by its Cholesky factor)."""
    for j in range(m):
        s = mat[j, j]
        for k in range(j):
            s -= mat[j, k] * mat[j, k]
        if s <= jitter:
            s = jitter
        d = np.sqrt(s)
        mat[j, j] = d
        for i in range(j + 1, m):
            s = mat[i, j]
            for k in range(j):
                s -= mat[i, k] * mat[j, k]
            mat[i, j] = s / d
    for i in range(m):
        s = rhs[i]
        for k in range(i):
            s -= mat[i, k] * out[k]
        out[i] = s / mat[i, i]
    for i in range(m - 1, -1, -1):
        s = out[i]
        for k in range(i + 1, m):
            s -= mat[k, i] * out[k]
        out[i] = s / mat[i, i]


@njit(cache=True)
def _nonar_kernel(sigma, px, py, inv_length, q_step, f_tab, g_tab, order, noise, out):
    n_real, n = noise.shape
    p = order
    rows = np.zeros((p + 1, p + 1))   # ring buffer: rows[k % (p+1), j] = R(t_k, t_k - j)
    mat = np.zeros((p, p))
    rhs = np.zeros(p)
    coef = np.zeros(p)                # -A_i of eq. 2.50 (regression weights)
    b = 0.0
    unchanged = 0                     # consecutive steps whose covariance row repeated
    for t in range(n):
        m = min(t, p)
        slot = t % (p + 1)
        same = t - 1 >= p             # the previous row is complete
        prev = (t - 1) % (p + 1)
        for j in range(m + 1):
            rho = _table_rho(px[t] - px[t - j], py[t] - py[t - j], inv_length, q_step,
                             f_tab, g_tab)
            value = sigma[t] * sigma[t - j] * rho
            if same and abs(value - rows[prev, j]) > 1e-13 * rows[prev, 0]:
                same = False
            rows[slot, j] = value
        unchanged = unchanged + 1 if same else 0
        if m < p or unchanged <= p:
            # N of eq. 2.54: R(t-i, t-j), i, j = 1..m, from the stored rows
            for i in range(1, m + 1):
                for j in range(i, m + 1):
                    value = rows[(t - i) % (p + 1), j - i]
                    mat[i - 1, j - 1] = value
                    mat[j - 1, i - 1] = value
                rhs[i - 1] = rows[slot, i]
            jitter = _JITTER * rows[slot, 0] + 1e-300
            _cholesky_solve(mat, rhs, m, jitter, coef)
            b2 = rows[slot, 0]
            for i in range(m):
                b2 -= coef[i] * rhs[i]     # eq. 2.55 with A = -N^-1 M
            b = np.sqrt(b2) if b2 > 0.0 else 0.0
        for r in range(n_real):
            x = b * noise[r, t]
            for i in range(m):
                x += coef[i] * out[r, t - 1 - i]
            out[r, t] = x


def nonar_numpy(path, sigma, length_scale, noise, order=DEFAULT_ORDER, component="u"):
    """Plain NumPy version of the NONAR recursion (eq. 2.50-2.55), for tests and benchmarks.

    Same arguments as the kernel behind :func:`nonar`: ``path`` from :func:`frozen_path`,
    ``sigma`` per sample in m/s, ``noise`` standard normal ``(n_realisations, n)``.  The same
    algorithm (one new covariance row per step, ``N`` assembled from the stored rows), with
    scipy's Bessel functions instead of the kernel's table, ``numpy.linalg.solve`` instead of
    the hand-written Cholesky and no reuse of coefficients.  Slow; not for production use.
    """
    noise = np.atleast_2d(np.asarray(noise, dtype=float))
    n = noise.shape[1]
    out = np.zeros_like(noise)
    rows = np.zeros((n, order + 1))           # rows[t, j] = R(t, t - j)
    for t in range(n):
        m = min(t, order)
        rows[t, :m + 1] = path_covariance(path, sigma, length_scale, t, t - np.arange(m + 1),
                                          component)
        if m == 0:
            out[:, t] = np.sqrt(rows[t, 0]) * noise[:, t]
            continue
        i = np.arange(1, m + 1)
        big_n = rows[t - np.minimum.outer(i, i), np.abs(np.subtract.outer(i, i))]
        big_m = rows[t, 1:m + 1]
        a = -np.linalg.solve(big_n, big_m)                 # eq. 2.54 (A = -N^-1 M)
        b = np.sqrt(max(rows[t, 0] + a @ big_m, 0.0))      # eq. 2.55
        out[:, t] = -out[:, t - 1::-1][:, :m] @ a + b * noise[:, t]
    return out


def nonar_from_noise(path, sigma, length_scale, noise, order=DEFAULT_ORDER):
    """The NONAR recursion of :func:`nonar` (numba) on given standard normals ``noise``.

    ``path`` from :func:`frozen_path` (along-wind component ``"u"``), ``sigma`` per sample in
    m/s, ``noise`` of shape ``(m, n)``.  The output is linear in ``noise``, so a limit state can
    carry the turbulence as ``n`` standard normal inputs (section 5.3).
    """
    noise = np.ascontiguousarray(np.atleast_2d(np.asarray(noise, dtype=float)))
    path = np.asarray(path, dtype=float)
    n = noise.shape[1]
    sigma = _history("sigma_u", sigma, n)
    if path.shape != (n, 2) or np.any(sigma < 0.0) or not np.all(np.isfinite(noise)):
        raise ValueError(f"nonar_from_noise: need path ({n}, 2), sigma >= 0 and finite noise, "
                         f"got path {path.shape}")
    out = np.empty_like(noise)
    q_step, f_tab, g_tab = _correlation_tables()
    _nonar_kernel(sigma, np.ascontiguousarray(path[:, 0]), np.ascontiguousarray(path[:, 1]),
                  1.0 / float(length_scale), q_step, f_tab, g_tab, int(order), noise, out)
    return out


def nonar(mean_speed_history, dt, sigma_u, length_scale, rng, vehicle_speed_history=None,
          alpha_w=0.0, order=DEFAULT_ORDER, n_realisations=None, component="u"):
    """Nonstationary turbulence by the NONAR method (eq. 2.50-2.55), numba recursion.

    Parameters
    ----------
    mean_speed_history : array_like
        Mean wind ``u0(t)`` in m/s at ``t = 0, dt, ...`` (e.g. a storm's mean history).
    dt : float
        Time step in s.
    sigma_u : array_like or float
        ``sigma_u'(t)`` in m/s, per sample or constant (e.g.
        ``turbulence_std(u0(t), z, z0)`` of eq. 2.76); the modulating function of eq. 2.52.
    length_scale : float
        Along-wind integral length ``L_u'x`` in m (eq. 3.41), fixed by the terrain and height.
    rng : numpy.random.Generator or int
        Random source or seed.
    vehicle_speed_history : array_like or float, optional
        Vehicle speed ``v(t)`` in m/s; ``None`` gives the turbulence at a fixed anemometer.
    alpha_w : array_like or float, optional
        Wind angle in rad (0: crosswind, +pi/2: headwind).
    order : int, optional
        AR order ``p``.
    n_realisations : int, optional
        Independent records sharing the coefficients; ``None`` returns one 1-D record.
    component : {"u", "v"}, optional
        ``"u"``: the along-wind turbulence ``u'``; ``"v"``: the horizontal crosswind component
        ``v'`` of the same isotropic field (pass its own ``sigma_v`` as ``sigma_u`` and the same
        ``L_u'x``: isotropy gives it the transverse correlation, integral length ``L_u'x / 2``
        at a fixed point).  The two components are uncorrelated at equal times.

    Returns
    -------
    ndarray
        ``u'`` (or ``v'``) in m/s, shape ``(n,)`` or ``(n_realisations, n)``.

    Notes
    -----
    At each step ``A(t) = -N^-1 M`` and ``B(t)`` follow from the target covariance (module
    docstring) by eq. 2.54-2.55; ``A_0 = 1`` and ``eps ~ N(0, 1)``.  The dissertation writes
    ``A = N^-1 M``; the minus sign follows from eq. 2.54.  Steps whose covariance window repeats
    (stationary stretches) reuse the coefficients.  The order ``p`` sets the longest lag that is
    reproduced exactly, ``p dt``; beyond it the AR(p) model extrapolates.  Measured for the
    default 30 at ``dt = 0.1 s``, ``L / u0 = 5 s``: the spectrum is within 3 % of the target
    above 0.05 Hz and about 5 % high at 0.02-0.05 Hz; the cost is about 4 microseconds per
    sample when every step needs new coefficients (``bench/bench_turbulence.py``).  The output
    is the point-sampled process, so its spectrum is the target folded at the Nyquist
    frequency; filter or average it as the anemometer or vehicle would.  The noise is drawn as
    ``rng.standard_normal((n_realisations, n))``.  Assumes Taylor's hypothesis and isotropy
    (as Cooper's spectrum does, without its eq. 3.40 shortening of the oblique length scale).
    """
    u0 = np.asarray(mean_speed_history, dtype=float)
    path = _component_path(frozen_path(u0, dt, vehicle_speed_history, alpha_w), component)
    n = u0.size
    sigma = _history("sigma_u", sigma_u, n)
    if np.any(sigma < 0.0):
        raise ValueError("sigma_u must be >= 0 m/s")
    if not np.isfinite(length_scale) or length_scale <= 0.0:
        raise ValueError(f"length_scale must be finite and > 0 m, got {length_scale!r}")
    if int(order) != order or order < 1:
        raise ValueError(f"order must be an integer >= 1, got {order!r}")
    rng = _rng(rng)
    noise = rng.standard_normal((1 if n_realisations is None else int(n_realisations), n))
    out = np.empty_like(noise)
    q_step, f_tab, g_tab = _correlation_tables()
    _nonar_kernel(sigma, np.ascontiguousarray(path[:, 0]), np.ascontiguousarray(path[:, 1]),
                  1.0 / float(length_scale), q_step, f_tab, g_tab, int(order), noise, out)
    return out[0] if n_realisations is None else out
