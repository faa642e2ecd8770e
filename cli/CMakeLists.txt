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
