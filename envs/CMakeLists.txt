# envs: integrators, environments, registry, vector env. Knows nothing of DDS or learning.
add_library(ddsrl_envs STATIC
  env.cpp
  env_options.cpp
  vector_env.cpp
  registry.cpp
  cartpole.cpp
  pendulum.cpp
  acrobot.cpp
  mountain_car.cpp
  mountain_car_continuous.cpp
  reaction_diffusion.cpp
  cart_double_pole.cpp
  lqr.cpp
  ode/klu_solver.cpp
  ode/cholmod_solver.cpp)
target_include_directories(ddsrl_envs PUBLIC ${DDSRL_INCLUDE_ROOT})
target_link_libraries(ddsrl_envs PUBLIC Eigen3::Eigen SuiteSparse::klu SuiteSparse::cholmod)
