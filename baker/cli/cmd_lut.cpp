// lucent validate / inspect: reading .tlut files with the runtime's reader,
// the same code an engine uses (lucent/lut.hpp).
#include "args.hpp"
#include "common.hpp"

#include "lucent/baker/error.hpp"
#include "lucent/baker/lut.hpp"
#include "lucent/lut.hpp"

#include <nlohmann/json.hpp>

#include <array>
#include <cstdio>
#include <string>

namespace lucent::cli {
namespace {

void throw_invalid(const std::string& path, LutResult r, const char* step) {
    throw Error(Status::invalid_input, path + ": invalid .tlut: " + lut_result_name(r) + " (" + step + ")");
}

const char* codec_name(uint32_t codec) {
    return codec == lut_codec_raw ? "raw" : codec == lut_codec_prans ? "prans" : codec == lut_codec_prans32 ? "prans32" : "?";
}
const char* endpoints_name(uint8_t e) { return e == lut_endpoints_surface ? "surface" : "center"; }

int run_validate(const Args& args) {
    const std::string& path = args.positional[0];
    const BakedAsset asset = read_tables(path);
    const bool gltf = is_baked_gltf(path);
    for (size_t t = 0; t < asset.tables.size(); ++t) {
        const BakedTable& table = asset.tables[t];
        const std::string what = gltf ? path + " table " + std::to_string(t) : path;
        LutView view;
        LutResult r = lut_parse(table.tlut.data(), table.tlut.size(), view);
        if (r != LutResult::ok) throw_invalid(what, r, "parse");
        Lut lut;
        r = lut_decode(view, lut);
        if (r != LutResult::ok) throw_invalid(what, r, "decode");
        const LutLights lights = read_lut_lights(table.tlut.data(), table.tlut.size());  // INVALID_LIGHTS throws
        std::printf("%s: valid .tlut (format version %u): %u cells, %u channel(s), %u bits, %llu bytes", what.c_str(),
                    view.format_version, view.cell_count, view.channel_count, view.bits,
                    static_cast<unsigned long long>(view.file_bytes));
        if (!lights.directions.empty()) std::printf("; reduced for %zu fixed light(s)", lights.directions.size());
        if (gltf) std::printf("; %zu primitive(s) with cell IDs", table.primitives.size());
        std::printf("\n");
    }
    return 0;
}

// One table: printed as text, or returned as JSON when `json` is set.
nlohmann::ordered_json inspect_table(const std::string& path, const std::vector<uint8_t>& bytes, bool want_cells, bool json) {
    LutView view;
    LutResult r = lut_parse(bytes.data(), bytes.size(), view);
    if (r != LutResult::ok) throw_invalid(path, r, "parse");
    Lut lut;
    if (want_cells) {
        r = lut_decode(view, lut);
        if (r != LutResult::ok) throw_invalid(path, r, "decode");
    }
    const LutLights lights = read_lut_lights(bytes.data(), bytes.size());
    const uint64_t values = packed_count(view.cell_count);
    const uint64_t raw = values * (view.bits / 8);
    const LutGrid& g = view.grid;
    if (json) {
        nlohmann::ordered_json j;
        j["file"] = path;
        j["format_version"] = view.format_version;
        j["file_bytes"] = view.file_bytes;
        j["cells"] = view.cell_count;
        j["channels"] = view.channel_count;
        j["bits"] = view.bits;
        j["endpoints"] = endpoints_name(view.endpoints);
        j["grid"] = {{"origin", g.origin}, {"voxel_size", g.voxel_size}, {"dims", g.dims}};
        j["packed_values"] = values;
        nlohmann::ordered_json chans = nlohmann::ordered_json::array();
        for (const LutChannelView& ch : view.channels)
            chans.push_back({{"name", ch.name},
                             {"codec", codec_name(ch.codec)},
                             {"max_code_error", ch.max_error},
                             {"scale", ch.scale},
                             {"max_thickness", ch.scale * double((1u << view.bits) - 1)},
                             {"raw_bytes", raw},
                             {"encoded_bytes", ch.section_bytes},
                             {"bits_per_value", 8.0 * double(ch.section_bytes) / double(values)}});
        j["channel_list"] = chans;
        j["skipped_sections"] = view.skipped_sections;
        if (!lights.directions.empty())
            j["reduced_for_lights"] = {{"directions", lights.directions}, {"cone_degrees", lights.cone_degrees}};
        if (want_cells) {
            nlohmann::ordered_json list = nlohmann::ordered_json::array();
            for (uint32_t id = 0; id < lut.cell_count(); ++id) {
                const LutCell& c = lut.cells()[id];
                // As `lucent cells --json` lists them: the voxel centre too.
                std::array<double, 3> centre;
                for (size_t a = 0; a < 3; ++a) centre[a] = g.origin[a] + (c.voxel[a] + 0.5) * g.voxel_size;
                list.push_back({{"id", id}, {"voxel", c.voxel}, {"point", c.point}, {"centre", centre}});
            }
            j["cell_list"] = list;
        }
        return j;
    }
    std::printf("%s: lucent thickness table, format version %u, %llu bytes\n", path.c_str(), view.format_version,
                static_cast<unsigned long long>(view.file_bytes));
    std::printf("  cells: %u, channels: %u, bits: %u, endpoints: %s\n", view.cell_count, view.channel_count, view.bits,
                endpoints_name(view.endpoints));
    std::printf("  grid: %u x %u x %u, voxel %.9g, origin %.9g %.9g %.9g\n", g.dims[0], g.dims[1], g.dims[2], g.voxel_size,
                g.origin[0], g.origin[1], g.origin[2]);
    std::printf("  packed values per channel: %llu (raw %llu bytes)\n", static_cast<unsigned long long>(values),
                static_cast<unsigned long long>(raw));
    for (size_t c = 0; c < view.channels.size(); ++c) {
        const LutChannelView& ch = view.channels[c];
        std::printf("  channel %zu '%s': codec %s%s, scale %.9g (max %.9g), %llu bytes encoded (%.3f bits/value, %.1fx)\n", c,
                    ch.name.c_str(), codec_name(ch.codec),
                    ch.max_error ? (" near-lossless +-" + std::to_string(ch.max_error) + " codes").c_str() : "",
                    ch.scale, ch.scale * double((1u << view.bits) - 1),
                    static_cast<unsigned long long>(ch.section_bytes), 8.0 * double(ch.section_bytes) / double(values),
                    double(raw) / double(ch.section_bytes));
    }
    if (view.skipped_sections) std::printf("  optional sections skipped: %u\n", view.skipped_sections);
    if (!lights.directions.empty()) {
        std::printf("  reduced for %zu fixed light(s), cone %.9g degrees (pairs other lights need read 0):\n", lights.directions.size(),
                    lights.cone_degrees);
        for (const auto& d : lights.directions) std::printf("    towards %.9g %.9g %.9g\n", d[0], d[1], d[2]);
    }
    if (want_cells)
        for (uint32_t id = 0; id < lut.cell_count(); ++id) {
            const LutCell& c = lut.cells()[id];
            std::printf("  cell %u: voxel %u %u %u, point %.9g %.9g %.9g\n", id, c.voxel[0], c.voxel[1], c.voxel[2],
                        double(c.point[0]), double(c.point[1]), double(c.point[2]));
        }
    return nullptr;
}

nlohmann::ordered_json primitives_json(const BakedTable& table) {
    nlohmann::ordered_json list = nlohmann::ordered_json::array();
    for (const BakedPrimitive& p : table.primitives) {
        size_t mapped = 0;
        for (uint32_t c : p.cells) mapped += c != no_cell;
        list.push_back({{"mesh", p.mesh}, {"primitive", p.primitive}, {"vertices", p.cells.size()}, {"vertices_with_cell", mapped}});
    }
    return list;
}

int run_inspect(const Args& args) {
    const std::string& path = args.positional[0];
    const BakedAsset asset = read_tables(path);
    const bool want_cells = args.has("cells"), json = args.has("json");
    if (!is_baked_gltf(path)) {
        const nlohmann::ordered_json j = inspect_table(path, asset.tables[0].tlut, want_cells, json);
        if (json) std::fputs((j.dump(1) + "\n").c_str(), stdout);
        return 0;
    }
    nlohmann::ordered_json tables = nlohmann::ordered_json::array();
    for (size_t t = 0; t < asset.tables.size(); ++t) {
        const BakedTable& table = asset.tables[t];
        const std::string what = path + " table " + std::to_string(t);
        if (!json) std::printf("%s (mesh %d '%s'):\n", what.c_str(), table.mesh, table.name.c_str());
        nlohmann::ordered_json j = inspect_table(what, table.tlut, want_cells, json);
        if (json) {
            j["mesh"] = table.mesh;
            j["name"] = table.name;
            j["primitives"] = primitives_json(table);
            tables.push_back(j);
            continue;
        }
        for (const nlohmann::ordered_json& p : primitives_json(table))
            std::printf("  mesh %d primitive %d: %zu vertices, %zu with a cell\n", p["mesh"].get<int>(), p["primitive"].get<int>(),
                        p["vertices"].get<size_t>(), p["vertices_with_cell"].get<size_t>());
    }
    if (json) std::fputs((nlohmann::ordered_json{{"file", path}, {"tables", tables}}.dump(1) + "\n").c_str(), stdout);
    return 0;
}

}  // namespace

const Command validate_command = {
    "validate",
    "check a thickness table (.tlut, or the tables of a baked .glb/.gltf) against format/SPEC.md",
    "FILE",
    "Parses and fully decodes FILE with lucent's runtime reader. Exit 0 when it\n"
    "is valid; exit 3 with the spec's name of the first failure otherwise\n"
    "(TRUNCATED, BAD_IDENTIFIER, BAD_SECTION_CHECKSUM, CORRUPT_STREAM, ...).\n"
    "For a baked glTF, every table of its EXT_mesh_thickness_lut is checked,\n"
    "and against the extension: cell count, channel count, each primitive's\n"
    "cell IDs below the cell count.",
    {},
    1, 1, run_validate};

const Command inspect_command = {
    "inspect",
    "print a thickness table's header, grid, channels and sizes",
    "FILE [--json] [--cells]",
    "Prints what FILE holds: format version, cell count, channels (codec,\n"
    "scale, encoded bytes), bits, the grid, raw and encoded sizes. Invalid\n"
    "files are refused as by 'lucent validate'. For a baked .glb/.gltf: each\n"
    "table so, with the mesh and the primitives that carry its cell IDs\n"
    "(--json: {\"file\", \"tables\": [...]}, each table as for a .tlut plus\n"
    "mesh, name and primitives).",
    {
        {"json", 0, "", "machine-readable output on stdout"},
        {"cells", 0, "", "also list the cells (voxel and representative point), decoding the file"},
    },
    1, 1, run_inspect};

}  // namespace lucent::cli
