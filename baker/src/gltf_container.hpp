// Internal: the glTF container shared by the reader (load_gltf.cpp) and the
// baked-asset writer (gltf_bake.cpp): GLB chunks, URI rules, data: URIs.
#pragma once

#include "lucent/baker/error.hpp"

#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace lucent::detail {

// A GLB's two chunks, validated against the header. bin is null when the
// file has no BIN chunk.
struct GlbChunks {
    std::string json;
    const uint8_t* bin = nullptr;
    size_t bin_size = 0;
};

// Throws Error(Status::invalid_input) for a truncated or corrupt container,
// Error(Status::unsupported) for a GLB version other than 2.
GlbChunks split_glb(const uint8_t* data, size_t size);

// A GLB of the JSON text (padded with spaces) and, when bin is not empty, a
// BIN chunk (padded with zeros). Throws Error(Status::unsupported) past the
// container's 4 GiB limit.
std::vector<uint8_t> make_glb(std::string json, const std::vector<uint8_t>& bin);

// The folder of a path ("." for a bare name), its last component, and the
// two joined with one '/'.
std::string folder_of(const std::string& path);
std::string name_of(const std::string& path);
std::string join_path(const std::string& dir, const std::string& name);

// The file a relative URI names in base_dir (%XX escapes decoded).
std::string uri_file_path(const std::string& base_dir, const std::string& uri);

// %XX escapes decoded (a URI's path as a file name).
std::string percent_decode(const std::string& s);

// Refuses URIs that would read outside the asset's folder: absolute paths,
// URLs with a scheme, and relative paths whose ".." segments climb above it.
// data: URIs pass. `what` names the object in messages ("buffer 2").
void check_uri(const std::string& uri, const std::string& what, bool have_base_dir);

// The bytes of a base64 data: URI. Throws Error(Status::invalid_input) when
// it is not one or does not decode.
std::vector<uint8_t> decode_data_uri(const std::string& uri, const std::string& what);

// The MIME type glTF names for image bytes (PNG, JPEG, WebP, KTX2), from
// their magic; empty when unknown.
std::string image_mime_type(const uint8_t* data, size_t size);

// Parses glTF JSON text (nlohmann::json or ordered_json), refusing nesting
// deeper than 128 levels (real assets nest a dozen; deeper could exhaust the
// stack of recursive consumers such as tinygltf). Throws
// Error(Status::invalid_input) when the text is not a JSON object.
template <class Json>
Json parse_gltf_json(const std::string& text) {
    constexpr int max_depth = 128;
    bool too_deep = false;
    Json doc = Json::parse(
        text,
        [&](int depth, typename Json::parse_event_t, Json&) {
            too_deep = too_deep || depth > max_depth;
            return !too_deep;
        },
        /*allow_exceptions=*/false);
    if (too_deep) throw Error(Status::invalid_input, "the glTF JSON nests deeper than " + std::to_string(max_depth) + " levels");
    if (doc.is_discarded()) throw Error(Status::invalid_input, "the glTF JSON does not parse");
    if (!doc.is_object()) throw Error(Status::invalid_input, "the glTF JSON is not an object");
    return doc;
}

}  // namespace lucent::detail
