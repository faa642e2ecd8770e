# keel_solvers: the NLP interface (problem.hpp) and the solver backends behind keel::Solver
# (solver.hpp). Nothing of keel but keel_base: the backends see only keel::Problem.
# Ipopt 3.11 (pkg-config `ipopt`), NLopt 2.7 (C API), Ceres 2.1 (GradientProblemSolver).
find_package(NLopt 2.7 REQUIRED CONFIG)
find_package(Ceres 2.1 REQUIRED CONFIG)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)

file(GLOB KEEL_SOLVERS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(keel_solvers ${KEEL_SOLVERS_SOURCES})
target_link_libraries(keel_solvers
  PUBLIC keel_base Eigen3::Eigen
  PRIVATE keel_warnings PkgConfig::IPOPT NLopt::nlopt Ceres::ceres)
