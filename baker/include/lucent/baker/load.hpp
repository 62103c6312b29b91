// lucent baker, stage 1: loading any supported input into a Scene.
//
// Formats, chosen by the file extension (case-insensitive):
//   .gltf .glb   glTF 2.0 through tinygltf, with external files and data: URIs,
//                KHR_draco_mesh_compression (decoded with Draco),
//                KHR_mesh_quantization and sparse accessors.
//   .obj .ply .stl .off   through OpenMesh's readers (ASCII and binary). These
//                carry no materials lucent reads: the file is one mesh with one
//                primitive and no material. OpenMesh parses coordinates into
//                float32, so text coordinates arrive rounded to float (as
//                glTF's are by definition). Binary OFF is not supported.
//
// Contract: on success every primitive has finite positions, only triangles,
// and indices inside its vertex list. Anything else is refused with an Error:
//   Status::io             the file (or a file it references) cannot be read
//   Status::invalid_input  truncated or corrupt data, wrong magic, counts the
//                          file cannot hold (checked before allocating),
//                          NaN/Inf positions, out-of-range indices, no
//                          triangles at all, URIs that are absolute or climb
//                          out of the input's folder
//   Status::unsupported    an unknown extension or a required glTF extension
//                          that changes geometry and that lucent lacks
// Non-triangle primitives (points, lines) are skipped with a Scene warning.
#pragma once

#include "lucent/baker/scene.hpp"

#include <cstddef>
#include <cstdint>
#include <string>

namespace lucent {

struct LoadOptions {
    // Files (and referenced buffers) larger than this are refused before they
    // are read. tinygltf takes 32-bit lengths, so the cap stays below 2^31.
    uint64_t max_file_bytes = uint64_t(2) << 30;
};

// Loads the file at path; its format comes from the extension.
Scene load_scene(const std::string& path, const LoadOptions& options = {});

// Loads from memory. format is an extension without the dot ("glb", "obj").
// base_dir is where a .gltf's relative URIs resolve; empty refuses them.
Scene load_scene_from_memory(const uint8_t* data, size_t size, const std::string& format,
                             const std::string& base_dir = "",
                             const LoadOptions& options = {});

// The extension of path's file name, lower-cased, without the dot; empty
// when the name has none. What the readers and writers dispatch on.
std::string file_extension(const std::string& path);

// True when load_scene accepts files with this extension (no dot).
bool is_supported_format(const std::string& extension);

}  // namespace lucent
