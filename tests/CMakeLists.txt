# One GoogleTest executable per source folder (tests/ mirrors the source layout).
find_package(GTest REQUIRED)
include(GoogleTest)
# Per-test time limit: sanitized builds run the Eigen-heavy tests 5-20x slower (the slowest,
# RealStabilityRadius.Uh60LoopsAgreeWithFullScanAndFineGrid, takes 150-180 s under ASan + UBSan).
if(KEEL_SANITIZE OR KEEL_BUILD_FUZZERS)
  set(KEEL_TEST_TIMEOUT 1200)
else()
  set(KEEL_TEST_TIMEOUT 300)
endif()

function(keel_add_test_folder folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  if(NOT sources)
    return()
  endif()
  set(target keel_${folder}_tests)
  add_executable(${target} ${sources})
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${target} PRIVATE ${ARGN} nlohmann_json::nlohmann_json GTest::gtest_main
                                          keel_warnings)
  target_compile_definitions(${target} PRIVATE
    KEEL_FIXTURE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fixtures")
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT ${KEEL_TEST_TIMEOUT})
endfunction()

keel_add_test_folder(synthesis keel_synthesis keel_models)
keel_add_test_folder(models keel_models)
keel_add_test_folder(problems keel_problems keel_models)
# test_case_file checks solver names against the registry and reads problems/cases, tests/cases.
target_link_libraries(keel_problems_tests PRIVATE keel_solvers)
target_compile_definitions(keel_problems_tests PRIVATE KEEL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
keel_add_test_folder(solvers keel_solvers)
keel_add_test_folder(cli keel_cli keel_synthesis)
target_compile_definitions(keel_cli_tests PRIVATE KEEL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# End-to-end run of the keel executable.
add_test(NAME cli.smoke COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_smoke.sh $<TARGET_FILE:keel>)
add_test(NAME cli.case_files COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/case_files.sh
         $<TARGET_FILE:keel> ${PROJECT_SOURCE_DIR})
# keel bench interrupted by SIGINT and SIGKILL, resumed from its results cache (issue 8).
add_test(NAME cli.bench_interrupt COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/bench_interrupt.sh
         $<TARGET_FILE:keel>)
set_tests_properties(cli.bench_interrupt PROPERTIES TIMEOUT ${KEEL_TEST_TIMEOUT})
# mpirun -np 2 keel bench: the same report as one process, with the results cache (issue 10).
if(KEEL_WITH_MPI)
  add_test(NAME cli.bench_mpi COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/bench_mpi.sh
           $<TARGET_FILE:keel> ${MPIEXEC_EXECUTABLE})
  set_tests_properties(cli.bench_mpi PROPERTIES TIMEOUT ${KEEL_TEST_TIMEOUT})
endif()
