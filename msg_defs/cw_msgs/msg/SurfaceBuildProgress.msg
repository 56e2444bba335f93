# Progress of a surface build (surface_generator), published after every finished grid point
# (one local worker) or column of points (several workers, a Dask cluster).

std_msgs/Header header
string vehicle_class
string model                 # dynamic, quasi-static
string preset                # ci, default
string state                 # running, finished, failed
uint32 points_done           # grid points finished (including those resumed from progress files)
uint32 points_total
uint32 classes_done          # classes of this run whose surface is written
uint32 classes_total
float64 u0                   # m/s, the grid point just finished (NaN when none yet)
float64 v0                   # m/s
float64 wind_angle           # rad
string condition
float64 elapsed              # s of wall time since this class started
float64 eta                  # s of wall time to finish this class at the rate so far; NaN unknown
string message               # on failure: the reason
