# Free-stream hub-height wind for the whole farm (met mast or SCADA consensus).
std_msgs/Header header
float64 speed                 # m/s, finite and > 0
float64 direction             # deg, meteorological: where the wind comes FROM, clockwise from north, [0, 360)
float64 turbulence_intensity  # fraction (0.06 = 6 %), finite and in (0, 1)
