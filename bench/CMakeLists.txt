# Benchmarks: `make bench` builds and runs them. Each prints ratios against a
# baseline measured in the same run.
find_package(TinyGLTF CONFIG REQUIRED)
add_executable(bench_load bench_load.cpp)
target_link_libraries(bench_load PRIVATE lucent::baker TinyGLTF::TinyGLTF)
add_custom_target(run-bench
  COMMAND bench_load "${PROJECT_SOURCE_DIR}/samples" 9
  DEPENDS bench_load
  WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
  USES_TERMINAL
  COMMENT "Running benchmarks")
