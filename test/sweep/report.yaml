# test/sweep_test.py report: every table kind but the trade-off curve (ctest SimTradeoff has it)
# over 8 short cells, two of them with faults, written by `run` and again by `report`.
study: report
runs: 1
seed: 2
options:
  candidates: 300
  max-duration-s: 3
axes:
  class:
    none: {}
    drop: {faults: "depth_drop:p=0.2"}
  world: [plane, box]
  planner: [aware, agnostic]
tables:
  - {name: summary, kind: outcomes, rows: [class, world, planner]}
  - {name: shares, kind: success, rows: [planner], where: {class: none}}
  - {name: faults, kind: faults}
  - {name: paper, kind: paper, where: {class: none}}
