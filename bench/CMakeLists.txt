# bench: the probe's host benchmarks (Google Benchmark). Built only when the
# benchmark package is found; not registered with ctest (a benchmark is not a
# test). scripts/bench.sh builds and runs it and writes build/bench/.
find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(bench_probe bench_probe.cpp)
  probe_target(bench_probe)
  target_link_libraries(bench_probe PRIVATE probe_eval_core probe_sim_core probe_fw_host fusion anfis_models comms_rs485
                                            benchmark::benchmark)
else()
  message(STATUS "bench: Google Benchmark not found, bench_probe not built")
endif()
