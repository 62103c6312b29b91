# lucent's tests, all through CTest.
find_package(Catch2 2 CONFIG REQUIRED)
include(Catch)

# Unit and integration tests of the baker library: one Catch2 binary, one
# CTest case per TEST_CASE. New test_*.cpp files are picked up on configure.
file(GLOB LUCENT_TEST_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp")
add_executable(lucent_tests catch_main.cpp ${LUCENT_TEST_SOURCES})
find_package(TinyGLTF CONFIG REQUIRED)
find_package(draco CONFIG REQUIRED)
list(APPEND CMAKE_MODULE_PATH "/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB")
# TBB first: OpenVDB's find module then reuses its targets.
find_package(TBB CONFIG REQUIRED)
find_package(OpenVDB REQUIRED)
find_package(OpenEXR CONFIG REQUIRED)
find_package(CGAL CONFIG REQUIRED)
target_link_libraries(lucent_tests PRIVATE lucent::baker Catch2::Catch2 TinyGLTF::TinyGLTF draco::draco OpenVDB::openvdb TBB::tbb
                      OpenEXR::OpenEXR CGAL::CGAL)
target_compile_options(lucent_tests PRIVATE -Wall -Wextra)
target_compile_definitions(lucent_tests PRIVATE
  LUCENT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  LUCENT_TEST_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}/work"
  LUCENT_CLI="$<TARGET_FILE:lucent>")
add_dependencies(lucent_tests lucent)
file(MAKE_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}/work")
# --warn NoTests: a case whose name CTest mangles (a "[" in it splits the
# list) must fail rather than pass by matching nothing.
catch_discover_tests(lucent_tests WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}" EXTRA_ARGS --warn NoTests
                     PROPERTIES TIMEOUT 300)

# Khronos glTF-Validator (npm, pinned in tools/node) on the samples.
find_program(LUCENT_NODE node)
find_program(LUCENT_PYTHON3 python3)
if(LUCENT_NODE)
  add_test(NAME gltf_validator.samples
           COMMAND "${LUCENT_NODE}" "${PROJECT_SOURCE_DIR}/scripts/validate-gltf.js"
                   "${PROJECT_SOURCE_DIR}/samples/cube-cavity.glb"
                   "${PROJECT_SOURCE_DIR}/samples/torus.glb"
                   "${PROJECT_SOURCE_DIR}/samples/bottle.glb")
else()
  add_test(NAME gltf_validator.samples COMMAND "${CMAKE_COMMAND}" -E false)
  message(WARNING "node not found: gltf_validator.samples will fail; run scripts/install-deps.sh")
endif()

# Baked glTF through every independent tool (tests/gltf/bake_and_check.sh):
# the samples, the preservation fixture, and two CGAL corpus meshes (OFF
# input, converted), each plain and with --draco.
set(_bake_check sh "${CMAKE_CURRENT_SOURCE_DIR}/gltf/bake_and_check.sh" "$<TARGET_FILE:lucent>"
    "${PROJECT_SOURCE_DIR}" "${CMAKE_CURRENT_BINARY_DIR}/work/gltf-checks")
foreach(_sample cube-cavity torus bottle)
  add_test(NAME gltf_bake.${_sample} COMMAND ${_bake_check} ${_sample} "${PROJECT_SOURCE_DIR}/samples/${_sample}.glb" --resolution 24)
endforeach()
add_test(NAME gltf_bake.preserve COMMAND ${_bake_check} preserve "${CMAKE_CURRENT_SOURCE_DIR}/data/gltf/preserve/scene.gltf" --resolution 16)
# Both of the fixture's meshes baked: two tables.
add_test(NAME gltf_bake.two_meshes COMMAND ${_bake_check} two-meshes "${CMAKE_CURRENT_SOURCE_DIR}/data/gltf/preserve/scene.gltf"
         --resolution 12 --material glass --material painted)
set(_cgal_tarball "/usr/share/doc/libcgal-dev/data.tar.gz")
foreach(_mesh cactus anchor)
  add_test(NAME gltf_bake.corpus_${_mesh}
           COMMAND sh -c "mkdir -p \"$1\" && tar xzf ${_cgal_tarball} -C \"$1\" data/meshes/${_mesh}.off && shift && exec \"$@\""
                   sh "${CMAKE_CURRENT_BINARY_DIR}/work/gltf-corpus-${_mesh}" ${_bake_check} corpus-${_mesh}
                   "${CMAKE_CURRENT_BINARY_DIR}/work/gltf-corpus-${_mesh}/data/meshes/${_mesh}.off" --resolution 24)
endforeach()
# The reference shaders compile as GLSL 4.50 core and GLSL ES 3.00.
add_test(NAME shaders.compile COMMAND sh "${CMAKE_CURRENT_SOURCE_DIR}/shaders/compile.sh" "${PROJECT_SOURCE_DIR}/runtime/shaders"
         "${CMAKE_CURRENT_BINARY_DIR}/work/shaders")
add_test(NAME gltf_schema.self_test COMMAND "${LUCENT_PYTHON3}" "${CMAKE_CURRENT_SOURCE_DIR}/gltf/check_extension.py" --self-test)
set_tests_properties(gltf_bake.cube-cavity gltf_bake.torus gltf_bake.bottle gltf_bake.preserve gltf_bake.two_meshes gltf_bake.corpus_cactus
                     gltf_bake.corpus_anchor PROPERTIES TIMEOUT 300)

# Bad inputs: one file per class with its expected exit code and message.
file(READ "${CMAKE_CURRENT_SOURCE_DIR}/bad_inputs.json" _bad_json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/bad_inputs.json")
string(JSON _bad_count LENGTH "${_bad_json}" cases)
math(EXPR _bad_last "${_bad_count} - 1")
foreach(i RANGE ${_bad_last})
  string(JSON _name GET "${_bad_json}" cases ${i} name)
  string(JSON _file GET "${_bad_json}" cases ${i} file)
  string(JSON _exit GET "${_bad_json}" cases ${i} exit)
  string(JSON _regex GET "${_bad_json}" cases ${i} stderr)
  set(_args "")
  string(JSON _nargs ERROR_VARIABLE _no_args LENGTH "${_bad_json}" cases ${i} args)
  if(NOT _no_args AND _nargs GREATER 0)
    math(EXPR _alast "${_nargs} - 1")
    foreach(a RANGE ${_alast})
      string(JSON _arg GET "${_bad_json}" cases ${i} args ${a})
      list(APPEND _args "${_arg}")
    endforeach()
  endif()
  string(REPLACE ";" "\\;" _args_escaped "${_args}")
  add_test(NAME bad_input.${_name}
           COMMAND "${CMAKE_COMMAND}" "-DCLI=$<TARGET_FILE:lucent>"
                   "-DFILE=${CMAKE_CURRENT_SOURCE_DIR}/data/bad/${_file}" "-DARGS=${_args_escaped}"
                   "-DEXIT=${_exit}" "-DREGEX=${_regex}" -P "${CMAKE_CURRENT_SOURCE_DIR}/run_cli_case.cmake")
  set_tests_properties(bad_input.${_name} PROPERTIES TIMEOUT 60)
endforeach()

# The installed package works for a downstream project.
add_test(NAME package.consumer
         COMMAND "${CMAKE_COMMAND}" "-DBUILD_DIR=${PROJECT_BINARY_DIR}" "-DSOURCE_DIR=${PROJECT_SOURCE_DIR}"
                 "-DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer" -P "${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake")
set_tests_properties(package.consumer PROPERTIES TIMEOUT 300)

add_subdirectory(fuzz)
add_subdirectory(conformance)
