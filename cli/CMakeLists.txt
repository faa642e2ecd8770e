# keel_cli: the command line as a function (app.cpp, cli/app.hpp): argument parsing and dispatch
# to the studies (studies/) and the benchmark library (benchmarks/). The executable is main.cpp.
add_library(keel_cli ${CMAKE_CURRENT_SOURCE_DIR}/app.cpp)
target_link_libraries(keel_cli PUBLIC keel_benchmarks keel_studies
                               PRIVATE CLI11::CLI11 keel_warnings)

# An executable that runs the keel command line (keel::cli::run): keel itself, or a program that
# registers solvers of its own first (tests/toy/). With MPI, libmpi comes first among its shared
# libraries: Ipopt's sequential MUMPS (libdmumps_seq) defines stub MPI functions, and ahead of
# libmpi its MPI_Comm_rank (always 0) made every rank of `mpirun keel bench` rank 0 (BenchMpi
# refuses to start then).
function(keel_add_command_executable target)
  add_executable(${target} ${ARGN})
  if(KEEL_WITH_MPI)
    target_link_libraries(${target} PRIVATE MPI::MPI_C)
  endif()
  target_link_libraries(${target} PRIVATE keel_cli keel_warnings)
endfunction()
keel_add_command_executable(keel main.cpp)
