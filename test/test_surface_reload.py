"""Live reload of regenerated surfaces (cw_ros.warning.surface_reload, wind_warning).

The reference for "the swapped engine decides as the new surface says" is an engine started
from scratch with the new surface (the start-up path), not the reloader's own output; the
surfaces are the closed-form ones of ``test_engine``.
"""

import math

import numpy as np
import pytest

from cw_ros.messages import NONE
from cw_ros.surfaces import Surface, save_surface
from cw_ros.warning.chain import build_monitor
from cw_ros.warning.engine import DecisionEngine
from cw_ros.warning.site import site_from_dict
from cw_ros.warning.surface_reload import SurfaceReloader, file_sha256

from test_engine import A_AXIS, U_AXIS, V_AXIS, make_surface, site_dict, snap

SAFE, UNSAFE = 60.0, 16.0   # critical offsets c of the closed form: 20 m/s is safe / not


def _site(tmp_path, classes=("car", "van")):
    d = site_dict()
    d["classes"] = {n: {"reference_speed_kmh": 72.0, "surface": str(tmp_path / f"{n}.npz")}
                    for n in classes}
    for n in classes:
        save_surface(make_surface(n, SAFE), tmp_path / f"{n}.npz")
    return site_from_dict(d, tmp_path / "site.yaml")


def _running(tmp_path):
    site, monitor = build_monitor(_site(tmp_path))
    for t in (100.0, 101.0):
        monitor.on_snapshot("a10", snap(20.0, t), t)
        monitor.on_snapshot("a6", snap(18.0, t), t)
    return site, monitor, SurfaceReloader(site, monitor)


def _levels(decision):
    return {v.vehicle_class: v.level for v in decision.vehicles}


def test_a_regenerated_surface_is_swapped_in_and_decides_as_a_fresh_start_would(tmp_path):
    site, monitor, reloader = _running(tmp_path)
    assert _levels(monitor.decision)["car"] == NONE
    new = tmp_path / "new_car.npz"
    save_surface(make_surface("car", UNSAFE), new)
    old_sha = file_sha256(tmp_path / "car.npz")
    r = reloader.apply("car", new, file_sha256(new))
    assert r.accepted and r.changed and not r.refused
    assert old_sha[:12] in r.message and file_sha256(new)[:12] in r.message
    assert "closed-form test -> closed-form test" in r.message
    fresh = DecisionEngine(site, {"car": make_surface("car", UNSAFE),
                                  "van": make_surface("van", SAFE)})
    reference = fresh.update(101.0, dict(monitor.snapshots))
    assert _levels(r.decision) == _levels(reference)
    assert _levels(r.decision)["car"] > NONE
    got = {v.vehicle_class: v.failure_probability_upper for v in r.decision.vehicles}
    want = {v.vehicle_class: v.failure_probability_upper for v in reference.vehicles}
    assert got == want
    # announced again (a latched topic repeats itself): ignored, not refused
    again = reloader.apply("car", new, file_sha256(new))
    assert not again.accepted and not again.refused and reloader.refused == 0


@pytest.mark.parametrize("problem", ["corrupt", "wrong_class", "unknown_class", "sha",
                                     "missing", "lost_condition", "out_of_range"])
def test_a_bad_surface_is_refused_and_the_old_one_kept(tmp_path, problem):
    site, monitor, reloader = _running(tmp_path)
    old = monitor.engine.surfaces["car"]
    before = _levels(monitor.decision)
    path, name, sha = tmp_path / "bad.npz", "car", ""
    expect = {"corrupt": "corrupt", "wrong_class": "class 'van'", "unknown_class": "truck",
              "sha": "not the announced", "missing": "cannot read",
              "lost_condition": "lacks road condition(s) wet",
              "out_of_range": "bad.npz: invalid surface"}[problem]
    if problem == "corrupt":
        save_surface(make_surface("car", UNSAFE), path)
        data = bytearray(path.read_bytes())
        data[len(data) // 2: len(data) // 2 + 64] = b"\x00" * 64
        path.write_bytes(bytes(data))
    elif problem == "wrong_class":
        save_surface(make_surface("van", UNSAFE), path)
    elif problem == "unknown_class":
        save_surface(make_surface("truck", UNSAFE), path)
        name = "truck"
    elif problem == "sha":
        save_surface(make_surface("car", UNSAFE), path)
        sha = "0" * 64
    elif problem == "lost_condition":
        s = make_surface("car", UNSAFE)
        save_surface(Surface("car", U_AXIS, V_AXIS, A_AXIS, ("dry",), s.probability_table[..., :1],
                             s.probability_upper_table[..., :1], s.metadata), path)
    elif problem == "out_of_range":
        save_surface(make_surface("car", UNSAFE), path)
        import zipfile
        with zipfile.ZipFile(path) as z:
            arrays = {n[:-4]: np.load(z.open(n)) for n in z.namelist()}
        arrays["probability"][3, 0, 0, 0] = 1.5     # not a probability
        np.savez(path, **arrays)
    r = reloader.apply(name, path, sha)
    assert r.refused and not r.accepted, r
    assert expect in r.message and "old one kept" in r.message
    assert monitor.engine.surfaces["car"] is old
    assert reloader.refused == 1 and reloader.last_refusal == r.message
    monitor.on_snapshot("a10", snap(20.0, 102.0), 102.0)
    assert _levels(monitor.decision) == before


def test_a_reload_before_any_data_waits_for_the_first_evaluation(tmp_path):
    site, monitor = build_monitor(_site(tmp_path))
    reloader = SurfaceReloader(site, monitor)
    new = tmp_path / "new_car.npz"
    save_surface(make_surface("car", UNSAFE), new)
    r = reloader.apply("car", new)
    assert r.accepted and r.decision is None and not r.changed
    d, _ = monitor.on_snapshot("a10", snap(20.0, 5.0), 5.0)
    assert _levels(d)["car"] > NONE
    assert math.isfinite(monitor.deadline) or monitor.deadline == math.inf
