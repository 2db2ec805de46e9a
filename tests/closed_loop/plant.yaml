# The plant of tests/closed_loop.rs: Horns Rev 1 in aligned wind from 270°, no outage.
layout: ../../config/layouts/hornsrev1.yaml
wind: {kind: generator, direction: 270.0, veer: 0.0, direction_std: 0.5, speed: 8.0, speed_std: 0.2}
outages: []
