# The closed-loop simulator library (docs/simulator.md).
add_subdirectory(sim)

# What the `paplan` subcommands and the Python module share: the exit-code contract, the JSON
# writers of the plan output, and the simulator's planner.
add_library(paplan_cli STATIC
  cli_common.cc
  sim_planner.cc
)
target_include_directories(paplan_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(paplan_cli PUBLIC paplan::scheduler paplan_sim nlohmann_json::nlohmann_json PRIVATE paplan_warnings)

add_executable(paplan
  paplan_main.cc
  cost_command.cc
  plan_command.cc
  run_command.cc
  sim_command.cc
  demo_command.cc
  verify_command.cc
)
target_link_libraries(paplan PRIVATE paplan_cli paplan::scheduler paplan_sim CLI11::CLI11 paplan_warnings)
