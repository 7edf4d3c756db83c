# core: what several roles share, without DDS: configs, models (actor-critic, Q network,
# squashed policy),
# experience and transition types, policy files, observation statistics, the stop flag.
add_subdirectory(io)
add_subdirectory(nn)
add_library(ddsrl_core STATIC
  config.cpp
  model.cpp
  policy.cpp
  q_network.cpp
  squashed_policy.cpp
  experience.cpp
  chunk_validator.cpp
  transition.cpp
  replay_shards.cpp
  policy_file.cpp
  obs_normalizer.cpp
  signals.cpp
  log.cpp
  data_files.cpp
  paths.cpp
  quoted.cpp)
target_include_directories(ddsrl_core PUBLIC ${DDSRL_INCLUDE_ROOT})
target_link_libraries(ddsrl_core PUBLIC ddsrl_io ddsrl_nn Eigen3::Eigen yaml-cpp nlohmann_json::nlohmann_json)
if(DDSRL_SANITIZE)
  # Linked as an object file into every executable: from a static library the linker would
  # never pick it, since libasan already defines a (weak) default.
  add_library(ddsrl_sanitizer_options OBJECT sanitizer_options.cpp)
  target_link_libraries(ddsrl_core INTERFACE $<TARGET_OBJECTS:ddsrl_sanitizer_options>)
endif()
add_subdirectory(dds)
