name: tait
gamma: 7.0
c0_factor: 10.0
c0: 0.0   # 0 derives c0 = c0_factor * fluid.v_max (or, with v_max 0, the larger of sqrt(2 g depth) and the walls' peak speed)
