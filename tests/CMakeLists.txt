# Unit, property and command-line tests, run by ctest. Each test binary is one folder's tests.
find_package(GTest 1.12 REQUIRED)
include(GoogleTest)

# ddsrl_test(NAME SOURCES file... LIBS target...): one GoogleTest binary, its cases in ctest.
function(ddsrl_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${DDSRL_INCLUDE_ROOT})
  # Discovery runs the binary at build time; give slow machines room.
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

ddsrl_test(integrators_test SOURCES envs/integrators_test.cpp LIBS ddsrl_envs)
ddsrl_test(numpy_math_test SOURCES envs/numpy_math_test.cpp LIBS ddsrl_envs)
ddsrl_test(classic_control_test SOURCES envs/classic_control_test.cpp LIBS ddsrl_envs)
ddsrl_test(pde_and_double_pole_test
           SOURCES envs/reaction_diffusion_test.cpp envs/cart_double_pole_test.cpp LIBS ddsrl_envs)
ddsrl_test(vector_env_test SOURCES envs/vector_env_test.cpp LIBS ddsrl_envs)
# The test replaces the global operator new/delete with malloc/free to count allocations;
# GCC 12 flags the pairing as mismatched although it is the standard replacement.
target_compile_options(vector_env_test PRIVATE -Wno-mismatched-new-delete)
ddsrl_test(registry_test SOURCES envs/registry_test.cpp LIBS ddsrl_envs)
ddsrl_test(env_trace_test SOURCES evaluation/env_trace_test.cpp LIBS ddsrl_evaluation)
ddsrl_test(planning_test SOURCES evaluation/box_qp_test.cpp evaluation/ilqr_test.cpp evaluation/grid_dp_test.cpp
           LIBS ddsrl_evaluation)
ddsrl_test(idl_test SOURCES idl/idl_test.cpp LIBS ddsrl_idl)
ddsrl_test(nn_test SOURCES core/nn_test.cpp LIBS ddsrl_core)
ddsrl_test(config_test SOURCES core/config_test.cpp LIBS ddsrl_core)
ddsrl_test(paths_test SOURCES core/paths_test.cpp LIBS ddsrl_core)
ddsrl_test(obs_normalizer_test SOURCES core/obs_normalizer_test.cpp LIBS ddsrl_core)
ddsrl_test(squashed_policy_test SOURCES core/squashed_policy_test.cpp LIBS ddsrl_core)
# core/io and the files made with it (policy files); allocation_limit.cpp interposes malloc to
# show that hostile lengths are refused before they are allocated.
ddsrl_test(io_test SOURCES core/io_test.cpp core/policy_file_test.cpp core/allocation_limit.cpp LIBS ddsrl_core)
ddsrl_test(gae_test SOURCES learner/gae_test.cpp LIBS ddsrl_learner)
ddsrl_test(vtrace_test SOURCES learner/vtrace_test.cpp LIBS ddsrl_learner)
ddsrl_test(dqn_test SOURCES learner/dqn_test.cpp LIBS ddsrl_learner)
ddsrl_test(sac_td3_test SOURCES learner/sac_td3_test.cpp LIBS ddsrl_learner)
# REINFORCE: its policy gradient against finite differences, its baseline, the incomplete tail.
ddsrl_test(reinforce_test SOURCES learner/reinforce_test.cpp LIBS ddsrl_learner)
ddsrl_test(continuous_explorer_test SOURCES actor/continuous_explorer_test.cpp LIBS ddsrl_actor)
# The imitation behaviour: expert labels, what is executed per method (bc, dagger, dart).
ddsrl_test(imitation_collector_test SOURCES actor/imitation_collector_test.cpp LIBS ddsrl_actor)
ddsrl_test(trpo_test SOURCES learner/trpo_test.cpp LIBS ddsrl_learner ddsrl_actor)
ddsrl_test(sde_test SOURCES learner/sde_test.cpp LIBS ddsrl_learner ddsrl_actor)
# Data-parallel learners: two on halves make one learner's updates on the whole (DQN, PPO).
ddsrl_test(gradient_sync_test SOURCES learner/gradient_sync_test.cpp LIBS ddsrl_learner_node ddsrl_actor)
target_compile_definitions(gradient_sync_test PRIVATE DDSRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Every algorithm's learner restored from a snapshot makes bit-identical updates.
ddsrl_test(learner_state_test SOURCES learner/learner_state_test.cpp LIBS ddsrl_learner ddsrl_actor)
# A learner process's snapshot: restored exactly, hostile ones refused, the previous one after a crash.
ddsrl_test(learner_snapshot_test SOURCES learner/learner_snapshot_test.cpp LIBS ddsrl_learner)
ddsrl_test(replay_test SOURCES replay/replay_test.cpp LIBS ddsrl_replay)
# Replay shards: actor to shard, a batch's parts, merged probabilities against real tables.
ddsrl_test(replay_shards_test SOURCES core/replay_shards_test.cpp LIBS ddsrl_replay)
# Tables and n-step streams restored exactly (a property test over random operations).
ddsrl_test(table_snapshot_test SOURCES replay/table_snapshot_test.cpp LIBS ddsrl_replay)
# The fuzz entry points (tests/fuzz/fuzz_targets.hpp) over the committed corpus
# (tests/fuzz/corpus/<target>) and mutations of it, in every build; the libFuzzer binaries
# themselves need -DDDSRL_FUZZ=ON and clang (deploy/fuzz.sh). fuzz_seeds rewrites the generated
# seeds of the corpus: build/tests/fuzz_seeds tests/fuzz/corpus.
set(DDSRL_FUZZ_TARGETS policy_file snapshot_file config env_trace experience sample_reply parameters control priorities
    learner_state gradient)
# The five intakes that live in upper floors are compiled in from their own files, so that the
# fuzz build (every file under the sanitizers, deploy/fuzz.sh, in CI) compiles the layers the
# targets reach and not the whole tree: about 40% less to build. Each file needs only the
# libraries linked here (experiment/run_config.cpp: learner's registry and envs;
# launcher/fleet_status.cpp and monitor/fleet_view.cpp: core/dds; evaluation/env_trace.cpp: envs;
# learner/node/group_round.cpp: the generated types).
add_library(fuzz_entries STATIC fuzz/fuzz_targets.cpp fuzz/fuzz_wire_targets.cpp
            ${PROJECT_SOURCE_DIR}/experiment/run_config.cpp ${PROJECT_SOURCE_DIR}/launcher/fleet_status.cpp
            ${PROJECT_SOURCE_DIR}/monitor/fleet_view.cpp ${PROJECT_SOURCE_DIR}/evaluation/env_trace.cpp
            ${PROJECT_SOURCE_DIR}/learner/node/group_round.cpp)
target_include_directories(fuzz_entries PUBLIC ${DDSRL_INCLUDE_ROOT})
target_link_libraries(fuzz_entries PUBLIC ddsrl_learner ddsrl_envs ddsrl_replay ddsrl_transport)
ddsrl_test(fuzz_regression_test SOURCES fuzz/fuzz_regression_test.cpp LIBS fuzz_entries)
target_compile_definitions(fuzz_regression_test PRIVATE DDSRL_FUZZ_CORPUS="${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus")
add_executable(fuzz_seeds fuzz/fuzz_seeds.cpp)
target_link_libraries(fuzz_seeds PRIVATE fuzz_entries)
# Which chunks a (restarted) replay takes in: duplicates, gaps, resync with resending actors.
ddsrl_test(chunk_sequencer_test SOURCES replay/chunk_sequencer_test.cpp LIBS ddsrl_replay)
if(DDSRL_FUZZ)
  add_subdirectory(fuzz)  # the libFuzzer binaries; deploy/fuzz.sh builds and runs them (CI: 10 s each)
endif()

# The Gymnasium reference traces (tests/reference/), replayed against envs/ by the project's own
# checker.
ddsrl_test(reference_traces_test SOURCES envs/reference_traces_test.cpp
           LIBS ddsrl_envs nlohmann_json::nlohmann_json)
target_compile_definitions(reference_traces_test PRIVATE
                           DDSRL_REFERENCE_TRACES="${PROJECT_SOURCE_DIR}/tests/reference/gymnasium-traces.jsonl")
# Nothing in the repository may refer to a path outside it: a clone must build and test alone.
add_test(NAME repository_stands_alone
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/reference/stands_alone_test.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(repository_stands_alone PROPERTIES TIMEOUT 60)

find_package(Python3 COMPONENTS Interpreter REQUIRED)

# The multiprocess and command-line tests are pytest files (tests/fleet/test_fleet.py,
# tests/cli/test_*.py; settings in tests/pytest.ini), each test its own ctest entry so that ctest
# runs them in parallel and reports them one by one. They need Debian's pytest, which is in
# /usr/bin/python3 (a python3 first on PATH, such as pyenv's, may have none).
find_program(DDSRL_PYTEST_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH
             DOC "Python with pytest and pytest-timeout (Debian: python3-pytest python3-pytest-timeout)")
if(NOT DDSRL_PYTEST_PYTHON)
  message(FATAL_ERROR "No /usr/bin/python3 for the pytest tests: install the Debian packages python3 "
                      "python3-pytest python3-pytest-timeout (deploy/setup.sh does), or pass "
                      "-DDDSRL_PYTEST_PYTHON=a Python that has pytest and pytest-timeout")
endif()
execute_process(COMMAND ${DDSRL_PYTEST_PYTHON} -c "import pytest, pytest_timeout"
                RESULT_VARIABLE _pytest_status OUTPUT_QUIET ERROR_VARIABLE _pytest_error)
if(NOT _pytest_status EQUAL 0)
  message(FATAL_ERROR "${DDSRL_PYTEST_PYTHON} cannot import pytest and pytest_timeout:\n${_pytest_error}"
                      "Install the Debian packages python3-pytest python3-pytest-timeout (deploy/setup.sh does).")
endif()

# DDS domains of the tests: every entry runs on its own, so that entries can run in parallel
# (a shared domain shares the participants' port numbers and their shared-memory port files).
#   18-19    run_registry_test's fake port files (no participants)
#   20-99    the C++ tests that make participants, each binary a block of its own, the domain
#            picked from the process id (replay_requests 20-29, malformed_experience 30-39,
#            sharded_learner 40-49, learner_group 50-59, gradient_sync 60-69, dds 70-99)
#   100-231  the pytest entries below, one each (checked here); 120-149 unused but for a few,
#            where a pytest run by hand picks its domain; replay_learners_test 207-212
# ddsrl_pytest(NAME FILE ID TIMEOUT [DOMAIN d]): the pytest test FILE::ID (FILE relative to
# tests/; ID empty for every test of the file) as ctest entry NAME, against the built ddsrl, on
# DDS domain d (distinct per entry, so that entries run in parallel). TIMEOUT is ctest's, a little
# above the test's @pytest.mark.timeout, for a run that hangs past pytest's own. The test's
# tmp_path, with its fleets' run folders and logs, is kept in <build>/tests/pytest/NAME until
# the next run. `ctest -V -R NAME` shows the command, to run it by hand.
function(ddsrl_pytest name file id timeout)
  cmake_parse_arguments(P "" "DOMAIN" "" ${ARGN})
  set(node "${file}")
  if(NOT id STREQUAL "")
    string(APPEND node "::${id}")
  endif()
  set(domain)
  if(DEFINED P_DOMAIN)
    set(domain --domain ${P_DOMAIN})
    if(P_DOMAIN LESS 100 OR (P_DOMAIN GREATER_EQUAL 207 AND P_DOMAIN LESS_EQUAL 212))
      message(FATAL_ERROR "${name}: DDS domain ${P_DOMAIN} is one the C++ tests use (see above)")
    endif()
    get_property(_used GLOBAL PROPERTY DDSRL_TEST_DOMAINS)
    foreach(_entry IN LISTS _used)
      if(_entry MATCHES "^${P_DOMAIN}:(.*)$")
        message(FATAL_ERROR "${name}: DDS domain ${P_DOMAIN} is ${CMAKE_MATCH_1}'s already")
      endif()
    endforeach()
    set_property(GLOBAL APPEND PROPERTY DDSRL_TEST_DOMAINS "${P_DOMAIN}:${name}")
  endif()
  add_test(NAME ${name}
           COMMAND ${DDSRL_PYTEST_PYTHON} -m pytest -q -p no:cacheprovider -rA --tb=short
                   "${CMAKE_CURRENT_SOURCE_DIR}/${node}" --ddsrl $<TARGET_FILE:ddsrl>
                   --source ${PROJECT_SOURCE_DIR} ${domain} --basetemp ${CMAKE_CURRENT_BINARY_DIR}/pytest/${name})
  # No __pycache__ in the source tree either.
  set_tests_properties(${name} PROPERTIES TIMEOUT ${timeout} ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)
  set_property(DIRECTORY APPEND PROPERTY DDSRL_PYTEST_NODES "${node}")
endfunction()

# The arrows of ARCHITECTURE.md in the #include lines (the link graph is checked at configure
# time by ddsrl_check_layers).
ddsrl_pytest(architecture_layers arch/test_layers.py "" 60)
# idl/ddsrl.idl against the OMG IDL 4.2 rules other vendors' compilers enforce.
ddsrl_pytest(idl_conformance idl/test_idl_conformance.py "" 60)

# The command line: exit codes and messages a user sees (each case well under a second).
ddsrl_pytest(cli_errors cli/test_cli_errors.py "" 120 DOMAIN 231)

# `ddsrl imitate` end to end (DAgger from the LQR on CartDoublePole-v0, a few seconds) and the
# errors of imitation configs and planning controllers.
ddsrl_pytest(cli_imitate cli/test_imitate.py "" 200)
# `ddsrl bench wire`: message sizes against the IDL layout by hand.
ddsrl_pytest(bench_wire cli/test_bench_wire.py "" 120)
# `ddsrl bench transport`: every mode once, briefly, through a real replay process; its errors.
ddsrl_pytest(bench_transport cli/test_bench_transport.py "" 300 DOMAIN 205)

# Learning in one process: the fast rows of the learning-target table, on a fixed seed, each
# well under a minute on 2 cores (the table of cases is in tests/cli/test_learning.py).
foreach(case cartpole_ppo pendulum_ppo cartpole_dqn cartpole_a2c cartpole_trpo pendulum_trpo
             acrobot_ppo_normalized cartpole_reinforce pendulum_sac)
  ddsrl_pytest(learning_${case} cli/test_learning.py "test_learning[${case}]" 210)
endforeach()

# core/dds with real participants (each test on its own domain).
ddsrl_test(wire_test SOURCES core/wire_test.cpp LIBS ddsrl_transport)
ddsrl_test(dds_test SOURCES core/dds_test.cpp LIBS ddsrl_transport)
ddsrl_test(identity_gate_test SOURCES core/identity_gate_test.cpp LIBS ddsrl_transport)
target_compile_definitions(dds_test PRIVATE DDSRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The fleet: multiprocess tests through `ddsrl launch` (tests/fleet/test_fleet.py), each on its
# own DDS domain (100 and up) and partition, each bounding its own time. ctest NAME, pytest id,
# ctest TIMEOUT (30 s above the test's @pytest.mark.timeout).
set(_fleet_domain 100)
foreach(case "learn-ppo test_learn[ppo] 330" "learn-dqn test_learn[dqn] 330" "isolation test_isolation 330"
             "late-actor test_late_actor 210" "sigkill test_sigkill 330" "sigint test_sigint 150"
             "multihost test_multihost 330" "checkpoint test_checkpoint 210" "wrong-layout test_wrong_layout 150"
             "evaluation-off-loop test_evaluation_off_the_loop 210" "shared-statistics test_shared_statistics 330"
             "best-effort-dqn test_best_effort_paced[dqn] 330" "best-effort-ppo test_best_effort_paced[ppo] 330"
             "outside-stop test_outside_stop 180"
             "learn-sac test_learn_sac 330")
  separate_arguments(case)
  list(GET case 0 _name)
  list(GET case 1 _id)
  list(GET case 2 _timeout)
  ddsrl_pytest(fleet_${_name} fleet/test_fleet.py "${_id}" ${_timeout} DOMAIN ${_fleet_domain})
  math(EXPR _fleet_domain "${_fleet_domain} + 1")
endforeach()

# Imitation through the fleet (tests/fleet/test_imitation.py): the expert labels in the actors.
# Domains 160 and up: outside 120-149, where a pytest run by hand picks its domain.
ddsrl_pytest(fleet_imitation_dagger fleet/test_imitation.py "test_dagger_fleet" 90 DOMAIN 160)
ddsrl_pytest(fleet_imitation_bc fleet/test_imitation.py "test_bc_fleet" 90 DOMAIN 161)
ddsrl_pytest(fleet_imitation_learner_sigkill fleet/test_imitation.py "test_dagger_learner_sigkill" 90 DOMAIN 162)

# Replay shards (tests/fleet/test_shards.py): DQN and PPO through two shards, one shard
# SIGKILLed, more shards than actors refused. Domains 165 and up.
ddsrl_pytest(fleet_shards_dqn fleet/test_shards.py "test_sharded_dqn" 330 DOMAIN 165)
ddsrl_pytest(fleet_shards_ppo fleet/test_shards.py "test_sharded_ppo" 330 DOMAIN 166)
ddsrl_pytest(fleet_shards_sigkill fleet/test_shards.py "test_shard_sigkill" 330 DOMAIN 167)
ddsrl_pytest(fleet_shards_refused fleet/test_shards.py "test_too_many_shards" 120 DOMAIN 168)

# Data-parallel learners (tests/fleet/test_learners.py, fleet.learners): 2 learners of one model.
ddsrl_pytest(fleet_learners_dqn fleet/test_learners.py "test_learners_dqn" 330 DOMAIN 170)
ddsrl_pytest(fleet_learners_ppo fleet/test_learners.py "test_learners_ppo" 330 DOMAIN 171)
ddsrl_pytest(fleet_learner_killed fleet/test_learners.py "test_learner_killed" 360 DOMAIN 172)
ddsrl_pytest(fleet_learner_stalled fleet/test_learners.py "test_learner_stalled" 360 DOMAIN 174)
ddsrl_pytest(fleet_learner_killed_ppo fleet/test_learners.py "test_learner_killed_ppo" 390 DOMAIN 178)
ddsrl_pytest(fleet_learners_refused fleet/test_learners.py "test_learners_refused" 120 DOMAIN 173)
ddsrl_pytest(fleet_learners_shards fleet/test_learners.py "test_learners_with_shards" 330 DOMAIN 175)
ddsrl_pytest(fleet_learners_secured fleet/test_learners.py "test_learners_secured" 390 DOMAIN 176)
ddsrl_pytest(fleet_learners_secured_dqn fleet/test_learners.py "test_learners_secured_dqn" 390 DOMAIN 179)
ddsrl_pytest(fleet_learners_actor_stalled fleet/test_learners.py "test_learners_actor_stalled" 390 DOMAIN 177)

# A fleet across three network namespaces over UDP, and the same through a lossy transport.
ddsrl_pytest(fleet_netns fleet/test_netns.py "test_netns_fleet" 500 DOMAIN 116)
ddsrl_pytest(fleet_netns_lossy fleet/test_netns.py "test_netns_lossy_fleet" 500 DOMAIN 123)

# Learner recovery (tests/fleet/test_recovery.py): SIGKILL of the learner, `launch --resume` after
# the whole fleet was SIGKILLed, a learner aborted mid-snapshot. Domains 150 and up.
set(_recovery_domain 150)
foreach(case "recovery-learner-ppo test_learner_sigkill[ppo] 330" "recovery-learner-dqn test_learner_sigkill[dqn] 330"
             "recovery-resume test_resume 390" "recovery-torn-snapshot test_crash_mid_snapshot 210")
  separate_arguments(case)
  list(GET case 0 _name)
  list(GET case 1 _id)
  list(GET case 2 _timeout)
  ddsrl_pytest(fleet_${_name} fleet/test_recovery.py "${_id}" ${_timeout} DOMAIN ${_recovery_domain})
  math(EXPR _recovery_domain "${_recovery_domain} + 1")
endforeach()

# The replay survives: SIGKILLed mid-run, and with its newest snapshot corrupt
# (tests/fleet/test_replay_recovery.py; zero transitions lost, 475 reached).
ddsrl_pytest(fleet_replay_sigkill fleet/test_replay_recovery.py "test_replay_sigkill" 330 DOMAIN 117)
ddsrl_pytest(fleet_replay_silent_reconnect fleet/test_replay_recovery.py "test_replay_silent_reconnect" 320 DOMAIN 181)
ddsrl_pytest(fleet_replay_corrupt_truncate fleet/test_replay_recovery.py "test_replay_corrupt_snapshot[truncate]" 330
             DOMAIN 118)
ddsrl_pytest(fleet_replay_corrupt_flip fleet/test_replay_recovery.py "test_replay_corrupt_snapshot[flip]" 330
             DOMAIN 119)
# The restarted replay SIGKILLed again before its first snapshot (issue #9, seen in fleet_chaos).
ddsrl_pytest(fleet_replay_killed_twice_mid_resend fleet/test_replay_recovery.py
             "test_replay_killed_twice[mid_resend]" 630 DOMAIN 125)
ddsrl_pytest(fleet_replay_killed_twice_after_resend fleet/test_replay_recovery.py
             "test_replay_killed_twice[after_resend]" 630 DOMAIN 126)
# The two corrupt-snapshot tests once failed in 3 of 4 runs (the restarted replay never heard),
# and fleet_recovery-learner-* now and then (a restarted learner waiting 30 s for chunks): Fast
# DDS's shared-memory port of a SIGKILLed process reopened by its restart, and a dead learner's
# requests taking the living one's chunks. Fixed (a restart talks over UDP; the Roster names a
# dead process's successor at once); each passed 3 of 3 times since under ctest -j2.

# Chaos (tests/fleet/test_chaos.py): 60 s of a random process SIGKILLed every 5 s and one
# SIGSTOPped for 10 s; the CartPole DQN run still reaches 475, every restart counted.
ddsrl_pytest(fleet_chaos fleet/test_chaos.py "" 630 DOMAIN 124)

# ddsrl report on real run folders (tests/report/test_report.py), in Chromium when installed.
foreach(case points_are_the_csv_values png_export seeds_median_and_range bad_run_folders in_headless_chromium)
  ddsrl_pytest(report_${case} report/test_report.py "test_${case}" 270)
endforeach()

# ddsrl top under tmux against a running fleet, and the installed ddsrl (cmake --install, cpack)
# running the default fleet with the build and source trees hidden.
ddsrl_pytest(fleet_top fleet/test_top.py "" 230 DOMAIN 115)
ddsrl_pytest(fleet_ended_listeners fleet/test_fleet.py "test_a_run_ending_leaves_a_live_runs_ports" 270 DOMAIN 182)
ddsrl_pytest(fleet_learn-ppo-sde fleet/test_fleet.py "test_learn_ppo_sde" 330 DOMAIN 183)
ddsrl_pytest(install fleet/test_install.py "" 310 DOMAIN 180)

# DDS Security (tests/fleet/test_security.py): a secured fleet against impostors on its domain,
# credentials refused at start, `ddsrl security init` on hostile folders.
ddsrl_pytest(fleet_security_learns fleet/test_security.py "test_secured_fleet_learns" 270 DOMAIN 200)
ddsrl_pytest(fleet_security_impostors fleet/test_security.py "test_impostors" 480 DOMAIN 203)
ddsrl_pytest(fleet_security_handshake_stall fleet/test_security.py "test_handshake_stall" 270 DOMAIN 204)
ddsrl_pytest(fleet_security_top_rejoins fleet/test_security.py "test_top_joins_again_after_a_stalled_handshake" 270
             DOMAIN 206)
ddsrl_pytest(fleet_security_shards fleet/test_security.py "test_secured_shards" 270 DOMAIN 169)
# fleet_security_impostors ran on demand only (label known_stall) until 2026-12-22, when the
# causes of its two failures caught (README "Security") were fixed or worked around.
ddsrl_pytest(security_refused fleet/test_security.py "test_refused_at_start" 230 DOMAIN 201)
ddsrl_pytest(security_init fleet/test_security.py "test_init_hostile" 150 DOMAIN 202)

# Every pytest test has its entry: a test added to one of the files but not above fails here,
# at configure time, rather than never running (configure runs again when the files change).
file(GLOB _pytest_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fleet/*.py ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.py
     ${CMAKE_CURRENT_SOURCE_DIR}/arch/*.py ${CMAKE_CURRENT_SOURCE_DIR}/report/*.py
     ${CMAKE_CURRENT_SOURCE_DIR}/conftest.py ${CMAKE_CURRENT_SOURCE_DIR}/pytest.ini)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_pytest_files})
execute_process(COMMAND ${CMAKE_COMMAND} -E env PYTHONDONTWRITEBYTECODE=1
                        ${DDSRL_PYTEST_PYTHON} -m pytest --collect-only -q -p no:cacheprovider
                        ${CMAKE_CURRENT_SOURCE_DIR}/fleet ${CMAKE_CURRENT_SOURCE_DIR}/cli ${CMAKE_CURRENT_SOURCE_DIR}/arch
                        ${CMAKE_CURRENT_SOURCE_DIR}/report
                RESULT_VARIABLE _collect_status OUTPUT_VARIABLE _collected ERROR_VARIABLE _collect_error)
if(NOT _collect_status EQUAL 0)
  # Their ctest entries fail and say why; the build itself need not stop for a test's typo.
  message(WARNING "pytest could not collect tests/fleet and tests/cli:\n${_collected}${_collect_error}")
endif()
get_property(_registered DIRECTORY PROPERTY DDSRL_PYTEST_NODES)
string(REPLACE "\n" ";" _collected "${_collected}")
set(_unregistered)
foreach(_node IN LISTS _collected)
  if(NOT _node MATCHES "::")
    continue()
  endif()
  string(REGEX REPLACE "::.*" "" _file "${_node}")
  # A registered test function runs all of its parameters (no [id]: pytest runs every one).
  string(REGEX REPLACE "\\[.*" "" _function "${_node}")
  if(NOT _node IN_LIST _registered AND NOT _file IN_LIST _registered AND NOT _function IN_LIST _registered)
    list(APPEND _unregistered "${_node}")
  endif()
endforeach()
if(_unregistered)
  message(FATAL_ERROR "pytest tests with no ctest entry (add them with ddsrl_pytest() in tests/CMakeLists.txt): "
                      "${_unregistered}")
endif()

# A misbehaving publisher against a real `ddsrl replay` process.
ddsrl_test(malformed_experience_test SOURCES fleet/malformed_experience_test.cpp LIBS ddsrl_launcher)
# The launcher's view of the run against hostile Status streams.
ddsrl_test(fleet_status_test SOURCES launcher/fleet_status_test.cpp LIBS ddsrl_launcher)
ddsrl_test(stop_rule_test SOURCES launcher/stop_rule_test.cpp LIBS ddsrl_launcher)
ddsrl_test(run_registry_test SOURCES launcher/run_registry_test.cpp LIBS ddsrl_launcher)
target_compile_definitions(stop_rule_test PRIVATE DDSRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_definitions(malformed_experience_test PRIVATE DDSRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           DDSRL_BINARY="$<TARGET_FILE:ddsrl>")
add_dependencies(malformed_experience_test ddsrl)
# A dead learner's waiting request against a real replay process and the launcher's Roster.
ddsrl_test(replay_requests_test SOURCES fleet/replay_requests_test.cpp LIBS ddsrl_launcher)
target_compile_definitions(replay_requests_test PRIVATE DDSRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           DDSRL_BINARY="$<TARGET_FILE:ddsrl>")
add_dependencies(replay_requests_test ddsrl)
# A real learner with two replay shards played by the test process (batches in parts, refusals,
# a shard's restart), and a real replay as one shard of two.
ddsrl_test(learner_group_test SOURCES fleet/learner_group_test.cpp LIBS ddsrl_learner_node)
target_compile_definitions(learner_group_test PRIVATE DDSRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
ddsrl_test(sharded_learner_test SOURCES fleet/sharded_learner_test.cpp LIBS ddsrl_launcher)
target_compile_definitions(sharded_learner_test PRIVATE DDSRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           DDSRL_BINARY="$<TARGET_FILE:ddsrl>")
add_dependencies(sharded_learner_test ddsrl)

# A replay service in the test process serving two data-parallel learners (fleet.learners):
# replies on each learner's own topic, on-policy rollouts by actor, snapshots across learner
# counts. Domains 207-212.
ddsrl_test(replay_learners_test SOURCES fleet/replay_learners_test.cpp LIBS ddsrl_replay_service)
target_compile_definitions(replay_learners_test PRIVATE DDSRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# ddsrl report's parts, ddsrl top's model and screen, the run folder and progress line.
ddsrl_test(report_test SOURCES report/report_test.cpp LIBS ddsrl_report)
ddsrl_test(fleet_view_test SOURCES monitor/fleet_view_test.cpp LIBS ddsrl_monitor)
ddsrl_test(run_folder_test SOURCES experiment/run_folder_test.cpp LIBS ddsrl_experiment)
ddsrl_test(roles_test SOURCES experiment/roles_test.cpp LIBS ddsrl_experiment)
target_compile_definitions(roles_test PRIVATE DDSRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
