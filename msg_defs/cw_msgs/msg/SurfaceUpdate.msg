# A surface file was written (atomically) and may be reloaded (surface_generator -> wind_warning).
# Published reliable, TRANSIENT_LOCAL (depth 10: the last few classes) so a late subscriber
# gets the recent ones.

std_msgs/Header header
string vehicle_class
string path                  # absolute path of the .npz written
string sha256                # of the file's bytes, hex
string model                 # the surface's metadata model (dynamic, quasi-static, ...)
string model_version
string preset
int64 seed
