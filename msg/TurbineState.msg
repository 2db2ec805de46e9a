string turbine_id             # an id of the farm layout in the configuration
bool available                # false: stopped, faulted or curtailed; the controller treats it as absent from the farm
float64 yaw_offset            # deg, measured misalignment of the rotor axis to the wind; sign as in WAKE_MODEL.md
float64 power                 # W, measured electrical power
float64 wind_speed            # m/s, nacelle anemometer; NaN when not measured
