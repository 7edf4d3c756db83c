# bench: `ddsrl bench nn|snapshot|transport|wire`, `ddsrl env bench|demo`.
add_library(ddsrl_bench STATIC bench_nn.cpp bench_snapshot.cpp bench_transport.cpp transport_chunks.cpp bench_wire.cpp env_bench.cpp env_demo.cpp)
target_include_directories(ddsrl_bench PUBLIC ${DDSRL_INCLUDE_ROOT})
target_link_libraries(ddsrl_bench PUBLIC ddsrl_launcher)
