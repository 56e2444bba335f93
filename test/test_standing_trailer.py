"""The car with trailer held in a queue (``car_trailer.simulate(standing=True)``, issue 10).

References independent of the kernel: the compliant quasi-static wheel loads of each unit
(``failure_modes.quasi_static_axle_loads``), and the axles' lateral forces by the force
method: the statically indeterminate split of the four axles and the hitch that minimises the
tyres' complementary energy ``sum F_j^2 / k_j`` under the four balances (a KKT system solved
here), where the kernel solves for the units' displacements.
"""

import numpy as np
import pytest
from scipy.optimize import brentq

from cw_ros.vehicles import car_trailer
from cw_ros.vehicles.car_trailer import HISTORY, PERFORMANCE, CarTrailer, simulate
from cw_ros.vehicles.driver import PIDDriver
from cw_ros.vehicles.failure_modes import (LATERAL_LIMIT, quasi_static_axle_loads,
                                           road_performance)
from cw_ros.vehicles.road_vehicle import ramped_wind

COL = {name: i for i, name in enumerate(HISTORY)}
PERF = {name: i for i, name in enumerate(PERFORMANCE)}
CAR = slice(COL["fz_lf"], COL["fz_rr"] + 1)
TRAILER = slice(COL["fz_lf_t"], COL["fz_rr_t"] + 1)
DT_IN = 0.05


@pytest.fixture(scope="module", params=["car_trailer", "car_light_trailer"])
def combination(request, catalogue):
    return CarTrailer.from_catalogue(catalogue[request.param])


def _steady(u, duration=50.0, ramp=36.0):
    return ramped_wind(u, DT_IN, duration, ramp=ramp)[None, :]


def _unit_loads(unit, u, alpha_w):
    """Side force, yaw moment about the unit's centre of gravity, wheel loads; standing."""
    _, side, lift, m_x, m_y, m_z_mid = unit.coefficients.loads(u, 0.5 * np.pi - alpha_w)
    m_z = m_z_mid + 0.5 * (unit.cg_to_front_axle - unit.cg_to_rear_axle) * side
    return side, m_z, quasi_static_axle_loads(unit, side, lift, m_x, m_y)


def _force_method(ct, u, alpha_w):
    """Axle forces (car front, car rear, trailer front, trailer rear) and the hitch's.

    Minimise ``sum F_j^2 / (2 k_j)`` (``k_j`` the axle's cornering stiffness, the rigid hitch
    storing nothing) subject to the lateral and yaw balances of both units.
    """
    car, tr = ct.car, ct.trailer
    s_c, n_c, fz_c = _unit_loads(car, u, alpha_w)
    s_t, n_t, fz_t = _unit_loads(tr, u, alpha_w)
    c = car.cg_to_rear_axle + ct.e1
    d = tr.cg_to_front_axle + ct.e2
    # unknowns F_cf, F_cr, F_tf, F_tr, H; balances A f = b
    A = np.array([[1.0, 1.0, 0.0, 0.0, 1.0],
                  [car.cg_to_front_axle, -car.cg_to_rear_axle, 0.0, 0.0, -c],
                  [0.0, 0.0, 1.0, 1.0, -1.0],
                  [0.0, 0.0, tr.cg_to_front_axle, -tr.cg_to_rear_axle, -d]])
    b = np.array([-s_c, -n_c, -s_t, -n_t])
    k = np.array([car.cornering_front, car.cornering_rear, tr.cornering_front,
                  tr.cornering_rear])
    flexibility = np.diag(np.concatenate((1.0 / k, [0.0])))
    kkt = np.block([[flexibility, A.T], [A, np.zeros((4, 4))]])
    forces = np.linalg.solve(kkt, np.concatenate((np.zeros(5), b)))[:5]
    loads = np.array([fz_c[0] + fz_c[1], fz_c[2] + fz_c[3], fz_t[0] + fz_t[1],
                      fz_t[2] + fz_t[3]])
    return forces, loads, fz_c, fz_t


@pytest.mark.parametrize("alpha_deg", [0.0, 40.0])
def test_held_combination_in_a_steady_wind_is_the_force_method_split(combination, alpha_deg):
    alpha, u, mu = np.deg2rad(alpha_deg), 14.0, 0.5
    perf, hist = simulate(combination, 0.0, mu, alpha, _steady(u), DT_IN, 50.0,
                          standing=True, record_every=50)
    last = hist[0, -1]
    forces, loads, fz_c, fz_t = _force_method(combination, u, alpha)
    np.testing.assert_allclose(last[CAR], fz_c, rtol=1e-6)
    np.testing.assert_allclose(last[TRAILER], fz_t, rtol=1e-6)
    util = np.abs(forces[:4]) / (mu * loads)
    # the record's largest share is the steady one plus the roll's overshoot where the ramp
    # ends (m_s h phi'', under 1 % with this ramp)
    assert util.max() * (1.0 - 1e-9) <= perf[0, PERF["max_tyre_utilisation"]] <= \
        util.max() * 1.01
    for col in ("y", "psi", "hitch_angle", "y_trailer", "steer", "speed"):
        assert last[COL[col]] == 0.0
    g = road_performance(perf)
    np.testing.assert_allclose(g["drift"], LATERAL_LIMIT * (1.0 - perf[:, 4]), rtol=1e-12)


def test_held_combination_slides_at_the_wind_the_force_method_gives(combination):
    # wet, alpha_w 0, steady wind: held 2 % below the sliding wind, sliding 2 % above it
    mu = 0.5

    def utilisation(u):
        forces, loads, _, _ = _force_method(combination, u, 0.0)
        return (np.abs(forces[:4]) / (mu * loads)).max()

    def run(u):
        perf, _ = simulate(combination, 0.0, mu, 0.0, _steady(u), DT_IN, 50.0, standing=True)
        return road_performance(perf)
    u_slide = brentq(lambda u: utilisation(u) - 1.0, 5.0, 80.0)
    below, above = run(0.98 * u_slide), run(1.02 * u_slide)
    assert below["drift"][0] > 0.0 and below["overturning"][0] > 0.0   # held, upright
    assert above["drift"][0] <= 0.0 < above["overturning"][0]          # slides, upright


def test_held_combination_is_not_steered_and_has_speed_zero(combination):
    with pytest.raises(ValueError, match="driver"):
        simulate(combination, 0.0, 0.9, 0.0, _steady(10.0, 10.0, 5.0), DT_IN, 10.0,
                 standing=True, driver=PIDDriver())
    with pytest.raises(ValueError, match="speed 0"):
        simulate(combination, 5.0, 0.9, 0.0, _steady(10.0, 10.0, 5.0), DT_IN, 10.0,
                 standing=True)
    # the rule's step for the held combination: its roll modes only, the cap
    assert car_trailer.integration_step(combination, 0.0, 0.9, 0.0,
                                        PIDDriver(enabled=False), standing=True) == \
        car_trailer.DEFAULT_STEP
