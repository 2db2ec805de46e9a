# A truth scripts/learn.sh was not tuned for (docs/learning.md): Crespo-Hernández added
# turbulence with the cosine-cube yaw loss (p 3) and a vane reading 5° high. The keys not
# given are config/plant.yaml's defaults.
layout: layouts/hornsrev1.yaml
truth:
  turbulence: crespo_hernandez
  yaw_loss_exponent: 3.0
  expansion_scale: 1.0
  power_scale: {}
noise: {speed_bias: 0.0, speed_std: 0.1, direction_bias: 5.0, direction_std: 1.0, ti_std: 0.0}
