# wakesteer_plant: a simulated wind farm (`wakesteer plant --config config/plant.yaml`).
# Every key is shown with its default; the demo (`wakesteer demo`) uses this file.

layout: layouts/hornsrev1.yaml    # relative to this file; it names the turbine file

# The true wind. kind: generator (a slow veer with Ornstein-Uhlenbeck fluctuations), or
# kind: csv with `path:` to a file with the columns t (s), speed (m/s), direction (deg), ti,
# interpolated linearly and held beyond its ends.
wind:
  kind: generator
  direction: 262.0        # deg at t = 0 (where the wind comes from)
  veer: 16.0              # deg per hour
  direction_std: 2.0      # deg, fluctuation
  speed: 8.0              # m/s at t = 0
  speed_change: 0.0       # m/s per hour
  speed_std: 0.4          # m/s
  ti: 0.06
  ti_change: 0.0          # per hour
  ti_std: 0.005
  time_constant: 60.0     # s, correlation time of the fluctuations

# The plant's own wake model, independent of the controller's (set a reality gap here).
variant: niayifar         # niayifar | bastankhah
rotor_average: gq4x4      # gq4x4 | centre

# How the farm departs from that model (docs/wake-model.md §11); these defaults are the model.
truth:
  turbulence: none        # added turbulence: none | crespo_hernandez (PyWake's, with niayifar)
  yaw_loss_exponent: 3.0  # p: power read at ws_eff·cos(yaw)^(p/3); FLORIS's default 1.88
  expansion_scale: 1.0    # multiplies the wake expansion rate k
  power_scale: {}         # turbine id -> factor on its power, e.g. {WT15: 0.95}

step: 0.2                 # sim s per step of the yaw drives and /clock
publish_period: 1.0       # sim s between wind and turbine-state messages (a whole number of steps)
yaw_rate: 0.3             # deg/s
deadband: 4.0             # deg: a drive starts when its heading is this far from the target

# Turbines out of service from `start` to `end` (sim s).
outages:
  - {turbine: WT02, start: 1200.0, end: 2100.0}

# Measurement error of the published wind (the turbine states carry the true yaw and power).
noise:
  speed_bias: 0.0         # m/s
  speed_std: 0.1          # m/s
  direction_bias: 0.0     # deg
  direction_std: 1.0      # deg
  ti_std: 0.0

topics:
  wind_condition: /wind_farm/wind_condition
  turbine_states: /wind_farm/turbine_states
  yaw_setpoints: /wind_farm/yaw_setpoints
  decision: /wakesteer/decision     # unused by the plant
  clock: /clock
  depth: 10

seed: 1                   # the wind generator and the measurement noise
duration: 3600.0          # sim s
speed: 60.0               # sim s per wall s
wait_for_controller: 30.0 # wall s to hold sim time at 0 until a controller's setpoints arrive (0: don't)
# Lockstep with a sim-time controller: at every multiple of control_period (sim s, the
# controller's, a whole number of publish periods) hold sim time until the setpoints of that
# instant arrive, or count an overrun after timeout wall s. null: free-running at `speed`.
lockstep: {control_period: 10.0, timeout: 10.0}

# DDS Security of the plant node, as controller.yaml's (its own enclave: /wakesteer/plant).
security: null
