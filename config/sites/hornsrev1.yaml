# Horns Rev 1's wind climate, as PyWake 2.6.20's Hornsrev1Site
# (py_wake.examples.data.hornsrev1): twelve 30° sectors, the first centred on north.
name: Horns Rev 1
ti: 0.1
sectors:
  # Relative frequency of each sector, normalised by wakesteer as PyWake does.
  frequency: [3.597152, 3.948682, 5.167395, 7.000154, 8.364547, 6.43485,
              8.643194, 11.77051, 15.15757, 14.73792, 10.01205, 5.165975]
  weibull_a: [9.176929, 9.782334, 9.531809, 9.909545, 10.04269, 9.593921,
              9.584007, 10.51499, 11.39895, 11.68746, 11.63732, 10.08803]   # m/s
  weibull_k: [2.392578, 2.447266, 2.412109, 2.591797, 2.755859, 2.595703,
              2.583984, 2.548828, 2.470703, 2.607422, 2.626953, 2.326172]
