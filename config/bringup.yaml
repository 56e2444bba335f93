# Parameters of `bringup` (both nodes in one process) and of launch/cw_ros.launch.py.
# Paths are tried as given, then under share/cw_ros of the installed package.
wind_stats:
  ros__parameters:
    site_file: config/sites/demo_viaduct.yaml   # the site: anemometers, bearing, classes
    publish_period: 1.0        # s of sample time between WindStatistics messages
    window: 600.0              # s; the 10-min mean of wind engineering (dissertation 2.1)
    weibull_window: 86400.0    # s; a day of speeds for the Weibull fit (eq. 2.18-2.19)
    gust_window: 3.0           # s; WMO peak gust: highest 3-s moving mean
    stale_after: 0.0           # s without samples before STALE; 0: the site file's value
    future_tolerance: 1.0      # s of clock skew accepted on sample stamps
    statistics_topic: wind_statistics
    diagnostics_period: 1.0    # s of node-clock time
    autostart: true            # lifecycle: configure, activate at start; false: wait unconfigured
    exit_on_error: false       # true: a bad site file or parameter exits with status 2 (scripts)
wind_warning:
  ros__parameters:
    site_file: config/sites/demo_viaduct.yaml
    policy: ""                 # empty: the site file's policy (risk, baker, wyoming, ...)
    surfaces_dir: ""           # empty: the site file's surfaces (config/surfaces/<class>.npz)
    statistics_topic: wind_statistics
    warning_topic: wind_warning
    road_condition_topic: road_condition
    heartbeat_period: 1.0      # s; the current warning is republished this often
    audit_log_dir: ""          # folder for the rotating MCAP audit log; empty: none
    audit_log_max_bytes: 67108864   # 64 MiB per audit file before it rotates
    autostart: true            # lifecycle: configure, activate at start; false: wait unconfigured
    exit_on_error: false       # true: a bad site, surface or audit folder exits with status 2
