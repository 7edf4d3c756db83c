# core: what several roles share: neural networks (core/nn), the actor-critic policy, the
# rollout type, config reading.
add_library(ddsrl_core STATIC
  nn/mlp.cpp
  nn/optimizer.cpp
  policy.cpp
  config.cpp
  checkpoint.cpp
  obs_normalizer.cpp
  wire.cpp
  node.cpp
  dds/participant.cpp
  dds/raw_pair.cpp)
target_include_directories(ddsrl_core PUBLIC ${DDSRL_INCLUDE_ROOT})
target_link_libraries(ddsrl_core PUBLIC Eigen3::Eigen yaml-cpp ddsrl_idl nlohmann_json::nlohmann_json)
if(DDSRL_SANITIZE)
  # Linked as an object file into every executable: from a static library the linker would
  # never pick it, since libasan already defines a (weak) default.
  add_library(ddsrl_sanitizer_options OBJECT sanitizer_options.cpp)
  target_link_libraries(ddsrl_core INTERFACE $<TARGET_OBJECTS:ddsrl_sanitizer_options>)
endif()
