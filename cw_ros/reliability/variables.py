"""Random variables and the Rosenblatt mapping to standard normal space (section 5.3).

Every reliability method works in the space of independent standard normal variables ``u``;
the limit state is evaluated at the physical point ``x = T(u)``.  For independent marginals
``T`` is ``x_i = F_i^-1(Phi(u_i))`` (the Nataf transformation with zero correlation).  A
conditional variable, e.g. the gust duration given its amplitude (eq. 2.77), is mapped by the
Rosenblatt transformation [169]: ``x_i = F_i^-1(Phi(u_i) | x_parents)``, with the parents'
physical values parametrising the child's distribution, so parents must come first.

Tails: ``F^-1(Phi(u))`` is evaluated as ``F^-1(Phi(u))`` for ``u <= 0`` and as
``isf(Phi(-u))`` for ``u > 0`` so that probabilities of 1e-7 and below keep their relative
precision on both sides (``Phi(u)`` rounds to 1 near ``u = 8.3`` in double precision).
Normal and lognormal variables take a closed-form path (exact, and fast enough for Monte Carlo
with 1e8 numbers).
"""

from dataclasses import dataclass, field, replace
from typing import Callable, Sequence

import numpy as np
from scipy import stats

from cw_ros.wind.gust_parameters import normalised_duration_given_amplitude

EULER_GAMMA = 0.5772156649015329  # Euler-Mascheroni constant (Gumbel mean)


def _frozen_params(dist):
    """Shape, loc and scale of a frozen scipy.stats distribution, by name."""
    names = dist.dist.shapes.split(", ") if dist.dist.shapes else []
    params = dict(zip(names + ["loc", "scale"], dist.args))
    params.update(dist.kwds)
    params.setdefault("loc", 0.0)
    params.setdefault("scale", 1.0)
    return params


def _standard_to_distribution(dist, u):
    """``F^-1(Phi(u))`` with both tails kept precise (see module notes)."""
    name = dist.dist.name
    if name in ("norm", "lognorm"):
        p = _frozen_params(dist)
        if name == "norm":
            return p["loc"] + p["scale"] * u
        return p["loc"] + p["scale"] * np.exp(p["s"] * u)
    lower = u <= 0.0
    # Evaluate both branches on the whole array (broadcast-safe for conditional parameters),
    # each on the side where it is precise.
    from_cdf = dist.ppf(stats.norm.cdf(np.where(lower, u, 0.0)))
    from_sf = dist.isf(stats.norm.sf(np.where(lower, 0.0, u)))
    return np.where(lower, from_cdf, from_sf)


def _distribution_to_standard(dist, x):
    """``Phi^-1(F(x))`` with both tails kept precise."""
    name = dist.dist.name
    if name in ("norm", "lognorm"):
        p = _frozen_params(dist)
        if name == "norm":
            return (x - p["loc"]) / p["scale"]
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.log((x - p["loc"]) / p["scale"]) / p["s"]
    cdf = dist.cdf(x)
    sf = dist.sf(x)
    return np.where(cdf <= sf, stats.norm.ppf(cdf), stats.norm.isf(sf))


@dataclass(frozen=True)
class RandomVariable:
    """One input of a limit state: a frozen scipy.stats distribution, or a conditional one.

    Parameters
    ----------
    distribution : scipy.stats frozen distribution or callable
        Either a frozen distribution (an independent variable), or, with ``parents``, a
        callable ``f(*parent_values) -> frozen distribution`` whose parameters are arrays of
        the parents' physical values (one per point of the batch).
    name : str or None
        Name used in reports and sensitivity tables (default ``x<i>`` by position).
    parents : tuple of int
        Indices of the variables this one is conditioned on; they must precede it.
    """

    distribution: object
    name: str | None = None
    parents: tuple = field(default=())

    def __post_init__(self):
        if self.parents:
            if not callable(self.distribution):
                raise ValueError(
                    f"distribution of conditional variable {self.name!r} must be callable, "
                    f"got {self.distribution!r}")
        elif not hasattr(self.distribution, "ppf") or not hasattr(self.distribution, "dist"):
            raise ValueError(
                f"distribution of {self.name!r} must be a frozen scipy.stats distribution, "
                f"got {self.distribution!r}")

    def conditional_distribution(self, parent_values=()):
        """The (frozen) distribution given the parents' physical values."""
        if not self.parents:
            return self.distribution
        return self.distribution(*parent_values)

    def from_standard(self, u, parent_values=()):
        """Physical values from standard normal ``u`` (1-D array)."""
        return _standard_to_distribution(self.conditional_distribution(parent_values), u)

    def to_standard(self, x, parent_values=()):
        """Standard normal values from physical ``x`` (1-D array)."""
        return _distribution_to_standard(self.conditional_distribution(parent_values), x)


def _positive(name, value):
    value = float(value)
    if not np.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} must be positive and finite, got {value!r}")
    return value


def _finite(name, value):
    value = float(value)
    if not np.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return value


def normal(mean, std, name=None):
    """Normal variable with the given mean and standard deviation."""
    return RandomVariable(stats.norm(_finite("mean", mean), _positive("std", std)), name)


def lognormal(mean, std, name=None):
    """Lognormal variable given by its own mean and standard deviation (not of ``ln x``).

    Notes
    -----
    ``sigma_ln^2 = ln(1 + (std/mean)^2)``, ``mu_ln = ln(mean) - sigma_ln^2 / 2``.
    """
    mean = _positive("mean", mean)
    std = _positive("std", std)
    s2 = np.log1p((std / mean) ** 2)
    return RandomVariable(stats.lognorm(s=np.sqrt(s2), scale=mean * np.exp(-0.5 * s2)), name)


def half_normal(scale=1.0, loc=0.0, name=None):
    """Half-normal variable ``loc + scale |N(0,1)|`` (the normalised gust amplitude, eq. 2.74)."""
    return RandomVariable(
        stats.halfnorm(loc=_finite("loc", loc), scale=_positive("scale", scale)), name)


def gumbel(mean, std, name=None):
    """Gumbel (largest values) variable given by its mean and standard deviation.

    Notes
    -----
    ``scale = std sqrt(6) / pi``, ``loc = mean - gamma scale`` with Euler's gamma.
    """
    scale = _positive("std", std) * np.sqrt(6.0) / np.pi
    return RandomVariable(stats.gumbel_r(_finite("mean", mean) - EULER_GAMMA * scale, scale), name)


def uniform(low, high, name=None):
    """Uniform variable on ``[low, high]``."""
    low = _finite("low", low)
    high = _finite("high", high)
    if high <= low:
        raise ValueError(f"high must exceed low, got low={low!r}, high={high!r}")
    return RandomVariable(stats.uniform(low, high - low), name)


def weibull(shape, scale, name=None):
    """Two-parameter Weibull variable (shape ``k``, scale ``c``), as for mean wind speed (2.2)."""
    return RandomVariable(
        stats.weibull_min(_positive("shape", shape), scale=_positive("scale", scale)), name)


def gust_duration_given_amplitude(amplitude_index, amplitude_scale=1.0, mean_duration=1.0,
                                  name="T"):
    """Gust duration conditioned on the gust amplitude, eq. 2.77-2.78.

    Parameters
    ----------
    amplitude_index : int
        Index of the amplitude variable ``A`` (physical, m/s) in the variable list.
    amplitude_scale : float
        ``sigma_u'`` in m/s, so that ``A~ = A / sigma_u'`` (1 for a normalised amplitude).
    mean_duration : float
        ``T_bar`` in s (eq. 2.79), so that ``T = T_bar T~`` (1 for a normalised duration).
    name : str
        Variable name.

    Returns
    -------
    RandomVariable
        ``T | A`` lognormal with median ``T_bar 0.95 A~^1.42`` and log standard deviation 0.6.

    Notes
    -----
    The amplitude is clipped at 1e-100 sigma_u' from below so that an amplitude of exactly
    zero does not give a zero scale (NaN durations): the half-normal's lower end, which double
    precision reaches below ``u`` of about -8.3 (lines along a direction other than the
    amplitude axis go there).  1e-300 underflowed to a zero scale (``A~^1.42``).
    """
    sigma_u = _positive("amplitude_scale", amplitude_scale)
    t_bar = _positive("mean_duration", mean_duration)

    def duration(a):
        a_norm = np.maximum(np.asarray(a, dtype=float) / sigma_u, 1e-100)
        t_norm = normalised_duration_given_amplitude(a_norm)
        return stats.lognorm(s=_frozen_params(t_norm)["s"], scale=t_bar * t_norm.median())

    return RandomVariable(duration, name, parents=(int(amplitude_index),))


class StochasticModel:
    """An ordered set of random variables and its mapping to standard normal space.

    Parameters
    ----------
    variables : sequence of RandomVariable or frozen scipy.stats distributions
        Frozen distributions are taken as independent variables named ``x1, x2, ...``.

    Notes
    -----
    The mapping is the Rosenblatt transformation in the given order; with independent
    variables it is the Nataf transformation without correlation.  Correlated marginals
    (Nataf with a correlation matrix) are not provided: no input of the crosswind models needs
    it (chapter 5 lists independent aerodynamic coefficients and the gust pair ``A``, ``T``).
    """

    def __init__(self, variables: Sequence):
        if isinstance(variables, StochasticModel):
            variables = variables.variables
        items = []
        for i, v in enumerate(variables):
            if not isinstance(v, RandomVariable):
                v = RandomVariable(v)
            items.append(v if v.name else replace(v, name=f"x{i + 1}"))
        if not items:
            raise ValueError("variables must not be empty")
        names = [v.name for v in items]
        if len(set(names)) != len(names):
            raise ValueError(f"variable names must be unique, got {names}")
        for i, v in enumerate(items):
            for p in v.parents:
                if not 0 <= p < i:
                    raise ValueError(
                        f"variable {i} ({v.name!r}) has parent index {p}; parents must come "
                        "before the child (Rosenblatt order)")
        self.variables = tuple(items)

    @property
    def dim(self):
        """Number of random variables."""
        return len(self.variables)

    @property
    def names(self):
        """Variable names, in order."""
        return [v.name for v in self.variables]

    def _check(self, name, a):
        a = np.asarray(a, dtype=float)
        if a.ndim == 1 and a.shape[0] == self.dim:
            a = a[None, :]
        if a.ndim != 2 or a.shape[1] != self.dim:
            raise ValueError(f"{name} must have shape (n, {self.dim}), got {a.shape}")
        return a

    def to_physical(self, u):
        """Map standard normal points ``u`` (n x d) to physical points ``x`` (n x d)."""
        u = self._check("u", u)
        x = np.empty_like(u)
        for i, v in enumerate(self.variables):
            x[:, i] = v.from_standard(u[:, i], [x[:, p] for p in v.parents])
        return x

    def to_standard(self, x):
        """Map physical points ``x`` (n x d) to standard normal points ``u`` (n x d)."""
        x = self._check("x", x)
        u = np.empty_like(x)
        for i, v in enumerate(self.variables):
            u[:, i] = v.to_standard(x[:, i], [x[:, p] for p in v.parents])
        return u


def as_model(variables):
    """A :class:`StochasticModel` from a model or a sequence of variables."""
    if isinstance(variables, StochasticModel):
        return variables
    return StochasticModel(variables)


def limit_state_in_standard_space(g: Callable, model: StochasticModel):
    """Wrap ``g(x)`` as ``G(u) = g(T(u))`` with shape checks, counting calls.

    Returns
    -------
    callable
        ``G(u) -> values`` with attribute ``n_calls`` (number of points evaluated).
    """

    def G(u):
        x = model.to_physical(u)
        values = np.asarray(g(x), dtype=float).reshape(-1)
        if values.shape[0] != x.shape[0]:
            raise ValueError(
                f"g must return one value per point: got {values.shape[0]} values for "
                f"{x.shape[0]} points")
        if np.isnan(values).any():
            bad = x[np.isnan(values)][0]
            raise ValueError(f"g returned NaN at x = {bad.tolist()}")
        G.n_calls += x.shape[0]
        return values

    G.n_calls = 0
    return G
