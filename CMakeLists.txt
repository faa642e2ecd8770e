cmake_minimum_required(VERSION 3.25)
project(keel VERSION 0.1.0 DESCRIPTION "Non-fragile controller synthesis" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

# Line tables only (-g1) in the default RelWithDebInfo build: enough for backtraces and sanitizer
# reports, and full -g made the build a third slower (docs/build.md). Only CMake's untouched default
# is replaced; flags a user sets are kept.
foreach(lang C CXX)
  if(CMAKE_${lang}_FLAGS_RELWITHDEBINFO STREQUAL "-O2 -g -DNDEBUG")
    set(CMAKE_${lang}_FLAGS_RELWITHDEBINFO "-O2 -g1 -DNDEBUG" CACHE STRING
        "Flags used by the compiler during RelWithDebInfo builds." FORCE)
  endif()
endforeach()

option(KEEL_WERROR "Treat warnings in keel's own code as errors" ON)
option(KEEL_BUILD_TESTS "Build the test suite" ON)
option(KEEL_BUILD_BENCHMARKS "Build the Google Benchmark targets" ON)
option(KEEL_BUILD_FUZZERS "Build the libFuzzer targets in fuzz/ (clang only)" OFF)
option(KEEL_WITH_IPOPT "The Ipopt solver backend (solvers/ipopt_solver.hpp)" ON)
option(KEEL_WITH_NLOPT "The NLopt solver backends (solvers/nlopt_solver.hpp)" ON)
option(KEEL_WITH_CERES "The Ceres solver backends (solvers/ceres_solver.hpp)" ON)
option(KEEL_WITH_MPI "keel bench distributed over MPI ranks (Open MPI; benchmarks/bench_mpi.hpp)" OFF)
option(KEEL_WITH_PYTHON "The Python module (python/, docs/python.md; needs pybind11-dev)" OFF)
set(KEEL_SANITIZE "" CACHE STRING
    "Sanitizers for every target, as for -fsanitize= (e.g. address,undefined); empty for none")
set(KEEL_SANITIZE_PRODUCT "" CACHE STRING
    "Further sanitizers for keel's own code but not the test code (e.g. undefined); empty for none")

# Sanitized builds (scripts/sanitize.sh), third-party code linked as is. Any sanitizer report
# aborts the process (no recovery), so a finding fails its test. KEEL_SANITIZE instruments every
# target; KEEL_SANITIZE_PRODUCT and the fuzzers' coverage instrumentation only keel's libraries,
# the keel executable and the fuzz targets: tests/CMakeLists.txt compiles the test code with
# KEEL_SANITIZE alone (docs/hardening.md).
# The test code itself at -O1 in the optimized builds (the library code it calls keeps -O2): its
# own work is small next to the library's, ctest took the same time summed (271.6 s against
# 270.6 s), and the test units compiled in 345 s instead of about 400 s (docs/build.md).
set(KEEL_TEST_COMPILE_OPTIONS $<$<CONFIG:RelWithDebInfo,Release>:-O1>)
if(KEEL_SANITIZE OR KEEL_SANITIZE_PRODUCT)
  string(JOIN "," keel_sanitize_all ${KEEL_SANITIZE} ${KEEL_SANITIZE_PRODUCT})
  add_compile_options(-fsanitize=${keel_sanitize_all} -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${keel_sanitize_all})
  if(keel_sanitize_all MATCHES "undefined" AND CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    # UBSan for keel's code, not the third-party headers (cmake/ubsan-ignorelist.txt). The list
    # is copied into the build folder and named relative to it where the compiles run there
    # (Ninja), so that ccache, which hashes the option as written and the file's content, hits
    # from a clone in another folder. The older spelling -fsanitize-blacklist is the one ccache
    # 4.7 knows as an input file (it does not hash -fsanitize-ignorelist's file).
    configure_file(cmake/ubsan-ignorelist.txt ubsan-ignorelist.txt COPYONLY)
    if(CMAKE_GENERATOR MATCHES "Ninja")
      add_compile_options(-fsanitize-blacklist=ubsan-ignorelist.txt)
    else()
      add_compile_options(-fsanitize-blacklist=${CMAKE_BINARY_DIR}/ubsan-ignorelist.txt)
    endif()
  endif()
  if(KEEL_SANITIZE)
    list(APPEND KEEL_TEST_COMPILE_OPTIONS -fsanitize=${KEEL_SANITIZE} -fno-sanitize-recover=all
         -fno-omit-frame-pointer)
  endif()
endif()
if(KEEL_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "KEEL_BUILD_FUZZERS needs clang (libFuzzer): configure with CXX=clang++")
  endif()
  # Coverage instrumentation of keel's own code, so that the fuzzers are guided by it.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# Only the shared libraries a binary uses become its dependencies (what Debian's GCC does by
# default; clang does not). Besides smaller binaries this keeps libmpi ahead of the sequential
# MUMPS that Ipopt links: libdmumps_seq defines stub MPI functions (MPI_Comm_rank always 0), and
# listed first it made every rank of `mpirun keel bench` rank 0 (benchmarks/bench_mpi.cpp checks this).
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  add_link_options(LINKER:--as-needed)
endif()

# Warning flags for keel's own targets only (third-party headers come in as SYSTEM).
add_library(keel_warnings INTERFACE)
target_compile_options(keel_warnings INTERFACE -Wall -Wextra -Wpedantic $<$<BOOL:${KEEL_WERROR}>:-Werror>)

# Dependencies: all from Debian packages (scripts/install-deps.sh).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
# BLAS and LAPACK through the generic names (libblas.so.3, liblapack.so.3): Debian's alternatives
# (update-alternatives) then decide at run time which implementation is loaded: OpenBLAS when
# libopenblas0-pthread is installed (scripts/install-deps.sh installs it), ATLAS or the reference
# BLAS otherwise, and LD_LIBRARY_PATH can pick another one for a comparison
# (scripts/bench-blas.sh). Without this, FindBLAS prefers ATLAS and links libatlas itself.
if(NOT DEFINED BLA_VENDOR)
  set(BLA_VENDOR Generic)
endif()
find_package(LAPACK REQUIRED)
include(cmake/blas.cmake)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LAPACKE REQUIRED IMPORTED_TARGET lapacke)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Boost 1.74 REQUIRED)  # header-only parts: Boost.Math (Brent minimization)
if(KEEL_WITH_MPI)
  find_package(MPI REQUIRED COMPONENTS C)  # libopenmpi-dev
endif()

# Every source folder is one library; arrows as in docs/design.md:
#   cli -> benchmarks -> studies -> {models, problems}; problems -> {synthesis, solvers};
#   models -> synthesis; everything -> base.
# solvers/ (the NLP interface and the backends) uses nothing else of keel.
if(KEEL_WITH_PYTHON)
  # keel's static libraries are linked into the Python module, a shared object.
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

include(cmake/unity.cmake)
add_subdirectory(base)
add_subdirectory(synthesis)
add_subdirectory(models)
add_subdirectory(solvers)
add_subdirectory(problems)
add_subdirectory(studies)
add_subdirectory(benchmarks)
add_subdirectory(cli)
if(KEEL_WITH_PYTHON)
  add_subdirectory(python)
endif()

# cmake --install: headers under include/keel/<folder>/, the libraries, the keel command and
# keelConfig.cmake with keel:: targets (cmake/keelConfig.cmake.in; examples/consumer uses them).
include(cmake/install.cmake)

if(KEEL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
# Fuzz targets: corpus/regression replay tests in every test build, libFuzzer binaries with
# KEEL_BUILD_FUZZERS.
add_subdirectory(fuzz)
