# Demo rail site: a double-track line on a high embankment across open marshland, one
# anemometer, the train class on straight track.  Read by cw_ros.warning.site.load_site; every
# key is validated and an unknown key is an error.  SI units unless the key name says otherwise.

# Name of the site in every message.
site_id: demo_rail_embankment

# Free text for operators and logs.
description: >-
  Demonstration double-track main line on a 6 m embankment, 2.4 km exposed across marshland,
  straight track.

# Direction of travel on the first track, degrees clockwise from true north.
bearing_deg: 135.0

# Double track: trains in both directions, the worse wind angle of the two decides.
two_way: true

# Exposed length, m: the embankment section between the two cuttings.
exposed_length: 2400.0

# Silence before a sensor counts as stale, s (a 1 Hz sensor: ten missed samples).
stale_after: 10.0

# height: m above the rail head level (the surface the vehicles run on); roughness_length:
# m, upwind terrain (marsh and reeds: "long grass and heather", table 2.1).
anemometers:
  - id: embankment_km12
    topic: /demo_rail_embankment/wind/km12
    height: 5.0               # ultrasonic anemometer, 4 Hz, on a catenary mast
    roughness_length: 0.05    # long grass and reeds, table 2.1

# Line speed, km/h; the shipped train surface (by simulation, docs/engineer.md) covers
# 0-300 km/h; its quasi-static predecessor is ../surfaces/quasi_static/train.npz.
classes:
  train: {reference_speed_kmh: 120.0, surface: ../surfaces/train.npz}

# Track cases of the train surface: straight, curve_inner, curve_outer (R = 2000 m, 100 mm
# cant, wind from the inner or the outer side); this section is straight.
road_conditions: [straight]
road_condition: straight

# No wind fence on this section.
shelter_factor: 1.0

# 1800 s: three complete 10-min windows below the threshold before a restriction is lifted
# (about 30 min in Japanese practice; unverified).
hold_time: 1800.0

# After a fail-safe (sensor outage, start-up), the raise it caused is lifted only when every
# valid anemometer has delivered full (not DEGRADED) statistics without interruption for this
# long, s.  600 s: one complete 10-min averaging window of good data.  A level the wind had
# raised before the outage still needs the whole hold_time of low wind to fall.
fail_safe_recovery: 600.0

# Rail: a train cannot be given "advice"; when the wind is unknown, it runs at restricted
# speed (the operator's rule book decides on suspension).
fail_safe_level: restricted

# risk (section 7.4.2) by default; jr_east applies JR East's 20 / 25 m/s gust rule instead.
policy: risk

# Decide on the upper confidence bound of P_G (the safe side).
use_upper_bound: true

# N+(0) when it cannot be measured, 1/s (estimate: mean gust duration 2 s, eq. 2.79).
fallback_gust_rate: 0.25

# P_G per gust: advisory at the conservative safety level, restriction at the safety level
# (section 7.4.2); CLOSED (service suspended) when not even 25 km/h keeps P_G at the safety
# level (25 km/h: JR East's restricted speed in strong wind, press release 2006-11-07).
thresholds:
  advisory: 5.0e-3
  restricted: 2.0e-2
  min_speed_kmh: 25.0
