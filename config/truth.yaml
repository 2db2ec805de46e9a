# A plant that is not the controller's model (`wakesteer simulate --plant-config config/truth.yaml`):
# its wakes recover faster (Crespo-Hernandez added turbulence), yawing costs less power than
# cos^3 says (p = 1.88, FLORIS's default) and its wind vane reads 3 deg high. The keys not given
# are config/plant.yaml's defaults (its Horns Rev 1 layout, wind and outage).
layout: layouts/hornsrev1.yaml
truth:
  turbulence: crespo_hernandez
  yaw_loss_exponent: 1.88
  expansion_scale: 1.0
  power_scale: {}
noise:
  speed_bias: 0.0
  speed_std: 0.1
  direction_bias: 3.0
  direction_std: 1.0
  ti_std: 0.0
