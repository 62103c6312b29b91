// Internal interface between load.cpp and the per-format readers.
#pragma once

#include "lucent/baker/load.hpp"

#include <string>
#include <vector>

namespace lucent::detail {

// glTF 2.0 from memory; is_binary selects GLB. base_dir resolves relative URIs
// (empty: external URIs are refused).
Scene load_gltf(const uint8_t* data, size_t size, bool is_binary, const std::string& base_dir,
                const LoadOptions& options);

// OBJ, PLY, STL, OFF from memory through OpenMesh; extension without the dot.
Scene load_openmesh(const uint8_t* data, size_t size, const std::string& extension);

// Reads a whole file, refusing it (before reading) when larger than max_bytes.
std::vector<uint8_t> read_file(const std::string& path, uint64_t max_bytes);

// Shared final checks of every loader (see load.hpp's contract).
void validate_scene(const Scene& scene);

// Lower-case copy of an ASCII string.
std::string lower_ascii(std::string s);

}  // namespace lucent::detail
