# The fault sweep (docs/results/faults.md): each fault class of docs/scheduler.md's contract alone,
# then all together, injected by `paplan sim --faults` (docs/simulator.md, "Faults") in the three
# paper worlds x world seeds 1-3 x both planners, 10 runs each, at the defaults. 144 cells, 1,440
# runs.
#
#   tools/sweep/sweep.py run tools/sweep/studies/faults.yaml OUT       (or tools/fault_sweep.sh OUT)
#
# OUT/faults.md: one row per class and planner, summed over the worlds and world seeds: runs, goals,
# safe stops (stalled: at rest, nothing left that clears), timeouts, collisions, VIO failures, the
# smallest true clearance, the frames at which a fault acted and how the planner answered (the
# frames.csv `response` labels). The gust class flies the rigid-body vehicle, whose dynamics the
# gust and the wind act on; a 1.5 m/s push displaces the vehicle by at most 0.17 m, inside the
# planning margin of 0.2 m (docs/results/faults.md).
study: faults
runs: 10
seed: 1
axes:
  class:
    none: {}
    depth_drop: {faults: depth_drop}
    depth_blind: {faults: depth_blind}
    latency: {faults: latency}
    vio: {faults: "vio_jump;vio_reset"}
    starve: {faults: starve}
    gust: {faults: "gust:mps=1.5;wind", vehicle: rigid}
    all: {faults: "all;gust:mps=1.5"}
  world: [indoor, road, forest]
  world-seed: [1, 2, 3]
  planner: [aware, agnostic]
  candidates: [3000]
tables:
  - {name: faults, kind: faults, title: "Faults in flight: outcomes per fault class", rows: [class, planner]}
