# report: `ddsrl report`, run folders drawn as one self-contained HTML page and PNGs. It reads
# files only (the layout of experiment/run_folder.hpp), so it links no ddsrl layer.
find_package(ZLIB REQUIRED)
add_library(ddsrl_report STATIC csv.cpp run_data.cpp figure.cpp svg.cpp raster.cpp font5x7.cpp report.cpp page.cpp)
target_include_directories(ddsrl_report PUBLIC ${DDSRL_INCLUDE_ROOT})
target_link_libraries(ddsrl_report PUBLIC ddsrl_io nlohmann_json::nlohmann_json yaml-cpp ZLIB::ZLIB)
