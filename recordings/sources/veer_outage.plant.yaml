# The plant behind recordings/hornsrev1_veer_outage.mcap (see recordings/make.sh): Horns Rev 1,
# a 10° veer over 10 minutes across the aligned 270° rows, and WT02 out from minute 3 to 7.
layout: ../../config/layouts/hornsrev1.yaml
wind: {kind: generator, direction: 262.0, veer: 60.0, direction_std: 1.5, speed: 8.0, speed_std: 0.3}
outages:
  - {turbine: WT02, start: 180.0, end: 420.0}
duration: 600.0
speed: 60.0
