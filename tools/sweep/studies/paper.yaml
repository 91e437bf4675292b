# The paper-style comparison (docs/results/paper_comparison.md): aware against agnostic in the
# paper's three worlds, under the paper's goal yaw rule and under the aware rule, world seeds 1
# and 2, 10 runs each. 24 cells, 240 runs.
#
#   tools/sweep/sweep.py run tools/sweep/studies/paper.yaml OUT
#
# OUT/paper_goal.md and OUT/paper_aware.md: per world, the aware planner's difference from the
# agnostic one in per cent of the agnostic mean, the paper's figure in brackets where the paper
# gives one; means over the runs whose VIO did not fail (the last line counts them).
# OUT/summary.md: the outcome counts of the same flights.
study: paper
runs: 10
seed: 1
axes:
  yaw-mode: [goal, aware]
  world: [indoor, road, forest]
  world-seed: [1, 2]
  planner: [aware, agnostic]
  candidates: [3000]
tables:
  - {name: paper_goal, kind: paper, title: "Aware against agnostic, per world: goal yaw rule", where: {yaw-mode: goal}}
  - {name: paper_aware, kind: paper, title: "Aware against agnostic, per world: aware yaw rule", where: {yaw-mode: aware}}
  - {name: summary, kind: outcomes, rows: [yaw-mode, world, planner]}
