# learner: the algorithms (no DDS, no environments) and learner_node, their DDS adapter.
add_library(ddsrl_learner STATIC gae.cpp ppo.cpp a2c.cpp trpo.cpp dqn.cpp learner_node.cpp)
target_include_directories(ddsrl_learner PUBLIC ${DDSRL_INCLUDE_ROOT})
target_link_libraries(ddsrl_learner PUBLIC ddsrl_core)
