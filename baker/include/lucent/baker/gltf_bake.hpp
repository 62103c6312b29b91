// lucent baker, the writers stage: baked glTF with EXT_mesh_thickness_lut.
//
// write_baked_gltf() writes the input asset again with the bake added, and
// nothing else changed: every mesh, material, texture, animation, extra and
// unknown extension of a glTF input is kept as the input has it (its JSON is
// edited, not rebuilt). What the bake adds (schemas/EXT_mesh_thickness_lut/):
//   - one table per baked mesh in the root's EXT_mesh_thickness_lut, holding
//     the .tlut bytes (format/SPEC.md) in a bufferView, or naming a .tlut
//     sidecar file beside the output;
//   - on every baked primitive whose vertices have cells, a _FEATURE_ID_n
//     attribute (UNSIGNED_SHORT cell IDs, nullFeatureId 65535 for vertices
//     with no cell) declared through EXT_mesh_features, and the primitive's
//     EXT_mesh_thickness_lut object naming its table and feature ID set.
// Both extensions go in extensionsUsed, never extensionsRequired: an engine
// without support renders the KHR_materials_volume material as before.
//
// The output has one buffer: the input's buffers are concatenated (8-byte
// aligned) and external images are embedded, so the output does not depend
// on files beside the input. A .glb holds it as its BIN chunk; a .gltf
// names "<stem>.bin" beside it. The output is deterministic: the same input
// and tables give the same bytes.
//
// Only bytes some bufferView covers are written; with `draco`, the data the
// compressed primitives no longer reference is dropped too.
//
// Inputs in other formats (OBJ, PLY, STL, OFF) are converted as write_scene()
// converts them, then baked the same way.
#pragma once

#include "lucent/baker/pipeline.hpp"
#include "lucent/baker/scene.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace lucent {

inline constexpr const char* thickness_lut_extension = "EXT_mesh_thickness_lut";

// One thickness channel of a table: the material whose KHR_materials_volume
// attenuation applies to it, and the materials whose volume it measures
// (several when media were merged into one channel).
struct BakedChannel {
    int material = -1;
    std::vector<int> media;
};

// The cell of every vertex of one glTF primitive, in the order of its
// vertex attributes (for Draco primitives: the decoded point order);
// no_cell for vertices without one.
struct BakedPrimitive {
    int mesh = 0;
    int primitive = 0;  // index in the glTF mesh's primitives
    std::vector<uint32_t> cells;
};

struct BakedTable {
    int mesh = 0;
    std::string name;
    std::vector<uint8_t> tlut;  // the encoded .tlut file
    uint32_t cell_count = 0;
    std::vector<BakedChannel> channels;
    std::vector<BakedPrimitive> primitives;
};

// The table of one pipeline result: channels in the order the LUT stores
// them (one per baked medium, or one for all when merged).
BakedTable baked_table(const Scene& scene, const CellsResult& result, bool merged_media, std::vector<uint8_t> tlut);

struct GltfBakeOptions {
    // Non-empty: write the table as this .tlut file (which must lie in the
    // output's folder) and reference it by URI instead of embedding it.
    // With several tables, table k > 0 goes to "<stem>.<k>.tlut".
    std::string tlut_sidecar;
    // Compress the baked primitives with KHR_draco_mesh_compression
    // (sequential encoding: the vertex order is kept; positions quantized
    // to 14 bits, normals 10, texture coordinates 12, colours 8; the cell
    // IDs, a generic attribute, losslessly). The extension then goes in
    // extensionsRequired, as Draco data has no uncompressed fallback.
    bool draco = false;
};

// Writes the baked asset to out_path (.glb or .gltf) through temporary files
// renamed into place. Returns warnings (images kept external, primitives
// written without Draco). Throws
// Error(Status::usage) for a bad output or sidecar path, Error(Status::io)
// when a file cannot be read or written, Error(Status::invalid_input) when
// the input's buffers do not hold what its JSON declares, and
// Error(Status::unsupported) for inputs the rewrite cannot keep intact
// (EXT_meshopt_compression; a .glb past the container's 4 GiB).
std::vector<std::string> write_baked_gltf(const Scene& scene, const std::vector<BakedTable>& tables,
                                          const std::string& out_path, const GltfBakeOptions& options = {});

// What a baked asset holds, read back: every table (its .tlut bytes from
// the bufferView or the sidecar) and every baked primitive's cells.
struct BakedAsset {
    std::vector<BakedTable> tables;  // primitives filled in per table
};

// Throws Error(Status::invalid_input) when the file is not a baked asset
// (no EXT_mesh_thickness_lut) or its extension's references do not hold
// (among them: cellCount and the channel count against a table's header,
// cell IDs below cellCount), Error(Status::io) when it or a file it names
// cannot be read. A table's bytes are not decoded here.
BakedAsset read_baked_gltf(const std::string& path);

}  // namespace lucent
