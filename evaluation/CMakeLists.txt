# evaluation: episodes, deterministic evaluation of models, reference controllers (LQR, iLQR,
# MPC, grid DP), the evaluator thread, `env trace`. No DDS.
add_library(ddsrl_evaluation STATIC episodes.cpp evaluate.cpp evaluator.cpp controllers.cpp env_trace.cpp
            box_qp.cpp env_model.cpp trajectory_cost.cpp ilqr.cpp planning_task.cpp ilqr_controller.cpp
            mpc_controller.cpp grid_dp_controller.cpp)
target_include_directories(ddsrl_evaluation PUBLIC ${DDSRL_INCLUDE_ROOT})
target_link_libraries(ddsrl_evaluation PUBLIC ddsrl_envs ddsrl_core nlohmann_json::nlohmann_json)
