description: >
  Figs. 8 and 9. Hopper discharge: 200 x 50 container filled to 70 % with a packing settled from
  the bottom up, gravity, dissipation and rest-particle exclusion, a funnel above a bottom outlet;
  a low-density region climbing from the outlet and a constant discharge rate.
scene: hopper
steps: 3000
seeds: 5
set:
  H: 200
  W: 50
  g: 0.2
  p: 0.1
  density: 0.7
  friction: false
  fill_mode: settled
outputs: [trace, summary, snapshots]
snapshot_every: 50
