# defaults: the roll of Liu, Zhou & Shao 2014 (REFERENCE.md section 1), theta0 = 0.1 rad about an axis
# 194 mm above the bottom on the centre line, at case 1's period
name: roll
theta0: 0.1       # rad
period: 1.517     # s
omega: 0.0        # rad/s; > 0 overrides the period
axis_x: -1.0      # m in tank coordinates; negative = tank centre line
axis_y: 0.194     # m above the tank bottom
ramp_time: 0.0    # s
