# ctest SimTradeoff: the trade-off curve on the test world `plane`, two world seeds, one run a
# cell. k_perc 0 on the aware side is the agnostic planner at its default 5 m/s, so those two
# points must agree exactly.
study: tradeoff_plane
runs: 1
seed: 1
options:
  candidates: 300
  yaw-mode: goal
axes:
  world: [plane]
  world-seed: [1, 2]
grids:
  - {planner: [aware], k-perc: [0, 100]}
  - {planner: [agnostic], v-max: [2, 5]}
tables:
  - {name: tradeoff, kind: tradeoff}
figures:
  - {name: tradeoff, kind: tradeoff, table: tradeoff}
