# One grid point of a surface build, as the build log (MCAP) records it: the method, the samples
# and their limit-state values, the estimate with its bounds (cw_ros.surfaces.build_log).

std_msgs/Header header       # stamp: the point's index in the build (s), for ordered playback
string vehicle_class
float64 u0                   # m/s, mean wind at the class's reference height
float64 v0                   # m/s
float64 wind_angle           # rad
string condition
string method                # line_sampling, subset_simulation, monotone bound
string direction_source      # amplitude axis, upper neighbour, FORM, presample
float64 pf                   # the estimate of P_G
float64 cov                  # its coefficient of variation (NaN: not defined)
float64 upper                # one-sided upper bound at the confidence level
float64 confidence
uint64 n_calls               # limit-state evaluations at this point
uint32 lines
uint32 multiple_crossings
string[] variable_names      # physical random inputs (A in m/s, T in s, u_<C> standard normal)
float64[] direction          # line-sampling direction in standard normal space
uint32 n_samples             # rows recorded (the first evaluations of the point, capped)
float64[] samples            # physical points, row-major (n_samples x len(variable_names))
float64[] g                  # limit-state values of those rows (<= 0: failure)
float64[] design_point       # physical; the recorded failing row nearest the origin in u-space
float64 design_beta          # its distance from the origin in standard normal space (NaN: none)
