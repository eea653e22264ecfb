# Host-only programs: benchmarks (later: model converter, trainer, demo maker).
if(MOODCAM_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_executable(moodcam-bench bench/moodcam_bench.cpp bench/convert_bench.cpp bench/io_bench.cpp)
  target_link_libraries(moodcam-bench PRIVATE moodcam_firmware benchmark::benchmark)
endif()
