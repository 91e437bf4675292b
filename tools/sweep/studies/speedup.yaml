# The sweep tool's speed-up (docs/results/sweep_speedup.md): 200 short runs on the test world `plane`,
# one run a cell, flown serially and on a LocalCluster by tools/sweep/measure_speedup.py.
study: speedup
runs: 1
seed: 1
options:
  candidates: 300
  max-duration-s: 3
axes:
  world: [plane]
  world-seed: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]
  planner: [aware, agnostic]
  v-max: [1.5, 2, 2.5, 3, 3.5, 4, 4.5, 5, 5.5, 6]
tables:
  - {name: summary, kind: outcomes, rows: [world, planner]}
