summation:
  name: summation
  every: 20            # reset the density from the positions every N steps
