# IEA Wind Task 37's wind resource for its wind farm layout case studies
# (iea37-windrose.yaml, which PyWake 2.6.20's IEA37Site reads): sixteen 22.5° sectors, the
# first centred on north, the wind always at 9.8 m/s (the turbine's rated speed).
name: IEA37 case study 1
ti: 0.075
sectors:
  frequency: [0.025, 0.024, 0.029, 0.036, 0.063, 0.065, 0.100, 0.122,
              0.063, 0.038, 0.039, 0.083, 0.213, 0.046, 0.032, 0.022]
  speed: 9.8   # m/s
