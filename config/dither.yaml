# The controller of a learning campaign's second phase: it steers with the objective it is
# given (`simulate --objective FILE`; scripts/learn.sh gives it the surrogate fine-tuned on the
# first phase) and moves every turbine's offset by a seeded random draw within ±8°, held with
# the steering for 10 minutes so that the drives settle: data around the configurations that
# model steers to. The keys not given are config/controller.yaml's.
layout: layouts/hornsrev1.yaml
control:
  exploration: {kind: dither, seed: 1, dwell_seconds: 600, amplitude: 8}
