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
