# test/sweep_test.py's study of 24 short cells on the test world `plane` (docs/sweep.md): the
# serial run, the Dask cluster with a worker killed, and the reports must agree byte for byte.
study: tiny
runs: 1
seed: 3
options:
  candidates: 300
  max-duration-s: 3
axes:
  world: [plane]
  world-seed: [1, 2, 3]
  planner: [aware, agnostic]
  v-max: [2, 3, 4, 5]
tables:
  - {name: summary, kind: outcomes, rows: [world, planner, v-max]}
  - {name: speed, kind: success, rows: [planner, v-max]}
