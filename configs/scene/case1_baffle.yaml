# @package _global_
# Liu, Zhou & Shao 2014, case 1 with a baffle: scene/case1.yaml (tank, fill, roll, probes, gauges,
# resolution) plus a vertical plate at the tank centre, 95 mm high, mounted on the bottom.
defaults:
  - case1
  - _self_

scene:
  name: case1_baffle
  description: "case 1 with a 95 mm bottom baffle at the centre: sloshing strongly damped, P2 a single smooth peak"
  baffles:            # vertical plate at the tank centre, 95 mm high (the thickness is not in the paper)
    - {label: centre_baffle, height: 0.095, thickness: 0.006, mount: bottom}
