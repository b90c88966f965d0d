summation_mean:
  name: summation_mean
  every: 20            # hold the density's mean to the summation density's every N steps
