// lucent export: a baked table written in other formats, for inspection.
#include "args.hpp"
#include "common.hpp"

#include "lucent/baker/error.hpp"
#include "lucent/baker/exr.hpp"
#include "lucent/lut.hpp"

#include <cstdio>
#include <string>

namespace lucent::cli {
namespace {

int run_export(const Args& args) {
    const std::string in = args.positional[0];
    if (!args.has("lut-exr")) throw Error(Status::usage, "nothing to export: give --lut-exr OUT.exr");
    const BakedAsset asset = read_tables(in);
    const std::vector<uint8_t>& bytes = chosen_table(asset, args).tlut;
    Lut lut;
    const LutResult result = lut_load(bytes.data(), bytes.size(), lut);
    if (result != LutResult::ok)
        throw Error(Status::invalid_input, "'" + in + "' is not a valid table: " + lut_result_name(result));
    const std::string out = args.get("lut-exr");
    write_lut_exr(lut, out);
    std::printf("%s: %u x %u float32, %u channel(s), mesh units\n", out.c_str(), lut.cell_count(), lut.cell_count(),
                lut.channel_count());
    return 0;
}

}  // namespace

const Command export_command = {
    "export",
    "write a baked table as an OpenEXR image (the full symmetric M x M table)",
    "FILE --lut-exr OUT.exr [--table K]",
    "Pixel (x, y) of each channel is the thickness of the chord between\n"
    "cells x and y in mesh units (float32), one channel per medium, named\n"
    "after it. The image has M^2 pixels per channel: 4 M^2 bytes before\n"
    "compression (M = 7186: 206 MB per channel). FILE is a .tlut or a baked\n"
    ".glb/.gltf (its table K, default 0).",
    {
        {"lut-exr", 0, "OUT.exr", "the image to write (replaced only once complete)"},
        {"table", 0, "K", "for a baked glTF: which of its tables (default 0)"},
    },
    1, 1, run_export};

}  // namespace lucent::cli
