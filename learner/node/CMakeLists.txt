# learner/node: `ddsrl learner`, an algorithm of learner/ fed over DDS.
add_library(ddsrl_learner_node STATIC learner_node.cpp learner_group.cpp group_round.cpp)
target_include_directories(ddsrl_learner_node PUBLIC ${DDSRL_INCLUDE_ROOT})
target_link_libraries(ddsrl_learner_node PUBLIC ddsrl_learner ddsrl_transport)
