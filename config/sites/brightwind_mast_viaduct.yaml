# A site for replaying a second real record: the viaduct of haute_borne_viaduct.yaml (deck 70 m
# above the terrain, bearing, length, classes, thresholds, hold times: every setting unchanged,
# none chosen from this record), moved to brightwind's demo met mast, its one anemometer 10 m
# above the deck where the mast's 80-m north-boom cup anemometer measured the 10-min means of
# data/brightwind_mast/storm_*.csv.  The viaduct is hypothetical; the wind is real (the mast's
# location is withheld by its publisher; data/brightwind_mast/README.md).  Read by
# cw_ros.warning.site.load_site; every key is validated and an unknown key is an error.  SI
# units unless the key name says otherwise.

site_id: brightwind_mast_viaduct

description: >-
  Hypothetical motorway viaduct, 850 m long, deck 70 m above the terrain, two-way traffic,
  no wind fence (haute_borne_viaduct's); its anemometer where brightwind's demo mast has its
  80-m north-boom anemometer.

# Direction of travel, degrees clockwise from true north (alpha_w = 0: wind perpendicular to
# travel, dissertation fig. 3.1).  160 degrees (NNW-SSE): haute_borne_viaduct's, chosen there
# from La Haute Borne's storms (230-270 degrees), kept here unchanged.
bearing_deg: 160.0

two_way: true

# Length of the exposed crossing, m (eq. 5.20), as the demo viaduct.
exposed_length: 850.0

# How long an anemometer may be silent before its statistics count as stale, s.
stale_after: 10.0

# Anemometers.  height: m above the deck the vehicles run on: 10 m, so the 80-m wind is the
# surfaces' reference wind unconverted (the deck at 70 m is in the same flow); roughness
# length: farmland (table 2.1), haute_borne_viaduct's (an estimate: the mast's terrain is not
# published).  Topic as `crosswind bags import-csv ... --id-column sensor --topic
# /brightwind_mast_viaduct/wind/{id}` writes it (data/brightwind_mast/README.md).  One
# anemometer: the mast's south boom at 80 m reads 0.0 from 2017 on and is left out.
anemometers:
  - id: mast80N
    topic: /brightwind_mast_viaduct/wind/mast80N
    height: 10.0
    roughness_length: 0.05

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
