# Benchmarks (Google Benchmark). Figures go to BENCHMARKS.md; never timed assertions in tests.
find_package(benchmark 1.7 REQUIRED)
file(GLOB _benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(_b ${_benches})
  get_filename_component(_name ${_b} NAME_WE)
  add_executable(${_name} ${_b})
  target_link_libraries(${_name} PRIVATE magcal_fit magcal_emu magcal_io magcal_heading benchmark::benchmark_main)
endforeach()
target_link_libraries(bench_heading_pipeline PRIVATE magcald_core)   # the daemon's per-cycle heading work

# A figure-printing program (not Google Benchmark): the accuracy table of BENCHMARKS.md.
add_executable(accuracy_table accuracy_table.cpp)
target_link_libraries(accuracy_table PRIVATE magcal_fit magcal_emu magcal_heading magcal_warnings)
