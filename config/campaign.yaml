# The controller of a learning campaign: seeded random offsets within the ±25° bounds, each
# held for 10 minutes so that the drives settle (scripts/learn.sh; `simulate
# --exploration-seed` varies the draw). The keys not given are config/controller.yaml's.
layout: layouts/hornsrev1.yaml
control:
  exploration: {kind: random, seed: 1, dwell_seconds: 600, amplitude: 25}
