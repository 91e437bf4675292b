add_executable(paplan
  paplan_main.cc
  cli_common.cc
  cost_command.cc
  plan_command.cc
  sim_command.cc
  sim_planner.cc
  demo_command.cc
  verify_command.cc
)
target_link_libraries(paplan PRIVATE paplan::scheduler paplan_sim CLI11::CLI11 paplan_warnings)

# The closed-loop simulator library (issue 5).
add_subdirectory(sim)
