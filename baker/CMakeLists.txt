# The baker library (one source file per pipeline stage) and the lucent CLI.
find_package(TinyGLTF CONFIG REQUIRED)
find_package(draco CONFIG REQUIRED)
# CONFIG: CGAL ships a FindOpenMesh module that would shadow OpenMesh's own.
find_package(OpenMesh CONFIG REQUIRED)
find_package(CGAL CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
# Debian installs OpenVDB's find module (and the TBB/Blosc ones it uses) here.
list(APPEND CMAKE_MODULE_PATH "/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB")
# TBB first: OpenVDB's find module then reuses its targets.
find_package(TBB CONFIG REQUIRED)
find_package(OpenVDB REQUIRED)
find_package(OpenEXR CONFIG REQUIRED)
# Headless OpenGL for `lucent render --backend gl` (Mesa's EGL and libglvnd).
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)

# The reference shaders (runtime/shaders) embedded as strings, so the CLI
# needs no files at run time. file(GENERATE) rewrites only on change.
set(_shader_text "// Generated from runtime/shaders by baker/CMakeLists.txt; do not edit.\n")
foreach(_shader common.glsl light.vert light.frag shade.vert shade.frag)
  set(_path "${PROJECT_SOURCE_DIR}/runtime/shaders/${_shader}")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${_path}")
  file(READ "${_path}" _body)
  string(REGEX REPLACE "\\.glsl$" "" _name "${_shader}")
  string(REPLACE "." "_" _name "${_name}")
  string(APPEND _shader_text "const char* const shader_${_name} = R\"lucentglsl(${_body})lucentglsl\";\n")
endforeach()
file(GENERATE OUTPUT "${CMAKE_CURRENT_BINARY_DIR}/generated/lucent_shaders.inc" CONTENT "${_shader_text}")

add_library(lucent_baker STATIC
  src/error.cpp
  src/scene.cpp
  src/load.cpp
  src/load_gltf.cpp
  src/gltf_container.cpp
  src/first_hit.cpp
  src/gltf_bake.cpp
  src/load_openmesh.cpp
  src/solids.cpp
  src/check.cpp
  src/samples.cpp
  src/write.cpp
  src/grid.cpp
  src/cells.cpp
  src/hilbert.cpp
  src/box_triangle.cpp
  src/vdb.cpp
  src/pipeline.cpp
  src/chords_voxel.cpp
  src/chords_exact.cpp
  src/chords_reference.cpp
  src/hull_faces.cpp
  src/exr.cpp
  src/lut.cpp
  src/render.cpp
  src/render_gl.cpp
  src/accuracy.cpp
  src/plot.cpp
  src/fixed_lights.cpp)
add_library(lucent::baker ALIAS lucent_baker)
target_include_directories(lucent_baker PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include"
                           PRIVATE "${CMAKE_CURRENT_BINARY_DIR}/generated")
target_link_libraries(lucent_baker
  PUBLIC lucent::runtime
  PRIVATE TinyGLTF::TinyGLTF draco::draco OpenMeshCore CGAL::CGAL nlohmann_json::nlohmann_json OpenVDB::openvdb TBB::tbb OpenEXR::OpenEXR
          OpenGL::OpenGL OpenGL::EGL)
target_compile_options(lucent_baker PRIVATE -Wall -Wextra)
# The voxel engine's vector and scalar walks give the same bits only if
# neither fuses a multiply and an add (a -march with FMA would let the
# compiler fuse the scalar one).
set_source_files_properties(src/chords_voxel.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")

add_executable(lucent
  cli/main.cpp
  cli/args.cpp
  cli/cmd_check.cpp
  cli/cmd_sample.cpp
  cli/cmd_cells.cpp
  cli/cmd_bake.cpp
  cli/cmd_lut.cpp
  cli/cmd_export.cpp
  cli/cmd_render.cpp
  cli/cmd_study.cpp
  cli/common.cpp)
target_link_libraries(lucent PRIVATE lucent::baker nlohmann_json::nlohmann_json TBB::tbb)
target_compile_options(lucent PRIVATE -Wall -Wextra)
install(TARGETS lucent RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")
