# learner: the algorithms and their registry (no DDS, no environments); learner/node is the
# learner process, their DDS adapter.
add_library(ddsrl_learner STATIC learner.cpp registry.cpp on_policy_algorithm.cpp gae.cpp vtrace.cpp ppo.cpp a2c.cpp trpo.cpp dqn.cpp
            imitation.cpp twin_critic.cpp off_policy_section.cpp sac.cpp td3.cpp reinforce.cpp learner_snapshot.cpp
            gradient_sync.cpp)
target_include_directories(ddsrl_learner PUBLIC ${DDSRL_INCLUDE_ROOT})
target_link_libraries(ddsrl_learner PUBLIC ddsrl_core)
add_subdirectory(node)
