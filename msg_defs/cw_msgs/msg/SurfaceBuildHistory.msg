# The time histories of one simulated sample of a build-log grid point: the design point or one
# of the first failing samples (cw_ros.surfaces.build_log).

std_msgs/Header header
string vehicle_class
float64 u0                   # m/s
float64 v0                   # m/s
float64 wind_angle           # rad
string condition
string kind                  # design_point, failing_sample
float64[] x                  # the sample's physical random inputs (SurfaceBuildPoint.variable_names)
float64 g                    # its limit-state value
string[] channels            # e.g. t (s), u (m/s), side_force (N), y (m), psi (rad), steer (rad), fz_* (N)
uint32 n_steps
float64[] values             # row-major (len(channels) x n_steps), SI units
