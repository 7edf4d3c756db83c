# fleet: the `ddsrl` command and its subcommands. May use every other folder.
add_library(ddsrl_fleet STATIC
  env_commands.cpp
  env_trace.cpp
  env_bench.cpp
  env_demo.cpp
  demo_controllers.cpp
  episodes.cpp
  policies.cpp
  fleet_roles.cpp
  launch_command.cpp
  control_command.cpp
  child_process.cpp
  shm_cleanup.cpp
  run_config.cpp
  train_command.cpp
  bench_nn.cpp
  bench_transport.cpp)
target_include_directories(ddsrl_fleet PUBLIC ${DDSRL_INCLUDE_ROOT})
target_link_libraries(ddsrl_fleet PUBLIC ddsrl_envs ddsrl_core ddsrl_actor ddsrl_learner ddsrl_replay CLI11::CLI11
                      nlohmann_json::nlohmann_json)

add_executable(ddsrl main.cpp)
target_link_libraries(ddsrl PRIVATE ddsrl_fleet)
# The binary sits at the top of the build tree: build/ddsrl.
set_target_properties(ddsrl PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
# Default QoS file and launch preset of this source tree.
target_compile_definitions(ddsrl_fleet PRIVATE DDSRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
