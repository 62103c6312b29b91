// lucent baker: writing a Scene to the formats lucent reads.
//
// write_scene() picks the format from the extension of path:
//   .glb   glTF 2.0 binary, one buffer (positions, normals, indices).
//   .gltf  glTF 2.0 JSON with the buffer in "<stem>.bin" beside it.
//   .obj .off .ply .stl   geometry only; every primitive goes into one mesh.
//          PLY and STL are binary unless options.ascii is set.
// Materials carry KHR_materials_volume, KHR_materials_transmission and
// KHR_materials_ior as the Scene has them. The output is deterministic: the
// same Scene gives the same bytes.
//
// Positions are written as float32 in binary formats (glTF's type). Text
// formats print every coordinate with 17 significant digits: a reader that
// parses doubles gets back exactly the value written, one that parses floats
// (OpenMesh's, so lucent's own) gets its float32 rounding.
#pragma once

#include "lucent/baker/scene.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace lucent {

struct WriteOptions {
    bool ascii = false;  // PLY and STL: ASCII instead of binary
};

// Throws Error(Status::io) when the file cannot be written and
// Error(Status::unsupported) for an extension it does not write.
void write_scene(const Scene& scene, const std::string& path, const WriteOptions& options = {});

// The Scene as GLB bytes, as write_scene() writes a .glb.
std::vector<uint8_t> scene_to_glb(const Scene& scene);

}  // namespace lucent
