# A truth scripts/learn.sh was not tuned for (docs/learning.md): wakes that widen faster
# (k × 1.4), a milder yaw loss (p 2.2), a vane reading 2° low, two degraded turbines, and no
# added turbulence. The keys not given are config/plant.yaml's defaults.
layout: layouts/hornsrev1.yaml
truth:
  turbulence: none
  yaw_loss_exponent: 2.2
  expansion_scale: 1.4
  power_scale: {WT15: 0.9, WT42: 0.95}
noise: {speed_bias: 0.0, speed_std: 0.1, direction_bias: -2.0, direction_std: 1.0, ti_std: 0.0}
