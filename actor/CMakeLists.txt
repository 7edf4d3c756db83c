# actor: the inner loop (inference, exploration, experience) and actor_node, its DDS adapter.
# Uses envs and core.
add_library(ddsrl_actor STATIC rollout_collector.cpp q_actor.cpp actor_node.cpp)
target_include_directories(ddsrl_actor PUBLIC ${DDSRL_INCLUDE_ROOT})
target_link_libraries(ddsrl_actor PUBLIC ddsrl_envs ddsrl_core)
