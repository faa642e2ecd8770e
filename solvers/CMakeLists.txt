# keel_solvers: the NLP interface (problem.hpp) and the solver backends behind keel::Solver
# (solver.hpp). Nothing of keel but keel_base: the backends see only keel::Problem.
# Ipopt 3.11 (pkg-config `ipopt`), NLopt 2.7 (C API), Ceres 2.1 (GradientProblemSolver), each
# optional (KEEL_WITH_IPOPT, KEEL_WITH_NLOPT, KEEL_WITH_CERES): a backend left out is neither
# compiled nor linked, and the registry (registry.cpp, the only file that knows) lists none of
# its names.
file(GLOB KEEL_SOLVERS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(keel_solvers)
target_link_libraries(keel_solvers PUBLIC keel_base Eigen3::Eigen PRIVATE keel_warnings)
set(keel_backend_definitions "")
foreach(backend ipopt nlopt ceres)
  string(TOUPPER ${backend} BACKEND)
  if(KEEL_WITH_${BACKEND})
    list(APPEND keel_backend_definitions KEEL_WITH_${BACKEND}=1)
  else()
    list(REMOVE_ITEM KEEL_SOLVERS_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/${backend}_solver.cpp)
    list(APPEND keel_backend_definitions KEEL_WITH_${BACKEND}=0)
  endif()
endforeach()
target_sources(keel_solvers PRIVATE ${KEEL_SOLVERS_SOURCES})
# Only registry.cpp sees the switches, so the other units compile the same in every build.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/registry.cpp PROPERTIES
                            COMPILE_DEFINITIONS "${keel_backend_definitions}")
if(KEEL_WITH_NLOPT)
  find_package(NLopt 2.7 REQUIRED CONFIG)
  target_link_libraries(keel_solvers PRIVATE NLopt::nlopt)
endif()
if(KEEL_WITH_CERES)
  find_package(Ceres 2.1 REQUIRED CONFIG)
  keel_generic_blas(Ceres::ceres)  # cmake/blas.cmake
  target_link_libraries(keel_solvers PRIVATE Ceres::ceres)
endif()
if(KEEL_WITH_IPOPT)
  pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
  target_link_libraries(keel_solvers PRIVATE PkgConfig::IPOPT)
endif()
keel_unity_build(keel_solvers 12)
