# keel_synthesis: the LTI kernel (state space, transfer functions, realizations,
# discretization, Lyapunov/Riccati, fragility). Depends on Eigen, LAPACK(E) and Boost headers,
# and on GMP (gmp + gmpxx, exact rational arithmetic of exact_stability.cpp; private: no public
# header includes it).
pkg_check_modules(GMP REQUIRED IMPORTED_TARGET gmp gmpxx)
file(GLOB KEEL_SYNTHESIS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(keel_synthesis ${KEEL_SYNTHESIS_SOURCES})
target_include_directories(keel_synthesis PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(keel_synthesis
  PUBLIC Eigen3::Eigen
  PRIVATE keel_warnings Boost::headers PkgConfig::LAPACKE LAPACK::LAPACK PkgConfig::GMP)
