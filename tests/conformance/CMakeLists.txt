# The .tlut conformance suite: vectors (committed), their generator, lucent's
# reader under test, and the runner (Python 3, standard library).
find_package(nlohmann_json CONFIG REQUIRED)
add_executable(make_vectors make_vectors.cpp)
target_link_libraries(make_vectors PRIVATE lucent::baker nlohmann_json::nlohmann_json)
target_compile_options(make_vectors PRIVATE -Wall -Wextra)

# Runtime only: proves the header works without the baker.
add_executable(lucent_reader lucent_reader.cpp)
target_link_libraries(lucent_reader PRIVATE lucent::runtime)
target_compile_options(lucent_reader PRIVATE -Wall -Wextra -Wconversion -Wsign-conversion)

set(_vectors "${CMAKE_CURRENT_SOURCE_DIR}/vectors")
find_program(LUCENT_PYTHON3 python3)
if(LUCENT_PYTHON3)
  add_test(NAME conformance.lucent_reader
           COMMAND "${LUCENT_PYTHON3}" "${CMAKE_CURRENT_SOURCE_DIR}/run_conformance.py" "${_vectors}"
                   "$<TARGET_FILE:lucent_reader>")
else()
  add_test(NAME conformance.lucent_reader COMMAND "${CMAKE_COMMAND}" -E false)
  message(WARNING "python3 not found: conformance.lucent_reader will fail; run scripts/install-deps.sh")
endif()
# Golden bytes and determinism: regenerating gives the committed files.
add_test(NAME conformance.golden
         COMMAND "${CMAKE_COMMAND}" "-DGEN=$<TARGET_FILE:make_vectors>" "-DVECTORS=${_vectors}"
                 "-DWORK=${CMAKE_CURRENT_BINARY_DIR}/regenerated" -P "${CMAKE_CURRENT_SOURCE_DIR}/golden.cmake")
# The runner must fail a reader that gets things wrong: one that reports
# every file valid and empty.
if(LUCENT_PYTHON3)
  add_test(NAME conformance.runner_rejects_bad_reader
           COMMAND "${LUCENT_PYTHON3}" "${CMAKE_CURRENT_SOURCE_DIR}/run_conformance.py" "${_vectors}"
                   "${LUCENT_PYTHON3}" -c "print('{\"result\": \"OK\"}')")
  set_tests_properties(conformance.runner_rejects_bad_reader PROPERTIES WILL_FAIL TRUE)
endif()

# Sanitizer configuration: the runtime reader and the fuzz target's replay
# built with GCC's AddressSanitizer and UndefinedBehaviorSanitizer, run over
# the conformance vectors (header-only, so this is a small separate build).
add_test(NAME conformance.sanitized
         COMMAND "${CMAKE_COMMAND}" "-DSOURCE_DIR=${PROJECT_SOURCE_DIR}" "-DWORK=${CMAKE_CURRENT_BINARY_DIR}/sanitized"
                 "-DCXX=${CMAKE_CXX_COMPILER}" "-DPYTHON=${LUCENT_PYTHON3}" -P "${CMAKE_CURRENT_SOURCE_DIR}/sanitized.cmake")
set_tests_properties(conformance.sanitized PROPERTIES TIMEOUT 600)

# A second reader, written from format/SPEC.md alone, through the same runner.
if(LUCENT_PYTHON3)
  add_test(NAME conformance.spec_reader
           COMMAND "${LUCENT_PYTHON3}" "${CMAKE_CURRENT_SOURCE_DIR}/run_conformance.py" "${_vectors}"
                   "${LUCENT_PYTHON3}" "${CMAKE_CURRENT_SOURCE_DIR}/spec_reader.py")
  # The slowest case (a pure-Python reader, about 3 minutes): COST makes
  # CTest start it first instead of leaving it alone at the end of -j runs.
  set_tests_properties(conformance.spec_reader PROPERTIES TIMEOUT 600 COST 10000)
endif()
