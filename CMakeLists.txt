cmake_minimum_required(VERSION 3.25)
project(ddsrl VERSION 0.1.0 LANGUAGES CXX)

# An optimized build unless the caller asks otherwise: ddsrl is a throughput tool.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(DDSRL_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(DDSRL_NATIVE "Tune for the build machine's CPU (-march=native)" ON)
option(DDSRL_BUILD_TESTS "Build the test suite" ON)
option(DDSRL_FUZZ "Build the libFuzzer binaries of tests/fuzz (clang only; everything gets fuzzer coverage and ASan/UBSan)" OFF)

# No fused multiply-add contraction: the environments must round like the numpy code they match.
add_compile_options(-Wall -Wextra -Wpedantic -ffp-contract=off)
# GCC 12 reports false 'may be used uninitialized' inside Eigen's AVX-512 packet code, and a
# false -Wrestrict inside libstdc++'s string concatenation (GCC PR 105329). (Clang, the fuzz
# build's compiler, has neither warning.)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-Wno-maybe-uninitialized -Wno-restrict)
endif()
if(DDSRL_NATIVE AND NOT DDSRL_SANITIZE)
  add_compile_options(-march=native)
  # GCC 12 reports false "'__Y' is used uninitialized" and array-bounds warnings inside the
  # AVX-512 intrinsics Eigen inlines (GCC PR 105593). The sanitizer build, which has no
  # -march=native, keeps both warnings on for our own code.
  add_compile_options(-Wno-uninitialized -Wno-array-bounds)
endif()
if(DDSRL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(DDSRL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "DDSRL_FUZZ needs clang (libFuzzer): CXX=clang++-14 cmake -DDDSRL_FUZZ=ON ...")
  endif()
  # Every report is fatal (a UBSan finding too, not a line in the log), and -O1 with line
  # tables only, as OSS-Fuzz builds: reports name file and line, and the build stays short
  # enough for CI (deploy/fuzz.sh).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
                      -O1 -gline-tables-only)
  add_link_options(-fsanitize=address,undefined)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SuiteSparse REQUIRED COMPONENTS cholmod klu)
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(yaml-cpp REQUIRED)

# Headers are included by their folder: #include "envs/cartpole.hpp".
set(DDSRL_INCLUDE_ROOT ${CMAKE_CURRENT_SOURCE_DIR})

# Bottom to top: the layers of ARCHITECTURE.md, one library target per folder.
add_subdirectory(idl)
add_subdirectory(core)
add_subdirectory(envs)
add_subdirectory(replay)
add_subdirectory(actor)
add_subdirectory(learner)
add_subdirectory(evaluation)
add_subdirectory(experiment)
add_subdirectory(launcher)
add_subdirectory(bench)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/monitor/CMakeLists.txt)
  add_subdirectory(monitor)
  add_subdirectory(report)
endif()
add_subdirectory(cli)

# The arrows, enforced: each target may link only the ddsrl targets listed after it (what
# they link in turn is theirs to check). A lower layer linking an upper one stops the
# configure step. tests/arch checks the #includes the same way.
include(DdsrlLayers)
ddsrl_check_layers(
  "ddsrl_idl:"
  "ddsrl_io:"
  "ddsrl_nn:ddsrl_io"
  "ddsrl_core:ddsrl_io,ddsrl_nn"
  "ddsrl_envs:"
  "ddsrl_transport:ddsrl_core,ddsrl_idl"
  "ddsrl_replay:ddsrl_core"
  "ddsrl_learner:ddsrl_core"
  "ddsrl_actor:ddsrl_core,ddsrl_envs"
  "ddsrl_replay_service:ddsrl_replay,ddsrl_transport"
  "ddsrl_learner_node:ddsrl_learner,ddsrl_transport"
  "ddsrl_actor_node:ddsrl_actor,ddsrl_transport"
  "ddsrl_evaluation:ddsrl_core,ddsrl_envs"
  "ddsrl_experiment:ddsrl_evaluation,ddsrl_replay_service,ddsrl_learner_node,ddsrl_actor_node"
  "ddsrl_launcher:ddsrl_experiment"
  "ddsrl_bench:ddsrl_launcher"
  "ddsrl_monitor:ddsrl_transport"
  "ddsrl_report:ddsrl_io"
  "ddsrl:ddsrl_bench,ddsrl_monitor,ddsrl_report")

# The data folder (core/data_files.hpp) of the build tree: build/share/ddsrl/{qos,configs}
# point at deploy/, so build/ddsrl finds its defaults as an installed one does, relative to itself.
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/share/ddsrl)
file(CREATE_LINK ${PROJECT_SOURCE_DIR}/deploy/qos ${CMAKE_BINARY_DIR}/share/ddsrl/qos SYMBOLIC)
file(CREATE_LINK ${PROJECT_SOURCE_DIR}/deploy/configs ${CMAKE_BINARY_DIR}/share/ddsrl/configs SYMBOLIC)
include(DdsrlInstall)

if(DDSRL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
