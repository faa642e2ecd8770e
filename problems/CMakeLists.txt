# keel_problems: the NLP problems (solvers/problem.hpp) that keel poses on the synthesis kernel.
file(GLOB KEEL_PROBLEMS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(keel_problems ${KEEL_PROBLEMS_SOURCES})
target_link_libraries(keel_problems PUBLIC keel_synthesis keel_solvers PRIVATE keel_warnings)
keel_unity_build(keel_problems 12)
