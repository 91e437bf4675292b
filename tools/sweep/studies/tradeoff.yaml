# The perception trade-off curve (docs/simulator.md, "The trade-off curve"): position error
# against mean speed, the aware planner over k_perc and the agnostic one over its speed limit,
# under the goal yaw rule, 40 runs a point (20 runs x world seeds 1 and 2). 60 cells, 1,200 runs.
#
#   tools/sweep/sweep.py run tools/sweep/studies/tradeoff.yaml OUT     (or tools/sim/tradeoff.py OUT)
#
# OUT/tradeoff.md (also printed), OUT/tradeoff.json and OUT/tradeoff.png: each aware point
# against the agnostic curve at the same mean speed (tools/sim/tradeoff.py reads the curve).
# Variants are copies of this file: the oracle map is `vio-map: "true"` under options; the aware
# yaw rule for the aware curve alone is `yaw-mode: [aware]` in its grid and `[goal]` in the other.
study: tradeoff
runs: 20
seed: 1
options:
  yaw-mode: goal
axes:
  world: [indoor, road, forest]
  world-seed: [1, 2]
grids:
  - {planner: [aware], k-perc: [0, 10, 30, 100, 300]}
  - {planner: [agnostic], v-max: [1.5, 2, 2.5, 3, 5]}
tables:
  - {name: tradeoff, kind: tradeoff}
figures:
  - {name: tradeoff, kind: tradeoff, table: tradeoff}
