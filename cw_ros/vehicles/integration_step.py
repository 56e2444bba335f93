"""The fixed RK4 step of the road kernels, from the model's own spectrum (issue 10).

Why a rule: the kernels integrate with the classical Runge-Kutta method at a fixed step.  Its
absolute-stability region meets the negative real axis at ``|lambda dt| = 2.785``.  The
stiffest mode of the road models is the driver's course-angle loop: the course angle
``psi + atan(v / V)`` (eq. 4.27) feeds back through the derivative gain ``K_D2 / tau_D``
(80 rad/rad, ``cw_ros.vehicles.driver``) and the front cornering stiffness, so its eigenvalue
grows as ``1 / V``: linearised at rest, about -9 800/s for the car and -13 300/s for the van at
1 m/s, -1 800/s and -2 500/s at 20 km/h, -500/s and -900/s at 80 km/h.  A 2-ms step is
therefore unstable on that mode below about 40 km/h for the car (the steering then chatters
against its lock, held only by the clip), and the results there depend on the step
(``docs/engineer.md``, *Road vehicle dynamics*).  Without the driver the stiffest modes are
the lateral tyre mode ``C_alpha / (m V)`` and the unsprung masses' damping (about -860/s for
the van at any speed).

The rule: linearise the kernel's own right-hand side at rest (every state 0, no wind) by
central differences, take the largest step at which every eigenvalue with a negative real
part lies inside RK4's stability region, multiply by ``SAFETY`` and cap at the model's default
step; the result is the cap divided by a whole number, so a record's sample times stay on
the default step's grid.  Eigenvalues with a real part at or above zero (the neutral lateral
position and heading, the driver's integrators, a slowly divergent vehicle without driver) are
set by the physics, not by the step, and do not enter.

Assumptions and validity: the rest state is the stiffest state the records reach.  The tyres'
slope ``dF_y / d alpha`` is largest at zero slip (Dugoff, eq. 4.21-4.24: saturation, a lifted
wheel or the steering lock only lower it), and the aerodynamic terms the wind adds to the
Jacobian are small beside the tyres' (``rho A c V_res`` against ``C_alpha / V``).  A record
with acceleration or braking is stepped at its slowest speed.  ``SAFETY`` = 0.7 keeps
``|lambda dt| <= 1.95`` on the real axis, where RK4's amplification factor is positive (the
fast mode decays without alternating sign); it leaves the 2-ms step wherever that step
was stable with that margin (every class at 80 km/h and above), so those results are
unchanged bit for bit.
"""

import math

import numpy as np

SAFETY = 0.7           # fraction of the RK4 stability limit (module notes)
JACOBIAN_STEP = 1e-7   # central-difference step on the states (their scales: m, rad, m/s)


def _rk4_amplification(z):
    return abs(1.0 + z + z * z / 2.0 + z ** 3 / 6.0 + z ** 4 / 24.0)


def rk4_stable_step(eigenvalues):
    """The largest ``dt`` with every eigenvalue of negative real part in RK4's region (s).

    ``inf`` when there is none.  Along each eigenvalue's ray from the origin the region's
    boundary is found by bisection on ``|R(lambda dt)| = 1`` (the region is star-shaped about
    the origin in the left half-plane, so the first crossing is the boundary).
    """
    best = math.inf
    for lam in np.asarray(eigenvalues, dtype=complex).ravel():
        if not lam.real < 0.0:
            continue
        # bracket: inside at 0+, outside at 3 / |lambda| (in the left half-plane the region lies
        # inside |z| < 2.97; a ray reaching further would only make the step smaller: safe)
        lo, hi = 0.0, 3.0 / abs(lam)
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if _rk4_amplification(lam * mid) <= 1.0:
                lo = mid
            else:
                hi = mid
        best = min(best, lo)
    return best


def jacobian(rhs, n_states, h=JACOBIAN_STEP):
    """``d rhs / d x`` at ``x = 0``, ``t = 0`` by central differences, shape (n, n)."""
    jac = np.empty((n_states, n_states))
    for j in range(n_states):
        e = np.zeros(n_states)
        e[j] = h
        jac[:, j] = (rhs(e) - rhs(-e)) / (2.0 * h)
    return jac


def stable_step(rhs, n_states, dt_max, safety=SAFETY):
    """The integration step of the module's rule for a right-hand side ``rhs(x)`` (s).

    ``dt_max / k`` for the smallest whole ``k`` with ``dt_max / k <= safety * (RK4 limit)``.
    """
    limit = safety * rk4_stable_step(np.linalg.eigvals(jacobian(rhs, n_states)))
    if limit >= dt_max:
        return float(dt_max)
    return float(dt_max) / math.ceil(dt_max / limit - 1e-9)


def _main():
    """Print the stiffest eigenvalue and the rule's step per road class and speed."""
    from cw_ros.vehicles import car_trailer, road_vehicle
    from cw_ros.vehicles.catalogue import default_vehicle_directory, load_catalogue
    from cw_ros.vehicles.driver import PIDDriver
    from cw_ros.vehicles.ranking import load_model
    speeds_kmh = (3.6, 10.0, 20.0, 40.0, 60.0, 80.0, 130.0)
    print("rule's RK4 step in ms (stiffest eigenvalue in 1/s), driver on; alpha_w 0, dry")
    print(f"{'class':18s}" + "".join(f"{v:>16g}" for v in speeds_kmh) + "  km/h")
    catalogue = load_catalogue(default_vehicle_directory())
    for name, vehicle in catalogue.items():
        if vehicle.kind != "road":
            continue
        model = load_model(vehicle)
        kernel = car_trailer if isinstance(model, car_trailer.CarTrailer) else road_vehicle
        cells = []
        for kmh in speeds_kmh:
            dt = kernel.integration_step(model, kmh / 3.6, 0.9, 0.0, PIDDriver())
            rhs = kernel.rest_rhs(model, kmh / 3.6, 0.9, 0.0, PIDDriver())
            lam = np.linalg.eigvals(jacobian(rhs, kernel.N_STATES))
            stiffest = lam[np.argmax(np.abs(lam))]
            cells.append(f"{dt * 1e3:.3g} ({stiffest.real:.0f})")
        print(f"{name:18s}" + "".join(f"{c:>16s}" for c in cells))


if __name__ == "__main__":
    _main()
