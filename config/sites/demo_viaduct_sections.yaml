# Demo site with sections: the demo viaduct (demo_viaduct.yaml, same anemometers, classes and
# rules) described as three sections instead of one point -- a low western approach, the high
# main span, and an eastern span on a bend with a wind fence over half its length.  Read by
# cw_ros.warning.site.load_site (sections: cw_ros.warning.sections).  The geometry is
# illustrative (a demonstration site), not a surveyed structure.

# Name of the site in every message (WindStatistics.site_id, WindWarning.site_id).
site_id: demo_viaduct_sections

# Free text for operators and logs.
description: >-
  Demonstration motorway viaduct, 850 m long, in three sections: western approach 12 m above
  the valley, main span 40 m, eastern span 25 m on a bend with a wind fence over half of it.

# Direction of travel of the first carriageway, degrees clockwise from true north.  alpha_w is
# computed against it (0 = wind perpendicular to travel, dissertation fig. 3.1).
bearing_deg: 62.0

# true: traffic in both directions.  The opposite carriageway sees the wind at -alpha_w and the
# engine takes the worse of the two, so one direction's tailwind never hides the other's
# headwind-crosswind.
two_way: true

# Length of the exposed crossing, m.  A vehicle at its reference speed spends
# exposed_length / v there; the probability of a failure during one crossing is
# 1 - exp(-N+ P_G exposed_length / v) (eq. 5.20).  Here: the viaduct's length.
exposed_length: 850.0

# How long an anemometer may be silent before its statistics count as stale, s (per-sensor
# override below).  10 s: ten missed samples of a 1 Hz sensor; long enough for network jitter,
# short enough that a dead sensor is noticed well within one gust period of a storm front.
stale_after: 10.0

# Anemometers.  id: header.frame_id of its WindSample messages; topic: where they arrive;
# height: m above the surface the vehicles run on (here the deck: measuring above the valley
# floor and converting down to the surfaces' 10-m reference would understate the wind at deck
# level); roughness_length: m, of the upwind terrain, for the log law (eq. 2.4, table 2.1);
# stale_after (optional): s, as above.
anemometers:
  - id: pier4_mast
    topic: /demo_viaduct/wind/pier4_mast
    height: 10.0             # ultrasonic anemometer, 10 Hz, on a mast at mid-span
    roughness_length: 0.05   # farmland with hedges upwind: top of "short grass" / "low crops", table 2.1
    position: 550.0          # m from the western end: pier 4, on main_span
  - id: abutment_west
    topic: /demo_viaduct/wind/abutment_west
    height: 6.0              # cup anemometer, 1 Hz, on a lamp post at the western end
    roughness_length: 0.05   # same fetch as pier4_mast
    stale_after: 15.0        # slower sensor on a radio link: allow 15 missed samples
    position: 0.0            # the western end, in west_approach

# Sections, west to east, consecutive from position 0; their lengths add up to exposed_length.
# length: m; bearing_deg: direction of travel on it (default: the site's); height: m of the
# running surface above the terrain (the anemometers' means are carried to each section's
# height with the log law, eq. 2.4); roughness_length (optional): m, of the section's own
# terrain; shelter_factor over shelter_fraction of the length (a wind fence over part of it);
# anemometers: one (nearest) or two (weighted by distance between their positions).
sections:
  - id: west_approach
    length: 250.0
    height: 12.0
    anemometers: [abutment_west]
  - id: main_span
    length: 350.0
    height: 40.0
    anemometers: [abutment_west, pier4_mast]
  - id: east_bend
    length: 250.0
    bearing_deg: 80.0          # the road turns 18 degrees to the right towards the east
    height: 25.0
    shelter_factor: 0.7        # illustrative porous fence; u_behind = 0.7 u (section 7.4)
    shelter_fraction: 0.5      # over the eastern span's first half
    anemometers: [pier4_mast]

# worst_section: each class's level from its worst section (P_G per gust, as the worst
# anemometer decides on a site without sections); journey: from the probability of a failure
# during one crossing, 1 - exp(-sum lambda_i L_i / v) (eq. 5.20), on the same thresholds.
section_decision: worst_section

# A section whose anemometers are stale is covered by every valid anemometer within this
# distance, m, at cover_factor times the highest carried-over mean and flagged DEGRADED; with
# none within it, the class is fail-safe.  1000 m: the whole viaduct (estimate, see
# cw_ros.warning.sections).
max_cover_distance: 1000.0

# Estimate (see cw_ros.warning.sections): a covering sensor's mean may be 20 % below the
# covered one's.
cover_factor: 1.2

# Vehicle classes that cross, with the speed they are assessed at (km/h: the signed or legal
# limit each class drives at here) and optionally their surface file (relative to this file;
# default ../surfaces/<class>.npz).  A class whose surface is missing is fail-safe.
classes:
  car:               {reference_speed_kmh: 100.0, surface: ../surfaces/car.npz}               # posted limit on the viaduct
  van:               {reference_speed_kmh: 100.0, surface: ../surfaces/van.npz}               # vans drive at the posted limit
  bus:               {reference_speed_kmh: 100.0, surface: ../surfaces/bus.npz}               # EU coach limit 100 km/h
  truck:             {reference_speed_kmh: 80.0, surface: ../surfaces/truck.npz}              # EU HGV limit 80 km/h (most states)
  car_trailer:       {reference_speed_kmh: 80.0, surface: ../surfaces/car_trailer.npz}        # trailer limit 80 km/h (DE, NL, ...)
  car_light_trailer: {reference_speed_kmh: 80.0, surface: ../surfaces/car_light_trailer.npz}  # same limit for light trailers

# Road conditions the operator (or a road weather station, via the road_condition topic) can
# set; each must name a condition of the surfaces (dry, wet) to be assessed by the risk policy,
# otherwise that class is fail-safe.  "icy" selects the icy values of the us_three_level policy.
road_conditions: [dry, wet, icy]

# Condition at start-up.
road_condition: dry

# Wind speed reduction by a wind fence or screen, u_behind = shelter_factor * u (0, 1].
# 1.0: no fence on this viaduct.
shelter_factor: 1.0

# A level falls only after the raw level has stayed below it for this long, s.  1800 s: three
# complete 10-min averaging windows, so a single quiet window inside a storm does not lift a
# restriction (Japanese practice is reported as about 30 min; unverified, see the references
# notes).  Levels always rise at once.
hold_time: 1800.0

# After a fail-safe (sensor outage, start-up), the raise it caused is lifted only when every
# valid anemometer has delivered full (not DEGRADED) statistics without interruption for this
# long, s.  600 s: one complete 10-min averaging window of good data.  A level the wind had
# raised before the outage still needs the whole hold_time of low wind to fall.
fail_safe_recovery: 600.0

# Level a class is held or raised to when it cannot be assessed (all anemometers stale or
# invalid, no surface, unknown road condition): advisory, restricted or closed.  restricted:
# every class must slow down, without closing the route for a sensor fault; the operator
# decides on closure.  A level already higher is kept.
fail_safe_level: restricted

# Decision policy: risk (section 7.4.2, the default) or one of the published schemes
# baker, us_three_level, wyoming, great_belt, jr_east (section 7.4.1).
policy: risk

# Decide on the upper confidence bound of P_G (true, the safe side) or on the estimate.
use_upper_bound: true

# Zero up-crossing rate N+(0) of u', 1/s, used for the failure rate lambda = N+ P_G (eq. 5.18)
# when it cannot be measured (averaged reports).  Estimate: 0.25 /s is a mean gust duration of
# 2 s (eq. 2.79), of the order of the 3-s gust averaging time.  It affects the reported rate
# and crossing probability only, not the levels (those are set on P_G per gust).
fallback_gust_rate: 0.25

# Thresholds on P_G per gust (the "conditional failure probability" of section 7.4.2).
thresholds:
  advisory: 5.0e-3     # conservative safety level, section 7.4.2 and fig. 7.19: warning signs
  restricted: 2.0e-2   # safety level, section 7.4.2: speed limit that keeps P_G at this level
  min_speed_kmh: 30.0  # CLOSED when even this speed would not keep P_G at the safety level;
                       # engineering judgement: slower traffic on a motorway is a hazard itself
