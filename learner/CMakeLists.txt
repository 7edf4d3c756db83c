# learner: the algorithms. Uses core only (no DDS, no environments).
add_library(ddsrl_learner STATIC gae.cpp ppo.cpp a2c.cpp trpo.cpp dqn.cpp)
target_include_directories(ddsrl_learner PUBLIC ${DDSRL_INCLUDE_ROOT})
target_link_libraries(ddsrl_learner PUBLIC ddsrl_core)
