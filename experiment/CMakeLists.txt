# experiment: a run's config, how it maps onto the role processes, `ddsrl train` (the
# components in one process) and `ddsrl imitate` (an evaluation-layer expert, the imitation learner).
add_library(ddsrl_experiment STATIC run_config.cpp roles.cpp train.cpp run_folder.cpp progress_line.cpp
            imitation_config.cpp imitate.cpp expert.cpp)
target_include_directories(ddsrl_experiment PUBLIC ${DDSRL_INCLUDE_ROOT})
target_link_libraries(ddsrl_experiment PUBLIC ddsrl_evaluation ddsrl_replay_service ddsrl_learner_node
                      ddsrl_actor_node)
