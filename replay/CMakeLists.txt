# replay: tables (storage, samplers, remover, rate limiter), n-step returns, checkpoints.
add_library(ddsrl_replay STATIC sampler.cpp rate_limiter.cpp table.cpp nstep.cpp chunk_validator.cpp experience_ingest.cpp
            replay_service.cpp)
target_include_directories(ddsrl_replay PUBLIC ${DDSRL_INCLUDE_ROOT})
target_link_libraries(ddsrl_replay PUBLIC ddsrl_core)
