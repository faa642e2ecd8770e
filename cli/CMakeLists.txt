# keel_cli: report builders used by the `keel` command (every .cpp here except main.cpp); the
# executable itself is main.cpp.
file(GLOB KEEL_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM KEEL_CLI_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(keel_cli ${KEEL_CLI_SOURCES})
target_link_libraries(keel_cli PUBLIC keel_models keel_problems keel_solvers
                                      nlohmann_json::nlohmann_json
                               PRIVATE keel_synthesis keel_warnings)

add_executable(keel main.cpp)
target_link_libraries(keel PRIVATE keel_cli CLI11::CLI11 keel_warnings)

# The commit and version recorded in benchmark results (at configure time; "unknown" outside git).
execute_process(COMMAND git rev-parse --short HEAD WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE KEEL_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET RESULT_VARIABLE keel_git_result)
if(NOT keel_git_result EQUAL 0 OR KEEL_GIT_COMMIT STREQUAL "")
  set(KEEL_GIT_COMMIT "unknown")
endif()
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/bench_suite.cpp PROPERTIES
  COMPILE_DEFINITIONS "KEEL_GIT_COMMIT=\"${KEEL_GIT_COMMIT}\";KEEL_VERSION=\"${PROJECT_VERSION}\"")
