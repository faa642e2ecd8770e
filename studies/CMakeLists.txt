# keel_studies: the studies of a loop (analyze, realize, finite precision and word lengths,
# implementation responses, delay, Nyquist and circle, certify, LQR tuning, the quadrotor
# envelope) and the report files they write. The keel command (cli/) and the benchmark library
# (benchmarks/) call them.
file(GLOB KEEL_STUDIES_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(keel_studies ${KEEL_STUDIES_SOURCES})
target_link_libraries(keel_studies PUBLIC keel_models keel_problems keel_solvers
                                          nlohmann_json::nlohmann_json
                                   PRIVATE keel_warnings)
keel_unity_build(keel_studies 12)
