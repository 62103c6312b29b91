// Writes the conformance vectors of format/SPEC.md into a directory: valid
// .tlut files with the values they must decode to, and invalid ones each
// tied to the error a reader must report, plus cases.json that lists them.
// The committed tests/conformance/vectors/ are this program's output; CTest
// regenerates them and requires identical bytes (golden files, and a check
// that encoding is deterministic).
//
// Expected values come from the encoder's input, not from decoding, so the
// runner checks readers (lucent's included) against the content itself.
//
// Usage: make_vectors OUT_DIR
#include "lucent/baker/lut.hpp"
#include "lucent/lut.hpp"
#include "lucent/packed.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

namespace {

using Bytes = std::vector<uint8_t>;
using lucent::lut_detail::crc32c_update;

void put32(Bytes& b, size_t at, uint32_t v) {
    for (int k = 0; k < 4; ++k) b[at + size_t(k)] = uint8_t(v >> (8 * k));
}
void put64(Bytes& b, size_t at, uint64_t v) {
    for (int k = 0; k < 8; ++k) b[at + size_t(k)] = uint8_t(v >> (8 * k));
}
uint32_t get32(const Bytes& b, size_t at) { return lucent::lut_detail::load_u32(b.data() + at); }
uint64_t get64(const Bytes& b, size_t at) { return lucent::lut_detail::load_u64(b.data() + at); }

// A file taken apart: the header, and each section's table fields and bytes.
struct Parts {
    Bytes header;  // 96 bytes
    struct Section {
        uint32_t kind, index;
        Bytes bytes;
    };
    std::vector<Section> sections;
};

Parts split(const Bytes& file) {
    Parts p;
    p.header.assign(file.begin(), file.begin() + 96);
    const uint32_t n = get32(file, 36);
    for (uint32_t s = 0; s < n; ++s) {
        const size_t e = 96 + 32 * size_t(s);
        const uint64_t off = get64(file, e + 8), len = get64(file, e + 16);
        p.sections.push_back({get32(file, e), get32(file, e + 4), Bytes(file.begin() + long(off), file.begin() + long(off + len))});
    }
    return p;
}

// Lays the parts out as the spec requires and fixes every length and CRC.
Bytes assemble(const Parts& p) {
    Bytes out = p.header;
    put32(out, 36, uint32_t(p.sections.size()));
    out.resize(96 + 32 * p.sections.size(), 0);
    for (size_t s = 0; s < p.sections.size(); ++s) {
        while (out.size() % 8) out.push_back(0);
        const size_t e = 96 + 32 * s;
        put32(out, e, p.sections[s].kind);
        put32(out, e + 4, p.sections[s].index);
        put64(out, e + 8, out.size());
        put64(out, e + 16, p.sections[s].bytes.size());
        put32(out, e + 24, crc32c_update(0, p.sections[s].bytes.data(), p.sections[s].bytes.size()));
        put32(out, e + 28, 0);
        out.insert(out.end(), p.sections[s].bytes.begin(), p.sections[s].bytes.end());
    }
    put64(out, 72, out.size());
    uint32_t crc = crc32c_update(0, out.data(), 92);
    crc = crc32c_update(crc, out.data() + 96, 32 * p.sections.size());
    put32(out, 92, crc);
    return out;
}

// Recomputes the header CRC after a direct header edit.
void fix_header_crc(Bytes& f) {
    const uint32_t n = get32(f, 36);
    if (n > 64 || 96 + 32 * size_t(n) > f.size()) return;
    uint32_t crc = crc32c_update(0, f.data(), 92);
    crc = crc32c_update(crc, f.data() + 96, 32 * size_t(n));
    put32(f, 92, crc);
}

// Deterministic content: cells on a small grid, smooth codes with some noise.
lucent::LutContent content(uint32_t m, uint32_t channels, uint32_t bits, uint32_t seed, bool noisy) {
    lucent::LutContent c;
    c.bits = bits;
    c.grid.origin = {-1.25, 0.5, 2.0};
    c.grid.voxel_size = 0.125;
    c.grid.dims = {16, 12, 9};
    uint32_t state = seed * 2654435761u + 1;
    auto next = [&]() {
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        return state;
    };
    for (uint32_t i = 0; i < m; ++i) {
        lucent::LutCellRecord r;
        // Distinct voxels along a serpentine, like consecutive Hilbert cells.
        const uint32_t x = i % 16, y = (i / 16) % 12, z = i / 192;
        r.voxel = {uint16_t((y % 2) ? 15 - x : x), uint16_t(y), uint16_t(z)};
        r.offset = {uint16_t(next() & 0xFFFF), uint16_t(next() & 0xFFFF), uint16_t(next() & 0xFFFF)};
        c.cells.push_back(r);
    }
    const uint32_t max_code = (1u << bits) - 1;
    for (uint32_t ch = 0; ch < channels; ++ch) {
        lucent::LutChannel channel;
        channel.name = ch == 0 ? "glass" : "liquid \xC3\xA9";  // UTF-8
        channel.scale = ch == 1 && channels == 3 ? 0.0 : 0.01 * (ch + 1);
        const uint64_t n = lucent::packed_count(m);
        for (uint32_t j = 0; j < m; ++j)
            for (uint32_t i = 0; i <= j; ++i) {
                uint32_t v = 0;
                if (channel.scale != 0.0 && i != j) {
                    double d = 0;
                    for (size_t a = 0; a < 3; ++a) {
                        const double t = double(c.cells[i].voxel[a]) - double(c.cells[j].voxel[a]);
                        d += t * t;
                    }
                    v = uint32_t(std::sqrt(d) * (max_code / 30.0) * (ch + 1) / 2);
                    if (noisy) v += next() % (max_code / 4 + 1);
                    v = std::min(v, max_code);
                }
                if (bits == 8) channel.codes8.push_back(uint8_t(v));
                else channel.codes16.push_back(uint16_t(v));
            }
        if ((bits == 8 ? channel.codes8.size() : channel.codes16.size()) != n) std::abort();
        c.channels.push_back(std::move(channel));
    }
    return c;
}

nlohmann::ordered_json expected(const lucent::LutContent& c) {
    nlohmann::ordered_json j;
    j["result"] = "OK";
    j["format_version"] = 1;
    j["cells"] = c.cells.size();
    j["channels"] = c.channels.size();
    j["bits"] = c.bits;
    j["endpoints"] = c.endpoints == lucent::Endpoints::surface ? "surface" : "center";
    j["grid"] = {{"origin", c.grid.origin}, {"voxel_size", c.grid.voxel_size}, {"dims", c.grid.dims}};
    nlohmann::ordered_json cells = nlohmann::ordered_json::array();
    for (const lucent::LutCellRecord& r : c.cells) {
        std::array<double, 3> p;
        for (size_t a = 0; a < 3; ++a) p[a] = c.grid.origin[a] + (r.voxel[a] + r.offset[a] / 65536.0) * c.grid.voxel_size;
        cells.push_back({{"voxel", r.voxel}, {"point", p}});
    }
    j["cell_list"] = cells;
    nlohmann::ordered_json chans = nlohmann::ordered_json::array();
    for (const lucent::LutChannel& ch : c.channels) {
        nlohmann::ordered_json codes = nlohmann::ordered_json::array();
        if (c.bits == 8)
            for (uint8_t v : ch.codes8) codes.push_back(v);
        else
            for (uint16_t v : ch.codes16) codes.push_back(v);
        chans.push_back({{"name", ch.name}, {"scale", ch.scale}, {"codes", codes}});
    }
    j["channel_list"] = chans;
    return j;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: make_vectors OUT_DIR\n");
        return 1;
    }
    const std::string dir = argv[1];
    nlohmann::ordered_json cases = nlohmann::ordered_json::array();
    auto write = [&](const std::string& name, const Bytes& bytes, const std::string& expect, const std::string& why,
                     const nlohmann::ordered_json& decoded = nullptr) {
        lucent::write_file_bytes(dir + "/" + name + ".tlut", bytes);
        nlohmann::ordered_json c = {{"name", name}, {"file", name + ".tlut"}, {"expect", expect}, {"why", why}};
        if (!decoded.is_null()) c["decoded"] = decoded;
        cases.push_back(c);
    };

    // Near-lossless: the expected codes are the reconstruction, which only a
    // decoder defines; lucent's is taken after checking that it stays within
    // the stated error, so other readers must match it. One 8-bit channel.
    auto near_lossless = [](const lucent::LutContent& base, lucent::LutCodec codec, uint32_t max_error,
                            lucent::LutContent& recon) {
        const Bytes file = lucent::encode_lut(base, codec, max_error);
        lucent::Lut lut;
        if (lucent::lut_load(file.data(), file.size(), lut) != lucent::LutResult::ok) std::abort();
        recon = base;
        for (size_t k = 0; k < recon.channels[0].codes8.size(); ++k) {
            const uint8_t v = static_cast<const uint8_t*>(lut.codes(0))[k];
            if (std::abs(int(v) - int(base.channels[0].codes8[k])) > int(max_error)) std::abort();
            recon.channels[0].codes8[k] = v;
        }
        return file;
    };

    // Valid vectors.
    const lucent::LutContent one = content(1, 1, 8, 1, false);
    write("valid_one_cell_raw8", lucent::encode_lut(one, lucent::LutCodec::raw), "OK", "M = 1, raw codec", expected(one));
    write("valid_one_cell_prans8", lucent::encode_lut(one, lucent::LutCodec::prans), "OK", "M = 1, PRANS", expected(one));
    lucent::LutContent two = content(2, 1, 16, 2, false);
    two.endpoints = lucent::Endpoints::centre;
    write("valid_two_cells_prans16_center", lucent::encode_lut(two, lucent::LutCodec::prans), "OK", "M = 2, 16 bits, center endpoints",
          expected(two));
    const lucent::LutContent raw16 = content(7, 2, 16, 3, false);
    write("valid_raw16_two_channels", lucent::encode_lut(raw16, lucent::LutCodec::raw), "OK", "raw 16-bit, 2 channels",
          expected(raw16));
    const lucent::LutContent smooth = content(40, 1, 8, 4, false);
    const Bytes smooth_file = lucent::encode_lut(smooth, lucent::LutCodec::prans);
    write("valid_prans8_smooth", smooth_file, "OK", "PRANS 8-bit, smooth codes", expected(smooth));
    const lucent::LutContent noisy = content(33, 1, 8, 5, true);
    write("valid_prans8_noisy", lucent::encode_lut(noisy, lucent::LutCodec::prans), "OK", "PRANS 8-bit, noisy codes (extra bits)", expected(noisy));
    const lucent::LutContent three = content(24, 3, 16, 6, true);
    write("valid_prans16_three_channels", lucent::encode_lut(three, lucent::LutCodec::prans), "OK",
          "PRANS 16-bit, 3 channels, one all zero (scale 0)", expected(three));
    {
        lucent::LutContent recon;
        const Bytes file = near_lossless(content(30, 1, 8, 9, true), lucent::LutCodec::prans, 2, recon);
        write("valid_prans8_near_lossless2", file, "OK", "near-lossless, maxError 2 (codes within 2 of the bake's)",
              expected(recon));
    }
    {
        // Codes that follow the chord length (so the length predictor is
        // chosen), saturated at the top and cut to 0 by a "cavity", coded
        // near-lossless: the decoder's clamping at both ends is exercised.
        lucent::LutContent base = content(36, 1, 8, 10, false);
        lucent::LutChannel& ch = base.channels[0];
        ch.scale = 0.004;
        for (uint32_t j = 0; j < 36; ++j)
            for (uint32_t i = 0; i <= j; ++i) {
                double d2 = 0;
                for (size_t a = 0; a < 3; ++a) {
                    const auto& ci = base.cells[i];
                    const auto& cj = base.cells[j];
                    const double t = (double(ci.voxel[a]) - cj.voxel[a] + (double(ci.offset[a]) - cj.offset[a]) / 65536.0) *
                                     base.grid.voxel_size;
                    d2 += t * t;
                }
                const double len = std::sqrt(d2) / ch.scale;
                const double cavity = ((i * 7 + j * 3) % 11 == 0) ? len : 0.0;  // some chords all in air
                ch.codes8[lucent::packed_count(j) + i] = uint8_t(std::min(255.0, std::floor(len - cavity + 0.5)));
            }
        lucent::LutContent recon;
        const Bytes file = near_lossless(base, lucent::LutCodec::prans, 1, recon);
        // The length predictor must be on (lengthMul != 0) for this vector.
        lucent::LutView view;
        if (lucent::lut_parse(file.data(), file.size(), view) != lucent::LutResult::ok) std::abort();
        if (lucent::lut_detail::prans_params(view.channels[0].data, view.channels[0].codec).length_mul == 0) std::abort();
        write("valid_prans8_length_near_lossless1", file, "OK",
              "near-lossless, maxError 1, with length prediction and codes clamped at 0 and 255", expected(recon));
        write("valid_prans8_length_lossless", lucent::encode_lut(base, lucent::LutCodec::prans), "OK",
              "lossless with length prediction and saturated codes", expected(base));
        write("valid_prans32_length_lossless", lucent::encode_lut(base, lucent::LutCodec::prans32), "OK",
              "codec 2 (32 states), lossless with length prediction and saturated codes", expected(base));
    }
    // Codec 2 (PRANS32): columns longer than 32 entries (the blocks of a
    // vector decoder), extra bits, 16 bits, near-lossless.
    const lucent::LutContent noisy32 = content(80, 1, 8, 11, true);
    const Bytes noisy32_file = lucent::encode_lut(noisy32, lucent::LutCodec::prans32);
    write("valid_prans32_noisy", noisy32_file, "OK", "codec 2, M = 80, 8-bit noisy codes (extra bits)", expected(noisy32));
    const lucent::LutContent two32 = content(70, 2, 16, 12, true);
    write("valid_prans32_16bit_two_channels", lucent::encode_lut(two32, lucent::LutCodec::prans32), "OK",
          "codec 2, M = 70, 16 bits, 2 channels", expected(two32));
    {
        lucent::LutContent recon;
        const Bytes file = near_lossless(content(64, 1, 8, 13, true), lucent::LutCodec::prans32, 3, recon);
        write("valid_prans32_near_lossless3", file, "OK", "codec 2, near-lossless, maxError 3", expected(recon));
    }
    {
        Parts p = split(smooth_file);
        p.sections.push_back({0x80000001u, 0, Bytes{'h', 'e', 'l', 'l', 'o'}});
        write("valid_optional_section", assemble(p), "OK", "an unknown optional section is skipped", expected(smooth));
    }
    // Every prefix of one valid file must be TRUNCATED (the runner cuts them).
    cases.push_back({{"name", "truncated_every_prefix"},
                     {"truncate_every_prefix_of", "valid_two_cells_prans16_center.tlut"},
                     {"expect", "TRUNCATED"},
                     {"why", "every proper prefix, 0 to N-1 bytes"}});

    // Invalid vectors, each reaching its check with every earlier check
    // passing (lengths and CRCs fixed after the edit).
    auto header_edit = [&](const std::string& name, const std::string& expect, const std::string& why,
                           const std::function<void(Bytes&)>& edit, bool fix_crc = true) {
        Bytes f = smooth_file;
        edit(f);
        if (fix_crc) fix_header_crc(f);
        write(name, f, expect, why);
    };
    header_edit("bad_identifier", "BAD_IDENTIFIER", "identifier byte 1 changed", [](Bytes& f) { f[1] = 'X'; });
    header_edit("bad_identifier_short", "BAD_IDENTIFIER", "5 bytes that are not an identifier prefix",
                [](Bytes& f) { f = Bytes{'G', 'I', 'F', '8', '9'}; }, false);
    header_edit("unsupported_version", "UNSUPPORTED_VERSION", "formatVersion 2", [](Bytes& f) { put32(f, 12, 2); });
    header_edit("unsupported_version_zero", "UNSUPPORTED_VERSION", "formatVersion 0", [](Bytes& f) { put32(f, 12, 0); });
    header_edit("trailing_bytes", "TRAILING_BYTES", "8 zero bytes after the last section",
                [](Bytes& f) { f.insert(f.end(), 8, 0); }, false);
    header_edit("truncated_file_bytes", "TRUNCATED", "fileBytes larger than the file",
                [](Bytes& f) { put64(f, 72, f.size() + 1); });
    header_edit("bad_header_checksum", "BAD_HEADER_CHECKSUM", "one bit of the cell count flipped, CRC not fixed",
                [](Bytes& f) { f[16] ^= 1; }, false);
    header_edit("bad_header_checksum_table", "BAD_HEADER_CHECKSUM", "a section table byte changed, CRC not fixed",
                [](Bytes& f) { f[96 + 28] ^= 0x40; }, false);
    header_edit("invalid_header_section_count", "INVALID_HEADER", "sectionCount 1", [](Bytes& f) { put32(f, 36, 1); });
    header_edit("invalid_header_section_count_large", "INVALID_HEADER", "sectionCount 65",
                [](Bytes& f) { put32(f, 36, 65); });
    header_edit("invalid_header_cells_zero", "INVALID_HEADER", "cellCount 0", [](Bytes& f) { put32(f, 16, 0); });
    header_edit("invalid_header_cells_too_many", "INVALID_HEADER", "cellCount 65536 (index overflow)",
                [](Bytes& f) { put32(f, 16, 65536); });
    header_edit("invalid_header_bits", "INVALID_HEADER", "bitsPerCode 12", [](Bytes& f) { f[22] = 12; });
    header_edit("invalid_header_channels", "INVALID_HEADER", "channelCount 0", [](Bytes& f) { f[20] = 0; });
    header_edit("invalid_header_endpoints", "INVALID_HEADER", "endpointMode 2", [](Bytes& f) { f[23] = 2; });
    header_edit("invalid_header_dims", "INVALID_HEADER", "gridDims[1] 0", [](Bytes& f) { put32(f, 28, 0); });
    header_edit("invalid_header_voxel_nan", "INVALID_HEADER", "voxelSize NaN",
                [](Bytes& f) { put64(f, 64, 0x7FF8000000000000ull); });
    header_edit("invalid_header_flags", "INVALID_HEADER", "flags 1", [](Bytes& f) { put32(f, 80, 1); });
    header_edit("invalid_header_origin_huge", "INVALID_HEADER", "gridOrigin.x 1e300 (beyond +-1e30)",
                [](Bytes& f) { put64(f, 40, 0x7E37E43C8800759Cull); });
    header_edit("invalid_header_reserved", "INVALID_HEADER", "reserved word not zero", [](Bytes& f) { put32(f, 88, 7); });

    auto parts_edit = [&](const std::string& name, const std::string& expect, const std::string& why,
                          const std::function<void(Parts&)>& edit, const Bytes& base) {
        Parts p = split(base);
        edit(p);
        write(name, assemble(p), expect, why);
    };
    auto table_edit = [&](const std::string& name, const std::string& why, const std::function<void(Bytes&)>& edit) {
        Bytes f = smooth_file;
        edit(f);
        fix_header_crc(f);
        write(name, f, "INVALID_SECTION_TABLE", why);
    };
    table_edit("invalid_section_table_offset", "section 1 offset moved by 8 (a gap)",
               [](Bytes& f) { put64(f, 96 + 32 + 8, get64(f, 96 + 32 + 8) + 8); });
    table_edit("invalid_section_table_length", "section 1 length past the end of the file (counts larger than the payload)",
               [](Bytes& f) { put64(f, 96 + 32 + 16, uint64_t(1) << 62); });
    table_edit("invalid_section_table_reserved", "section 0 reserved word not zero", [](Bytes& f) { put32(f, 96 + 28, 1); });
    parts_edit("invalid_section_table_unknown_kind", "INVALID_SECTION_TABLE", "a required section of unknown kind 3",
               [](Parts& p) { p.sections.push_back({3, 0, Bytes(8, 0)}); }, smooth_file);
    parts_edit("invalid_section_table_no_channel", "INVALID_SECTION_TABLE", "channel section missing (an optional one instead)",
               [](Parts& p) { p.sections[1].kind = 0x80000000u; }, smooth_file);
    parts_edit("invalid_section_table_order", "INVALID_SECTION_TABLE", "channel before cells",
               [](Parts& p) { std::swap(p.sections[0], p.sections[1]); }, smooth_file);
    parts_edit("invalid_section_table_channel_index", "INVALID_SECTION_TABLE", "channel index 1 for the first channel",
               [](Parts& p) { p.sections[1].index = 1; }, smooth_file);
    {
        Bytes f = smooth_file;
        f[f.size() - 1] ^= 0x10;
        write("bad_section_checksum", f, "BAD_SECTION_CHECKSUM", "last byte of the channel flipped, CRC not fixed");
    }
    parts_edit("invalid_cells_length", "INVALID_CELLS", "cells section 12 bytes short",
               [](Parts& p) { p.sections[0].bytes.resize(p.sections[0].bytes.size() - 12); }, smooth_file);
    parts_edit("invalid_cells_voxel", "INVALID_CELLS", "a cell's voxel x equals gridDims[0]",
               [](Parts& p) { p.sections[0].bytes[12 * 3] = 16; p.sections[0].bytes[12 * 3 + 1] = 0; }, smooth_file);
    parts_edit("invalid_cells_duplicate", "INVALID_CELLS", "two cells in one voxel",
               [](Parts& p) { std::memcpy(&p.sections[0].bytes[12 * 5], &p.sections[0].bytes[12 * 4], 6); }, smooth_file);
    parts_edit("invalid_channel_value_count", "INVALID_CHANNEL", "valueCount one less than M(M+1)/2",
               [](Parts& p) { put64(p.sections[1].bytes, 16, get64(p.sections[1].bytes, 16) - 1); }, smooth_file);
    parts_edit("invalid_channel_value_count_overflow", "INVALID_CHANNEL", "valueCount 2^63 (index overflow)",
               [](Parts& p) { put64(p.sections[1].bytes, 16, uint64_t(1) << 63); }, smooth_file);
    parts_edit("invalid_channel_codec", "INVALID_CHANNEL", "codec 7",
               [](Parts& p) { put32(p.sections[1].bytes, 0, 7); }, smooth_file);
    parts_edit("invalid_channel_scale", "INVALID_CHANNEL", "scale -1",
               [](Parts& p) { put64(p.sections[1].bytes, 8, 0xBFF0000000000000ull); }, smooth_file);
    parts_edit("invalid_channel_max_error", "INVALID_CHANNEL", "maxError 16 (above 15)",
               [](Parts& p) { p.sections[1].bytes[26] = 16; }, smooth_file);
    parts_edit("invalid_channel_raw_max_error", "INVALID_CHANNEL", "maxError 1 with the RAW codec",
               [](Parts& p) { p.sections[1].bytes[26] = 1; }, lucent::encode_lut(raw16, lucent::LutCodec::raw));
    parts_edit("invalid_channel_name_nul", "INVALID_CHANNEL", "a NUL byte inside the name",
               [](Parts& p) { p.sections[1].bytes[33] = 0; }, smooth_file);
    const Bytes raw_file = lucent::encode_lut(raw16, lucent::LutCodec::raw);
    parts_edit("invalid_channel_raw_short", "INVALID_CHANNEL", "raw codes 2 bytes short of valueCount",
               [](Parts& p) { p.sections[1].bytes.resize(p.sections[1].bytes.size() - 2); }, raw_file);
    parts_edit("invalid_channel_raw_long", "INVALID_CHANNEL", "raw codes 2 bytes more than valueCount",
               [](Parts& p) { p.sections[1].bytes.push_back(0); p.sections[1].bytes.push_back(0); }, raw_file);
    // PRANS fields, at the start of the codec data (after the 32-byte
    // channel header and the padded name).
    const size_t codec_at = 32 + ((5 + 7) & ~size_t(7));  // name "glass"
    const size_t freq_end = codec_at + lucent::prans_freq_bytes;
    parts_edit("invalid_channel_stream_bytes", "INVALID_CHANNEL", "streamBytes larger than the data",
               [&](Parts& p) { put64(p.sections[1].bytes, freq_end, get64(p.sections[1].bytes, freq_end) + 2); }, smooth_file);
    parts_edit("invalid_channel_length_shift", "INVALID_CHANNEL", "lengthShift 0 with lengthMul set",
               [&](Parts& p) {
                   put32(p.sections[1].bytes, freq_end + 48, 1);
                   p.sections[1].bytes[freq_end + 52] = 0;
               }, smooth_file);
    parts_edit("corrupt_stream_frequencies", "CORRUPT_STREAM", "context 0's frequencies sum to 4097",
               [&](Parts& p) {
                   uint8_t* f0 = &p.sections[1].bytes[codec_at];
                   const uint32_t v = lucent::lut_detail::load_u16(f0) + 1;
                   f0[0] = uint8_t(v);
                   f0[1] = uint8_t(v >> 8);
               }, smooth_file);
    parts_edit("corrupt_stream_state", "CORRUPT_STREAM", "initial state 0 changed",
               [&](Parts& p) { put32(p.sections[1].bytes, freq_end + 16, get32(p.sections[1].bytes, freq_end + 16) ^ 0x5A5A00); },
               smooth_file);
    parts_edit("corrupt_stream_word", "CORRUPT_STREAM", "a stream word changed",
               [&](Parts& p) { p.sections[1].bytes[freq_end + 56 + 6] ^= 0xFF; }, smooth_file);
    // Codec 2: its header is 96 bytes longer (32 states), so the same
    // fields sit elsewhere after the states.
    const size_t states32_end = freq_end + 16 + 4 * 32;
    parts_edit("invalid_channel_prans32_short", "INVALID_CHANNEL", "codec 2 data shorter than its 1176-byte header",
               [&](Parts& p) { p.sections[1].bytes.resize(codec_at + 1100); }, noisy32_file);
    parts_edit("invalid_channel_prans32_stream_bytes", "INVALID_CHANNEL", "codec 2, streamBytes larger than the data",
               [&](Parts& p) { put64(p.sections[1].bytes, freq_end, get64(p.sections[1].bytes, freq_end) + 2); }, noisy32_file);
    parts_edit("invalid_channel_prans32_reserved", "INVALID_CHANNEL", "codec 2, a reserved byte after lengthShift not zero",
               [&](Parts& p) { p.sections[1].bytes[states32_end + 5] = 1; }, noisy32_file);
    parts_edit("corrupt_stream_prans32_state", "CORRUPT_STREAM", "codec 2, initial state 31 below 2^16",
               [&](Parts& p) { put32(p.sections[1].bytes, freq_end + 16 + 4 * 31, 0xFFFF); }, noisy32_file);
    parts_edit("corrupt_stream_prans32_word", "CORRUPT_STREAM", "codec 2, a stream word changed",
               [&](Parts& p) { p.sections[1].bytes[states32_end + 8 + 40] ^= 0xFF; }, noisy32_file);
    parts_edit("invalid_channel_prans32_as_prans", "INVALID_CHANNEL",
               "a codec 2 channel relabelled codec 1: its sizes do not add up with codec 1's 1080-byte header",
               [&](Parts& p) { put32(p.sections[1].bytes, 0, 1); }, noisy32_file);

    nlohmann::ordered_json doc = {{"format_version", 1}, {"cases", cases}};
    const std::string text = doc.dump(1) + "\n";
    lucent::write_file_bytes(dir + "/cases.json", Bytes(text.begin(), text.end()));
    std::printf("make_vectors: %zu cases in %s\n", cases.size(), dir.c_str());
    return 0;
}
