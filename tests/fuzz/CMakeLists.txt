# Fuzz targets. With LUCENT_BUILD_FUZZ (clang) they are libFuzzer binaries
# (build-fuzz/bin/fuzz_<name> CORPUS_DIR); otherwise they get the replay main
# and CTest runs each over its committed inputs.
set(LUCENT_FUZZ_CORPUS "${PROJECT_SOURCE_DIR}/tests/data/bad" "${PROJECT_SOURCE_DIR}/samples")

# lucent_fuzz_target(NAME SOURCE LIBRARY TIMEOUT INPUT...): fuzz_NAME from
# SOURCE linked with LIBRARY, and its replay test fuzz_replay.NAME over the
# INPUT files and directories, within TIMEOUT seconds.
function(lucent_fuzz_target name source library timeout)
  if(LUCENT_BUILD_FUZZ)
    add_executable(fuzz_${name} ${source})
    target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  else()
    add_executable(fuzz_${name} ${source} replay_main.cpp)
    add_test(NAME fuzz_replay.${name} COMMAND fuzz_${name} ${ARGN})
    set_tests_properties(fuzz_replay.${name} PROPERTIES TIMEOUT ${timeout})
  endif()
  target_link_libraries(fuzz_${name} PRIVATE ${library})
endfunction()

# One target per input format.
foreach(fmt glb gltf obj ply stl off)
  lucent_fuzz_target(${fmt} fuzz_load.cpp lucent::baker 120 ${LUCENT_FUZZ_CORPUS})
  target_compile_definitions(fuzz_${fmt} PRIVATE LUCENT_FUZZ_FORMAT="${fmt}")
endforeach()

# The grid and cells stages on small generated soups. corpus_cells: inputs
# libFuzzer found (kept small), plus the shared corpus.
lucent_fuzz_target(cells fuzz_cells.cpp lucent::baker 120 "${CMAKE_CURRENT_SOURCE_DIR}/corpus_cells"
                   ${LUCENT_FUZZ_CORPUS})

# The runtime's .tlut reader, over the conformance vectors and corpus_tlut.
lucent_fuzz_target(tlut fuzz_tlut.cpp lucent::runtime 120 "${PROJECT_SOURCE_DIR}/tests/conformance/vectors"
                   "${CMAKE_CURRENT_SOURCE_DIR}/corpus_tlut")

# The exact chord engine against the CGAL reference engine, on small
# generated solids. corpus_chords: hand-made seeds, every input a campaign
# found failing (found_*, docs/chords.md), and 40 of a campaign's corpus.
lucent_fuzz_target(chords fuzz_chords.cpp lucent::baker 300 "${CMAKE_CURRENT_SOURCE_DIR}/corpus_chords")
