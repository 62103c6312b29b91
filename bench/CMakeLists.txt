# Benchmarks: `make bench` builds and runs them. Each prints ratios against a
# baseline measured in the same run.
find_package(TinyGLTF CONFIG REQUIRED)
add_executable(bench_load bench_load.cpp)
target_link_libraries(bench_load PRIVATE lucent::baker TinyGLTF::TinyGLTF)
# bench_cells: lucent's Grid and Cells against CGAL's Side_of_triangle_mesh.
find_package(CGAL CONFIG REQUIRED)
add_executable(bench_cells bench_cells.cpp)
target_link_libraries(bench_cells PRIVATE lucent::baker CGAL::CGAL)
target_compile_options(bench_cells PRIVATE -Wall -Wextra)
# bench_lut: the LUT codec against zstd -19 and libdeflate level 12.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(DEFLATE REQUIRED IMPORTED_TARGET libdeflate)
find_package(TBB CONFIG REQUIRED)
add_executable(bench_lut bench_lut.cpp)
target_link_libraries(bench_lut PRIVATE lucent::baker PkgConfig::ZSTD PkgConfig::DEFLATE TBB::tbb)
target_compile_options(bench_lut PRIVATE -Wall -Wextra)
# bench_chords: the exact engine against a plain Embree loop and the CGAL reference.
find_package(embree 3 CONFIG REQUIRED)
add_executable(bench_chords bench_chords.cpp)
target_link_libraries(bench_chords PRIVATE lucent::baker embree TBB::tbb)
target_compile_options(bench_chords PRIVATE -Wall -Wextra)
# bench_render: frame times of the reference shaders against TSM.
add_executable(bench_render bench_render.cpp)
target_link_libraries(bench_render PRIVATE lucent::baker)
target_compile_options(bench_render PRIVATE -Wall -Wextra)
add_custom_target(run-bench
  COMMAND bench_load "${PROJECT_SOURCE_DIR}/samples" 9
  COMMAND bench_cells "${PROJECT_SOURCE_DIR}/samples" "${PROJECT_BINARY_DIR}/cgal-data" 3
  COMMAND bench_lut "${PROJECT_SOURCE_DIR}/samples" 3
  COMMAND bench_chords "${PROJECT_SOURCE_DIR}/samples" 3
  COMMAND bench_render "${PROJECT_SOURCE_DIR}/samples" "${PROJECT_BINARY_DIR}" 3 15
  DEPENDS bench_load bench_cells bench_lut bench_chords bench_render
  WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
  USES_TERMINAL
  COMMENT "Running benchmarks")
