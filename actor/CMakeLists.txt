# actor: the behaviours (inference, exploration, chunking experience) over environments. No
# DDS: actor/node is the actor process, their adapter.
add_library(ddsrl_actor STATIC behaviour.cpp rollout_collector.cpp epsilon_greedy.cpp continuous_explorer.cpp
            imitation_collector.cpp)
target_include_directories(ddsrl_actor PUBLIC ${DDSRL_INCLUDE_ROOT})
target_link_libraries(ddsrl_actor PUBLIC ddsrl_envs ddsrl_core)
add_subdirectory(node)
