# lucent's tests, all through CTest.
find_package(Catch2 2 CONFIG REQUIRED)
include(Catch)

# Unit and integration tests of the baker library: one Catch2 binary, one
# CTest case per TEST_CASE. New test_*.cpp files are picked up on configure.
file(GLOB LUCENT_TEST_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp")
add_executable(lucent_tests catch_main.cpp ${LUCENT_TEST_SOURCES})
find_package(TinyGLTF CONFIG REQUIRED)
find_package(draco CONFIG REQUIRED)
target_link_libraries(lucent_tests PRIVATE lucent::baker Catch2::Catch2 TinyGLTF::TinyGLTF draco::draco)
target_compile_options(lucent_tests PRIVATE -Wall -Wextra)
target_compile_definitions(lucent_tests PRIVATE
  LUCENT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  LUCENT_TEST_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}/work"
  LUCENT_CLI="$<TARGET_FILE:lucent>")
add_dependencies(lucent_tests lucent)
file(MAKE_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}/work")
catch_discover_tests(lucent_tests WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
