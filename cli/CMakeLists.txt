# keel_cli: report builders used by the `keel` command; the executable itself is main.cpp.
add_library(keel_cli report.cpp analyze.cpp realize.cpp quadrotor.cpp)
target_link_libraries(keel_cli PUBLIC keel_models keel_problems keel_solvers
                                      nlohmann_json::nlohmann_json
                               PRIVATE keel_synthesis keel_warnings)

add_executable(keel main.cpp)
target_link_libraries(keel PRIVATE keel_cli CLI11::CLI11 keel_warnings)
