# Success against speed (docs/results/flight_settings.md): the aware planner under the aware yaw
# rule at three speed limits, in every world at world seeds 1 and 2, 10 runs each. 24 cells, 240
# runs.
#
#   tools/sweep/sweep.py run tools/sweep/studies/closed_loop_speed.yaml OUT
#
# OUT/summary.md: the outcome counts per world and speed limit; OUT/speed.md: each outcome as a
# share of the runs, and the mean speed.
study: closed_loop_speed
runs: 10
seed: 1
axes:
  world: [indoor, road, forest, forest_dense]
  world-seed: [1, 2]
  planner: [aware]
  candidates: [3000]
  yaw-mode: [aware]
  v-max: [2, 3, 5]
tables:
  - {name: summary, kind: outcomes, rows: [world, planner, candidates, yaw-mode, v-max]}
  - {name: speed, kind: success, rows: [world, planner, candidates, yaw-mode, v-max]}
