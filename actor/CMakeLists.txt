# actor: the actor's inner loop (inference, exploration, experience). Uses envs and core.
add_library(ddsrl_actor STATIC rollout_collector.cpp q_actor.cpp)
target_include_directories(ddsrl_actor PUBLIC ${DDSRL_INCLUDE_ROOT})
target_link_libraries(ddsrl_actor PUBLIC ddsrl_envs ddsrl_core)
