std_msgs/Header header
float64 wind_direction        # deg, the wind direction these offsets were chosen for
string[] turbine_ids
float64[] yaw_offset          # deg, commanded misalignment per turbine, same sign convention
float64[] nacelle_heading     # deg, compass heading the rotor should face: (wind_direction - yaw_offset) mod 360
