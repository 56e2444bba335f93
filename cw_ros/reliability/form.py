"""First-order reliability method, FORM (section 5.4.1, eq. 5.10-5.11).

The design point (most probable point) ``u*`` is the point of the limit state ``G(u) = 0``
nearest the origin of standard normal space; ``beta = |u*|`` (eq. 5.11) and
``pf = Phi(-beta)`` (eq. 5.10).  It is found by the improved HL-RF algorithm of Zhang & Der
Kiureghian (1997): the HL-RF direction with an Armijo step on the merit function
``m(u) = |u|^2 / 2 + c |G(u)|``, which converges where plain HL-RF oscillates.

Several design points (``form_restarts``, issue 10 item 2): where the failure domain is a union
of modes (the road vehicle's overturning, drift and yaw, eq. 5.6) or has branches, one search
finds one design point.  After it, the limit state is *deflated* there by the bulge of
Der Kiureghian & Dakessian (1998), ``B(u) = s (r^2 - |u - u*|^2)^2`` inside ``|u - u*| < r``,
which lifts ``G`` above 0 around ``u*`` so that a new search cannot return to it, and the search
restarts from a point that excludes it (the mirror image ``-u*``, or the origin).  A point the
restarted search converges to outside every bulge is a genuine design point of ``G`` (``B`` and
its gradient vanish there); one on a bulge's rim is not (the search does not converge there, or
ends inside a bulge) and is reported but left out of the union.  The union of the genuine
points' half-spaces (a series system, first order) gives
``P_f = 1 - Phi_m(beta; R)``, ``R_ij = alpha_i . alpha_j`` (Ditlevsen & Madsen 1996, ch. 14).
"""

import math
import warnings
from dataclasses import dataclass
from dataclasses import replace as dataclasses_replace

import numpy as np
from scipy import stats

from cw_ros.reliability.result import ReliabilityResult, check_confidence
from cw_ros.reliability.variables import as_model, limit_state_in_standard_space

ARMIJO_SLOPE = 0.5  # sufficient-decrease constant a (Zhang & Der Kiureghian 1997)
ARMIJO_SHRINK = 0.5  # step reduction b (Zhang & Der Kiureghian 1997)
MERIT_FACTOR = 2.0  # c = 2 |u| / |grad G| > |u| / |grad G|, their descent condition


@dataclass(frozen=True)
class FormResult(ReliabilityResult):
    """FORM estimate: a :class:`ReliabilityResult` with the design point.

    Attributes
    ----------
    design_point_u, design_point_x : numpy.ndarray
        Design point in standard normal and in physical space.
    alpha : numpy.ndarray
        Unit vector from the origin towards failure at the design point, ``-grad G / |grad G|``
        (the important direction for line sampling).
    importance : dict
        Importance factors ``alpha_i^2`` by variable name (they sum to 1).
    iterations : int
        HL-RF iterations taken.
    converged : bool
        Whether both convergence criteria were met.
    """

    design_point_u: np.ndarray | None = None
    design_point_x: np.ndarray | None = None
    alpha: np.ndarray | None = None
    importance: dict | None = None
    iterations: int = 0
    converged: bool = False


def _value_and_gradient(G, u, h):
    """``G(u)`` and its forward-difference gradient from one batch of d+1 points."""
    points = np.vstack([u, u + h * np.eye(u.size)])
    values = G(points)
    return values[0], (values[1:] - values[0]) / h


def form(g, variables, *, u0=None, max_iter=100, tol_g=1e-6, tol_u=1e-4, fd_step=1e-6,
         max_halvings=12, confidence=0.95):
    """Reliability index and failure probability by FORM (eq. 5.10-5.11), iHL-RF search.

    Parameters
    ----------
    g : callable
        Limit state ``g(x) -> values`` for a batch ``x`` (n, d); failure where ``g <= 0``.
    variables : sequence or StochasticModel
        The random inputs.
    u0 : array_like, optional
        Starting point in standard normal space (default the origin).
    max_iter : int
        Maximum HL-RF iterations.
    tol_g : float
        Convergence when ``|G(u)| <= tol_g |G(u0)|``.
    tol_u : float
        Convergence when ``|u - (alpha . u) alpha| <= tol_u max(1, |u|)`` (``u`` parallel to
        the gradient, the optimality condition).
    fd_step : float
        Forward-difference step in standard normal space (raise it for a noisy ``g``).
    max_halvings : int
        Armijo step reductions before the step is taken anyway.
    confidence : float
        Kept for a uniform interface; FORM has no confidence interval.

    Returns
    -------
    FormResult
        ``pf = Phi(-beta)``; ``cov`` and ``ci`` are NaN: FORM has no sampling error, and its
        approximation error (the curvature of the limit state, section 5.4.1) is not
        estimated, so a number there would claim a precision it does not have.  ``beta`` is
        negative when the origin already fails.

    Notes
    -----
    Assumptions: one dominant design point and a limit state close to linear there in
    standard normal space (accurate for linear limit states in normal variables, eq. 5.10;
    poor for strongly curved, multi-branch or high-dimensional nonlinear problems, where the
    simulation methods apply).  Each iteration evaluates ``g`` once on d+1 points (the trial
    point and its finite-difference neighbours), plus d+1 per rejected Armijo trial.

    References
    ----------
    Hasofer & Lind (1974), J. Eng. Mech. 100:111-121; Rackwitz & Fiessler (1978), Comput.
    Struct. 9:489-494; Zhang & Der Kiureghian (1997), Proc. 7th IFIP WG 7.5, 297-304.
    """
    model = as_model(variables)
    confidence = check_confidence(confidence)
    if fd_step <= 0:
        raise ValueError(f"fd_step must be positive, got {fd_step!r}")
    d = model.dim
    u = np.zeros(d) if u0 is None else np.asarray(u0, dtype=float).reshape(-1).copy()
    if u.size != d:
        raise ValueError(f"u0 must have {d} components, got {u.size}")
    G = limit_state_in_standard_space(g, model)
    u, value, grad, iterations, converged, g_origin_sign = _search(
        G, u, u0 is not None, max_iter, tol_g, tol_u, fd_step, max_halvings)
    if not converged:
        warnings.warn(f"FORM did not converge in {max_iter} iterations (|G| = {value:.3g})",
                      RuntimeWarning, stacklevel=2)
    return _result(G, model, u, value, grad, iterations, converged, g_origin_sign, confidence)


def _search(G, u, started_elsewhere, max_iter, tol_g, tol_u, fd_step, max_halvings,
            origin_scale=False):
    """The iHL-RF search from ``u`` on ``G`` (standard space); see :func:`form`.

    ``origin_scale``: ``tol_g`` relative to ``|G(0)|`` instead of ``|G(u)|`` at the start (a
    restart may start on the limit state itself).  Returns ``(u, G(u), grad G(u),
    iterations, converged, sign of G at the origin)``.
    """
    d = u.size
    value, grad = _value_and_gradient(G, u, fd_step)
    at_origin = G(np.zeros((1, d)))[0] if started_elsewhere else value
    g_origin_sign = np.sign(at_origin)
    scale = at_origin if origin_scale else value
    g_scale = abs(scale) if scale != 0.0 else 1.0
    converged = False
    iterations = 0
    for iterations in range(1, max_iter + 1):
        grad_norm = np.linalg.norm(grad)
        if grad_norm == 0.0:
            raise ValueError(f"gradient of g vanishes at u = {u.tolist()}; FORM cannot proceed")
        alpha = -grad / grad_norm
        residual = np.linalg.norm(u - (alpha @ u) * alpha)
        if abs(value) <= tol_g * g_scale and residual <= tol_u * max(1.0, np.linalg.norm(u)):
            converged = True
            break
        direction = ((grad @ u - value) / grad_norm ** 2) * grad - u  # HL-RF step
        c = MERIT_FACTOR * max(np.linalg.norm(u), np.linalg.norm(u + direction)) / grad_norm
        merit = 0.5 * u @ u + c * abs(value)
        slope = u @ direction + c * np.sign(value) * (grad @ direction)
        if value == 0.0:
            slope = u @ direction + c * abs(grad @ direction)
        step = 1.0
        for _ in range(max_halvings):
            trial = u + step * direction
            t_value, t_grad = _value_and_gradient(G, trial, fd_step)
            if 0.5 * trial @ trial + c * abs(t_value) <= merit + ARMIJO_SLOPE * step * slope:
                break
            step *= ARMIJO_SHRINK
        u, value, grad = trial, t_value, t_grad
    else:
        iterations = max_iter
    return u, value, grad, iterations, converged, g_origin_sign


def _result(G, model, u, value, grad, iterations, converged, g_origin_sign, confidence):
    grad_norm = np.linalg.norm(grad)
    alpha = -grad / grad_norm
    beta = float(np.linalg.norm(u)) * (1.0 if g_origin_sign >= 0 else -1.0)
    pf = float(stats.norm.sf(beta))
    return FormResult(
        pf=pf, cov=float("nan"), ci=(float("nan"), float("nan")), n_calls=G.n_calls,
        beta=beta, method="form", confidence=confidence,
        details={"g_at_design_point": float(value), "gradient_norm": float(grad_norm)},
        design_point_u=u, design_point_x=model.to_physical(u)[0], alpha=alpha,
        importance=dict(zip(model.names, (alpha ** 2).tolist())),
        iterations=iterations, converged=converged)


BULGE_RADIUS = 0.5   # r = 0.5 max(|beta*|, 1): Der Kiureghian & Dakessian (1998) use 0.1-0.5 beta
BULGE_HEIGHT = 2.0   # B(u*) = 2 |grad G(u*)| r: G at u* lifted by twice its fall over one radius


@dataclass(frozen=True)
class MultiFormResult(ReliabilityResult):
    """FORM with restarts: every design point found and the first-order union.

    Attributes
    ----------
    points : tuple of FormResult
        The design points in the order found (the first is plain FORM's); ``n_calls`` of each
        is its own search's.
    genuine : tuple of bool
        Per point: a design point of ``g`` itself (converged outside every earlier bulge); the
        first is plain FORM's and always counted (its ``converged`` says whether it did).
    correlation : numpy.ndarray
        ``alpha_i . alpha_j`` of the genuine points (the first-order correlation of their
        linearised safety margins).
    """

    points: tuple = ()
    genuine: tuple = ()
    correlation: np.ndarray | None = None


def union_probability(betas, alphas):
    """First-order probability of the union of half-spaces ``alpha_i . u >= beta_i``.

    ``1 - Phi_m(beta; R)``, ``R = A A^T`` (series system; exact for half-spaces in standard
    normal space).  Parallel directions (``R`` singular) are allowed.
    """
    betas = np.asarray(betas, dtype=float).reshape(-1)
    alphas = np.atleast_2d(np.asarray(alphas, dtype=float))
    if betas.size == 1:
        return float(stats.norm.sf(betas[0]))
    r = alphas @ alphas.T
    safe = stats.multivariate_normal(mean=np.zeros(betas.size), cov=r, allow_singular=True)
    return float(min(max(1.0 - safe.cdf(betas), float(stats.norm.sf(betas.min()))), 1.0))


def form_restarts(g, variables, *, n_points=2, start="mirror", bulge_radius=BULGE_RADIUS,
                  bulge_height=BULGE_HEIGHT, max_iter=100, tol_g=1e-6, tol_u=1e-4,
                  fd_step=1e-6, max_halvings=12, confidence=0.95):
    """FORM, then restarts on the deflated limit state for further design points.

    Parameters
    ----------
    g, variables, max_iter, tol_g, tol_u, fd_step, max_halvings, confidence
        As :func:`form` (each search gets ``max_iter``).
    n_points : int
        Design points to look for (>= 1; 1 is plain FORM).
    start : str
        Where a restart begins: ``"mirror"`` (``-u*`` of the last point found: the other
        side of the origin, e.g. the mirrored wind side of a symmetric problem) or
        ``"origin"``.
    bulge_radius, bulge_height : float
        The deflation (module notes): ``r = bulge_radius max(|beta*|, 1)``,
        ``B(u*) = bulge_height |grad G(u*)| r``.

    Returns
    -------
    MultiFormResult
        ``pf`` the first-order union of the genuine points (``union_probability``), ``beta``
        its generalised index; ``cov``, ``ci`` NaN as FORM's; ``details["betas"]`` the
        points' indices.

    Notes
    -----
    Assumptions: those of FORM at each point, and that the union of the points' half-spaces
    stands for the failure domain (modes whose design points were not found are missed: a
    lower bound in that sense).  A restart costs as much as a FORM search.  A restart that
    ends on a bulge (not genuine) means no further design point was found from that start; it
    does not prove there is none.

    References
    ----------
    Der Kiureghian & Dakessian (1998), Multiple design points in first and second-order
    reliability, Struct. Saf. 20:37-49; Ditlevsen & Madsen (1996), Structural Reliability
    Methods, Wiley, ch. 14 (series systems).
    """
    model = as_model(variables)
    confidence = check_confidence(confidence)
    if int(n_points) < 1:
        raise ValueError(f"n_points must be >= 1, got {n_points!r}")
    if start not in ("mirror", "origin"):
        raise ValueError(f"start must be mirror or origin, got {start!r}")
    for name, value in (("bulge_radius", bulge_radius), ("bulge_height", bulge_height),
                        ("fd_step", fd_step)):
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    G = limit_state_in_standard_space(g, model)
    bulges = []          # (centre, radius, s)

    def deflated(u):
        u = np.atleast_2d(u)
        values = G(u)
        for centre, radius, s in bulges:
            q = radius * radius - np.sum((u - centre) ** 2, axis=1)
            values = values + np.where(q > 0.0, s * q * q, 0.0)
        return values

    points, genuine = [], []
    u = np.zeros(model.dim)
    for k in range(int(n_points)):
        calls = G.n_calls
        u, value, grad, it, conv, sign = _search(deflated, u, k > 0, max_iter, tol_g, tol_u,
                                                 fd_step, max_halvings, origin_scale=True)
        outside = all(np.linalg.norm(u - c) >= r for c, r, _ in bulges)
        # the first point is plain FORM's, counted as form() counts it (converged or not)
        ok = True if k == 0 else bool(conv and outside)
        if k == 0 and not conv:
            warnings.warn(f"FORM did not converge in {max_iter} iterations (|G| = "
                          f"{value:.3g})", RuntimeWarning, stacklevel=2)
        res = _result(G, model, u, value, grad, it, conv, sign, confidence)
        points.append(dataclasses_replace(res, n_calls=G.n_calls - calls))
        genuine.append(ok)
        if k > 0 and not ok:
            break
        radius = bulge_radius * max(abs(res.beta), 1.0)
        slope = float(np.linalg.norm(grad))
        bulges.append((u.copy(), radius, bulge_height * slope * radius / radius ** 4))
        u = -u if start == "mirror" else np.zeros(model.dim)
    good = [p for p, ok in zip(points, genuine) if ok]
    alphas = np.array([p.alpha for p in good])
    betas = [p.beta for p in good]
    pf = union_probability(betas, alphas)
    return MultiFormResult(
        pf=pf, cov=float("nan"), ci=(float("nan"), float("nan")), n_calls=G.n_calls,
        beta=float(stats.norm.isf(pf)), method=f"form with restarts ({len(good)} design "
        f"point{'s' if len(good) != 1 else ''})", confidence=confidence,
        details={"betas": [float(b) for b in betas], "start": start,
                 "bulge_radius": bulge_radius, "bulge_height": bulge_height},
        points=tuple(points), genuine=tuple(genuine), correlation=alphas @ alphas.T)
