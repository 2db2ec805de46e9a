# wakesteer controller node configuration. Every key is optional; the values below are the
# defaults. Paths are relative to this file.

# The farm: a layout file (YAML or CSV); its `turbine:` key names the turbine type.
layout: layouts/hornsrev1.yaml

# Topic names (docs/ros.md). QoS: inputs and decisions reliable, volatile, keep last
# `depth`; setpoints reliable, transient local, keep last 1.
topics:
  wind_condition: /wind_farm/wind_condition
  turbine_states: /wind_farm/turbine_states
  yaw_setpoints: /wind_farm/yaw_setpoints
  decision: /wakesteer/decision
  clock: /clock
  depth: 10

# Take time from /clock (a simulated plant) instead of the system clock.
use_sim_time: false
# Wall s without any message heard before the node leaves DDS and joins again with a new
# participant: peers cut off from each other for longer than the participant lease (50 s)
# forget each other and do not rediscover on their own (0: never).
rejoin_after: 30.0

control_period: 10.0      # s between decisions
setpoint_period: 1.0      # s between setpoint publications

# The model the optimiser maximises: wake_model (the PyWake-exact simulator) or surrogate.
objective:
  kind: wake_model
  model: null             # surrogate directory, relative to this file (null: models/wakesteer-residual)
  variant: niayifar       # niayifar | bastankhah (the wake model's; replay scores with it too)
  rotor_average: gq4x4    # gq4x4 | centre
  turbulence: none        # none | crespo_hernandez (added turbulence, with niayifar)
  # The wake model tuned to this farm, as `wakesteer calibrate` fits it from operation
  # (docs/learning.md): a factor on the expansion rate k, the yaw loss exponent p, and the
  # bias of the measured direction (deg, measured - true), taken out before the model is
  # read. A surrogate takes only direction_bias.
  tuning: {expansion_scale: 1.0, yaw_loss_exponent: 3.0, direction_bias: 0.0}
  # Farms of hundreds of turbines: skip the wake pairs whose deficit bounds at a turbine
  # add up (root-sum-square) to at most this fraction of the free stream, e.g. 3.0e-3
  # (docs/wake-model.md §9). null: exact. Wake model only.
  deficit_cutoff: null
  # Maximise the expected power over the wind direction's uncertainty, wd ~ N(filtered, σ²),
  # offsets held relative to the filtered direction (null: for the filtered direction
  # exactly, the deterministic objective).
  uncertainty:
    wd_std: estimate      # deg, or estimate: the circular std of the measured direction
                          # over the last spread_seconds
    spread_seconds: 300.0 # s: longer than the filter window, since a decision stands
                          # while the wind wanders beyond the filter's minute
    sensor_std: 0.0       # deg: a direction error common to the window (vane, nacelle
                          # bias), added in quadrature; the vane's noise is in the spread
    spacing: 1.75         # deg between the directions averaged over; each candidate costs
                          # one evaluation of the budget per direction

control:
  # Safety: offsets never leave [yaw_min, yaw_max] (deg); 0 must lie inside.
  yaw_min: -25.0
  yaw_max: 25.0
  max_step: 10.0          # deg: largest change of one turbine's offset per decision
  hysteresis: 0.0         # deg of wind direction: a sign flip waits until the wind has moved
                          # half this past the direction where the flip was first proposed
                          # (0: at once; holding the old sign lost energy, docs/benchmarks.md)
  # Offsets ramp with wind speed (m/s): none at or below start, full from full to fade,
  # none from stop on (above rated there is nothing to gain).
  ramp: {start: 3.0, full: 5.0, fade: 10.0, stop: 13.0}
  filter_seconds: 60.0    # wind filter window: circular mean of direction, means of speed, TI
  # Re-optimise when the filtered wind moved this much since the last optimisation (or the
  # available turbines changed); otherwise hold.
  reoptimise_direction: 2.0   # deg
  reoptimise_speed: 0.5       # m/s
  reoptimise_ti: 0.01
  min_dwell: 30.0             # s after an optimisation before the wind may trigger another
  # Charge the objective for yaw travel: a degree of offset change costs energy_per_degree
  # (Wh), spread over the horizon (s) a decision is expected to stand; null: travel is free.
  travel_penalty: null
  # Older data than this falls back to zero offsets, with the reason in Decision.fallback.
  wind_timeout: 30.0      # s
  turbine_timeout: 30.0   # s
  # The optimiser: anytime (default), serial-refine, ga or geometric, with its settings;
  # or {kind: table, path: FILE}: offsets looked up in a yaw table (`wakesteer yaw-table`,
  # made for this layout within yaw_min..yaw_max; FILE relative to this file), bilinear in
  # direction and speed, zero outside its speeds. A table needs objective.uncertainty null
  # (a robust table has its σ built in) and no travel_penalty; the ramp, hysteresis and step
  # limits apply as to a search.
  optimiser:
    kind: anytime
    passes: [9, 4, 4]
    min_gain: 1.0e-6
    min_window: 0.5
    warm_window: null     # first window half-width from the last decision [deg]; null: ±range
  # Farm-power evaluations per optimisation (reproducible; under direction uncertainty a
  # candidate costs one per direction); budget_seconds adds a wall-clock cap (then decisions
  # depend on machine speed).
  budget_evaluations: 8000
  budget_seconds: null
  # A campaign, inside the bounds, ramp and step limit (null: steer all the time). Each
  # decision's `optimiser` names the mode that produced it.
  #   {kind: toggle, block_seconds: 1800}: steering on and off in alternating blocks of sim
  #     time from t = 0, the first on ("toggle on: anytime" / "toggle off"), to measure the
  #     gain by comparing paired blocks;
  #   {kind: random, seed: 1, dwell_seconds: 600, amplitude: 20}: seeded random offsets
  #     within ±amplitude deg, new every dwell ("random"), for learning from operation.
  #   {kind: dither, seed: 1, dwell_seconds: 600, amplitude: 8}: at the start of every dwell
  #     the optimiser steers for the wind of that moment, each offset moved by a seeded
  #     draw within ±amplitude deg, held through the dwell ("dither: anytime"), for learning
  #     around the operating point.
  exploration: null

seed: 1                   # recorded with the configuration

recording:
  dir: recordings         # MCAP output directory (relative to the working directory)
  rotate_megabytes: 256   # start a new file past this size
  rotate_minutes: 60.0    # or past this much log time

# DDS Security (docs/ros.md), off when null. On: {keystore: keys, enclave: null, strategy: enforce}
# keystore: a `wakesteer keystore create` folder, relative to this file; enclave: null for the
# node's own, /wakesteer/controller; strategy: enforce (refuse to start without valid keys) or
# permissive (run unsecured, with a warning, when the enclave's files are missing).
# ROS_SECURITY_ENABLE=true turns it on; ROS_SECURITY_KEYSTORE, _ENCLAVE_OVERRIDE and _STRATEGY
# override these keys.
security: null
