find_package(benchmark REQUIRED)

# One program per subject; numbers and the command that reproduces them: docs/PERFORMANCE.md.
function(tjc_add_benchmark name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE benchmark::benchmark tjc_warnings ${ARGN})
endfunction()

tjc_add_benchmark(bench_control_step tjc_control)
if(TARGET tjc_sim_hal)
  tjc_add_benchmark(bench_plant tjc_sim_hal)
endif()
if(TARGET tjc_sil)
  tjc_add_benchmark(bench_sil tjc_sil)
endif()
if(TARGET tjc_commission)
  # A plain program, not a Google Benchmark: it prints the commissioning table.
  add_executable(commission_set commission_set.cpp)
  target_link_libraries(commission_set PRIVATE tjc_commission tjc_warnings)
endif()
