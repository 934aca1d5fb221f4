description: >
  Fig. 16, fill height (Janssen): the flat-bottomed silo 800 x 240 with outlet width 5, settled
  packings of 0.3 to 3.2 container widths high (density 0.1-0.95 of the 800 rows).
scene: hopper
steps: 6000
seeds: 10
set:
  H: 800
  W: 240
  g: 0.2
  p: 0.1
  friction: false
  fill_mode: settled
  neck_length: 1
  funnel_slope: 0
  outlet_width: 5
axes:
  density: [0.1, 0.2, 0.35, 0.5, 0.7, 0.95]
outputs: [trace, summary]
