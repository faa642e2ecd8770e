# keel_synthesis: the LTI kernel (state space, transfer functions, realizations,
# discretization, Lyapunov/Riccati, fragility). Depends on Eigen, LAPACK(E) and Boost headers,
# and on GMP (gmp + gmpxx, exact rational arithmetic of exact_stability.cpp; private: no public
# header includes it), on KLU (SuiteSparse: complex sparse LU of sparse_loop.cpp and sparse_spectrum.cpp) and on the
# header-only Spectra (Arnoldi), both private.
pkg_check_modules(GMP REQUIRED IMPORTED_TARGET gmp gmpxx)
file(GLOB KEEL_SYNTHESIS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(keel_synthesis ${KEEL_SYNTHESIS_SOURCES})
find_path(KEEL_KLU_INCLUDE_DIR klu.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(KEEL_KLU_LIBRARY klu REQUIRED)
find_path(KEEL_SPECTRA_INCLUDE_DIR Spectra/GenEigsSolver.h REQUIRED)
target_include_directories(keel_synthesis SYSTEM PRIVATE ${KEEL_KLU_INCLUDE_DIR}
                           ${KEEL_SPECTRA_INCLUDE_DIR})
target_link_libraries(keel_synthesis
  PUBLIC keel_base Eigen3::Eigen
  PRIVATE keel_warnings Boost::headers PkgConfig::LAPACKE LAPACK::LAPACK PkgConfig::GMP
          ${KEEL_KLU_LIBRARY})
# Six files per unit at most (cmake/unity.cmake). The Eigen instances are the two largest units
# and stay apart; svd.cpp defines LAPACKE's complex types before including lapacke.h, which the
# other files include with the defaults.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/eigen_instances_real.cpp
                            ${CMAKE_CURRENT_SOURCE_DIR}/eigen_instances_complex.cpp
                            ${CMAKE_CURRENT_SOURCE_DIR}/svd.cpp
                            PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
keel_unity_build(keel_synthesis 12)
