description: >
  Fig. 16, wall check: the silo of discharge_width at container widths 240 and 560 for outlet
  widths 10 and 20; with the 400-wide sweep, the rate at three container widths.
scene: hopper
steps: 6000
seeds: 10
set:
  H: 800
  g: 0.2
  p: 0.1
  density: 0.95
  friction: false
  fill_mode: settled
  neck_length: 1
  funnel_slope: 0
axes:
  W: [240, 560]
  outlet_width: [10, 20]
outputs: [trace, summary]
