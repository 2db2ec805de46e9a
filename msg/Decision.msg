std_msgs/Header header
uint64 sequence
WindCondition wind            # the (filtered) condition that was decided on
string objective              # "surrogate" or "wake_model"
string optimiser              # e.g. "ga"
string[] turbine_ids
bool[] available
float64[] yaw_offset          # deg, as published
float64[] predicted_power     # W per turbine by the objective model at yaw_offset
float64 predicted_farm_power  # W
float64 baseline_farm_power   # W, same model, all offsets zero
uint32 evaluations            # farm-power evaluations spent
float64 compute_seconds
string fallback               # empty when the optimiser's result was used; otherwise the reason it was not
string recording              # empty while the node records; otherwise why it does not (a full disk) and what it lost
