# Benchmarks. micro/: Google Benchmark timings of kernel operations (keel_bench_kernel) and of
# the sparse path against the dense one on the large loops (keel_bench_large).
# The suite runner and reports (keel_benchmarks library) land here with the benchmark issue.
if(KEEL_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(keel_bench_kernel micro/bench_kernel.cpp)
  target_link_libraries(keel_bench_kernel PRIVATE keel_synthesis keel_models keel_problems benchmark::benchmark
                                                  keel_warnings)
  add_executable(keel_bench_large micro/bench_large.cpp)
  target_link_libraries(keel_bench_large PRIVATE keel_synthesis keel_models keel_problems benchmark::benchmark
                                                 keel_warnings)
endif()
