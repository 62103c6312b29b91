# One fuzz target per input format. With LUCENT_BUILD_FUZZ (clang) they are
# libFuzzer binaries (build-fuzz/bin/fuzz_<fmt> CORPUS_DIR); otherwise they get
# the replay main and CTest runs them over the committed inputs.
set(LUCENT_FUZZ_CORPUS "${PROJECT_SOURCE_DIR}/tests/data/bad" "${PROJECT_SOURCE_DIR}/samples")
foreach(fmt glb gltf obj ply stl off)
  if(LUCENT_BUILD_FUZZ)
    add_executable(fuzz_${fmt} fuzz_load.cpp)
    target_compile_options(fuzz_${fmt} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(fuzz_${fmt} PRIVATE -fsanitize=fuzzer,address,undefined)
  else()
    add_executable(fuzz_${fmt} fuzz_load.cpp replay_main.cpp)
  endif()
  target_compile_definitions(fuzz_${fmt} PRIVATE LUCENT_FUZZ_FORMAT="${fmt}")
  target_link_libraries(fuzz_${fmt} PRIVATE lucent::baker)
  if(NOT LUCENT_BUILD_FUZZ)
    add_test(NAME fuzz_replay.${fmt} COMMAND fuzz_${fmt} ${LUCENT_FUZZ_CORPUS})
    set_tests_properties(fuzz_replay.${fmt} PROPERTIES TIMEOUT 120)
  endif()
endforeach()

# The grid and cells stages on small generated soups.
if(LUCENT_BUILD_FUZZ)
  add_executable(fuzz_cells fuzz_cells.cpp)
  target_compile_options(fuzz_cells PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_cells PRIVATE -fsanitize=fuzzer,address,undefined)
else()
  add_executable(fuzz_cells fuzz_cells.cpp replay_main.cpp)
  # corpus_cells: inputs libFuzzer found (kept small), plus the shared corpus.
  add_test(NAME fuzz_replay.cells COMMAND fuzz_cells "${CMAKE_CURRENT_SOURCE_DIR}/corpus_cells" ${LUCENT_FUZZ_CORPUS})
  set_tests_properties(fuzz_replay.cells PROPERTIES TIMEOUT 120)
endif()
target_link_libraries(fuzz_cells PRIVATE lucent::baker)

# The runtime's .tlut reader, over the conformance vectors and corpus_tlut.
if(LUCENT_BUILD_FUZZ)
  add_executable(fuzz_tlut fuzz_tlut.cpp)
  target_compile_options(fuzz_tlut PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_tlut PRIVATE -fsanitize=fuzzer,address,undefined)
else()
  add_executable(fuzz_tlut fuzz_tlut.cpp replay_main.cpp)
  add_test(NAME fuzz_replay.tlut COMMAND fuzz_tlut "${PROJECT_SOURCE_DIR}/tests/conformance/vectors"
                                         "${CMAKE_CURRENT_SOURCE_DIR}/corpus_tlut")
  set_tests_properties(fuzz_replay.tlut PROPERTIES TIMEOUT 120)
endif()
target_link_libraries(fuzz_tlut PRIVATE lucent::runtime)

# The exact chord engine against the CGAL reference engine, on small
# generated solids.
if(LUCENT_BUILD_FUZZ)
  add_executable(fuzz_chords fuzz_chords.cpp)
  target_compile_options(fuzz_chords PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_chords PRIVATE -fsanitize=fuzzer,address,undefined)
else()
  add_executable(fuzz_chords fuzz_chords.cpp replay_main.cpp)
  add_test(NAME fuzz_replay.chords COMMAND fuzz_chords "${CMAKE_CURRENT_SOURCE_DIR}/corpus_chords")
  set_tests_properties(fuzz_replay.chords PROPERTIES TIMEOUT 300)
endif()
target_link_libraries(fuzz_chords PRIVATE lucent::baker)
