description: >
  Fig. 16. Discharge against outlet width (Beverloo): a flat-bottomed silo (funnel_slope 0, a
  floor one row thick) 800 x 400 cells, filled to 95 % with a packing settled from the bottom
  up, no friction; outlet widths 3-20 cells, 10 runs x 6000 steps each. The container is wide
  enough that the walls do not set the rate at D <= 10 (sweep discharge_walls).
scene: hopper
steps: 6000
seeds: 10
set:
  H: 800
  W: 400
  g: 0.2
  p: 0.1
  density: 0.95
  friction: false
  fill_mode: settled
  neck_length: 1
  funnel_slope: 0
axes:
  outlet_width: [3, 4, 5, 6, 8, 10, 12, 14, 17, 20]
outputs: [trace, summary]
