# lucent::runtime: header-only, C++17, standard library only.
add_library(lucent_runtime INTERFACE)
add_library(lucent::runtime ALIAS lucent_runtime)
set_target_properties(lucent_runtime PROPERTIES EXPORT_NAME runtime)
target_compile_features(lucent_runtime INTERFACE cxx_std_17)
target_include_directories(lucent_runtime INTERFACE
  "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>"
  "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>")
install(TARGETS lucent_runtime EXPORT lucentTargets)
install(DIRECTORY include/ DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}")
