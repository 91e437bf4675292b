# test/sweep_test.py resume: 12 short cells; the test changes the `noisy` label's depth sensor in
# a copy, which names those 6 cells and keeps the other 6.
study: resume
runs: 1
seed: 3
options:
  candidates: 300
  max-duration-s: 3
axes:
  world: [plane]
  world-seed: [1, 2, 3]
  planner: [aware, agnostic]
  depth:
    ideal: {depth-sensor: ideal}
    noisy: {depth-sensor: default}
tables:
  - {name: summary, kind: outcomes, rows: [depth, planner]}
