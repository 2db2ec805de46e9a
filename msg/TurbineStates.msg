std_msgs/Header header
TurbineState[] turbines
