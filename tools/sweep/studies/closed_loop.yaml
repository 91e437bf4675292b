# The closed-loop outcome counts (docs/results/closed_loop.md): every world at world seeds 1-3,
# both planners, 10 runs each, at the defaults (the flight profile). A closed-loop claim is such a
# count, never one flight. 24 cells, 240 runs.
#
#   tools/sweep/sweep.py run tools/sweep/studies/closed_loop.yaml OUT
#
# OUT/summary.md: one row per world, planner and candidate count, summed over the world seeds:
# runs, goals, stalls, collisions, timeouts, VIO failures, mean speed and the smallest true
# clearance (metrics.json's min_clearance_m; a collision is a clearance at or below the true
# radius, 0.26 m).
study: closed_loop
runs: 10
seed: 1
axes:
  world: [indoor, road, forest, forest_dense]
  world-seed: [1, 2, 3]
  planner: [aware, agnostic]
  candidates: [3000]
tables:
  - {name: summary, kind: outcomes, rows: [world, planner, candidates]}
