# IEA Wind Task 37's 3.35 MW onshore reference turbine, as its wind farm layout case studies
# define it (and PyWake 2.6.20's IEA37_WindTurbines reads it): power rises with the cube of
# the speed from cut-in to rated, thrust is constant, ct = 4·(1/3)·(1 − 1/3) as their code
# computes it.
name: IEA37 3.35MW
diameter: 130.0     # m
hub_height: 110.0   # m
cubic:
  cut_in: 4.0         # m/s
  rated_speed: 9.8    # m/s
  cut_out: 25.0       # m/s
  rated_power: 3350000.0   # W
  ct: 0.888888888888889
