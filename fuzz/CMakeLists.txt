# Fuzz targets (docs/hardening.md). Each target_<name>.cpp defines LLVMFuzzerTestOneInput.
#  - keel_replay_<name>: runs the target once per file, no libFuzzer (any compiler); ctest runs
#    it on the committed seed corpus and on regressions/<name>/ (inputs of past findings).
#  - keel_fuzz_<name> (KEEL_BUILD_FUZZERS=ON, clang): the libFuzzer binary that
#    scripts/sanitize.sh runs for a fixed time.
set(KEEL_FUZZ_TARGETS case_file fragility)
set(KEEL_FUZZ_LIBS_case_file keel_problems keel_solvers keel_synthesis)
set(KEEL_FUZZ_LIBS_fragility keel_problems keel_synthesis)
# Extra seed directories (committed elsewhere in the tree) per target.
set(KEEL_FUZZ_SEEDS_case_file ${PROJECT_SOURCE_DIR}/problems/cases ${PROJECT_SOURCE_DIR}/tests/cases/bad)
set(KEEL_FUZZ_SEEDS_fragility)

foreach(name IN LISTS KEEL_FUZZ_TARGETS)
  set(seeds ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name} ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name}
            ${KEEL_FUZZ_SEEDS_${name}})
  if(KEEL_BUILD_TESTS)
    add_executable(keel_replay_${name} fuzz_${name}.cpp replay_main.cpp)
    target_link_libraries(keel_replay_${name} PRIVATE ${KEEL_FUZZ_LIBS_${name}} keel_warnings)
    add_test(NAME fuzz.${name}.replay COMMAND keel_replay_${name} ${seeds})
  endif()
  if(KEEL_BUILD_FUZZERS)
    add_executable(keel_fuzz_${name} fuzz_${name}.cpp)
    target_link_libraries(keel_fuzz_${name} PRIVATE ${KEEL_FUZZ_LIBS_${name}} keel_warnings)
    target_link_options(keel_fuzz_${name} PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()
