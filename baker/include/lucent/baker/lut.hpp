// lucent baker, stage 6: the LUT file, quantized, packed and encoded.
//
// The writer of format/SPEC.md; the reader is the runtime's lucent/lut.hpp.
// A LutContent holds what a .tlut stores: the grid, the cells in ID order
// with their representative points, and one channel of quantized codes per
// medium in packed order (lucent/packed.hpp). encode_lut() turns it into the
// file's bytes, deterministically: the same content gives the same bytes on
// every platform and thread count.
#pragma once

#include "lucent/baker/cells.hpp"
#include "lucent/baker/chords.hpp"
#include "lucent/baker/grid.hpp"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace lucent {

enum class LutCodec : uint32_t {
    raw = 0,      // codes as they are, little-endian
    prans = 1,    // predicted from decoded neighbours, residuals rANS coded, 8 interleaved states
    prans32 = 2,  // the same with 32 states: 96 header bytes per channel more, decodes faster with AVX2
};

struct LutCellRecord {
    std::array<uint16_t, 3> voxel{};
    // The representative point's place in its voxel, per axis in 1/65536 of
    // a voxel: point = origin + (voxel + offset / 65536) * voxel_size.
    std::array<uint16_t, 3> offset{};
};

struct LutChannel {
    std::string name;    // UTF-8, at most 255 bytes, no NUL
    double scale = 0.0;  // thickness of one code step, mesh units
    // packed_count(M) codes, one of the two by LutContent::bits.
    std::vector<uint8_t> codes8;
    std::vector<uint16_t> codes16;
};

constexpr size_t lut_max_light_directions = 65536;

// The fixed lights of a reduced table (fixed_lights.hpp), written as the
// optional LIGHTS section when directions is not empty.
struct LutLights {
    std::vector<std::array<double, 3>> directions;  // unit, towards the lights, mesh space
    double cone_degrees = 0.0;
};

struct LutContent {
    uint32_t bits = 8;  // 8 or 16
    Endpoints endpoints = Endpoints::surface;
    Grid grid;
    std::vector<LutCellRecord> cells;
    std::vector<LutChannel> channels;
    LutLights lights;  // empty: the table holds every pair
};

// The cells of a Cells result as stored: voxel coordinates and the chosen
// representative point. Throws Error(Status::unsupported) past the format's
// limits (65535 cells, grid sides of 65535).
std::vector<LutCellRecord> lut_cells(const Cells& cells, Endpoints endpoints);

// Quantizes thickness (mesh units) to codes of `bits` bits with the scale
// that maps the largest value to the largest code: code = round(d / scale),
// halves up, clamped to [0, 2^bits - 1]; negative and NaN values give 0.
LutChannel quantize_channel(const std::vector<float>& thickness, uint32_t bits, const std::string& name);

// The same scale, but each code any integer within `tolerance` code steps
// of d / scale (as quantize_channel reads d: NaN and negatives are 0,
// values past the largest code are the largest code): the one the PRANS
// predictor (format/SPEC.md 5.4.1 and 5.4.2, run over the codes chosen
// before it) expects where that is in reach, else the nearer end of the
// reach; the diagonal, and on channels of 2^20 entries or more the first
// column of each of the encoder's blocks, keep the nearest code. A chord
// without material (d of 0) may read up to the tolerance, like any other. More
// residuals are then zero, so the lossless codec usually stores fewer bits
// (not always: the size does not fall steadily with the tolerance), and
// the file is an ordinary lossless one: readers decode it at lossless
// speed and need not know. The error of a code against the
// thickness grows from half a code step to `tolerance` steps (within
// binary64 rounding). tolerance 0.5 gives quantize_channel's codes (the
// nearest, halves up). cells are the table's cells in ID order (the
// predictor's positions) and voxel_size the grid's. The codes do not
// depend on the thread count. With `kept` (a bit per packed index, bit
// k % 64 of word k / 64: a table reduced to fixed lights, fixed_lights.hpp)
// the entries without their bit are stored as 0 and the others chosen
// around them; the scale stays the whole table's. Throws
// Error(Status::usage) for bits other than 8 or 16, a tolerance below 0.5
// or above lut_max_code_tolerance or not a number, a thickness count other
// than packed_count(cells), or a `kept` too short for it.
constexpr double lut_max_code_tolerance = 255.0;
LutChannel quantize_channel_predictable(const std::vector<float>& thickness, uint32_t bits, const std::string& name,
                                        const std::vector<LutCellRecord>& cells, double voxel_size, double tolerance,
                                        const std::vector<uint64_t>* kept = nullptr);

// A mask of kept pairs (a table reduced to fixed lights, fixed_lights.hpp):
// packed index k is kept when bit k % 64 of word k / 64 is set.
inline bool pair_kept(const std::vector<uint64_t>& kept, uint64_t k) { return (kept[size_t(k / 64)] >> (k % 64)) & 1u; }
// Sets to 0 the codes of the pairs that `kept` drops (its size covers the
// channel's codes).
void drop_pairs(LutChannel& channel, uint32_t bits, const std::vector<uint64_t>& kept);

// A complete content from the stages' results: channel c named names[c],
// quantized by quantize_channel, or by quantize_channel_predictable when
// code_tolerance is above 0.5 or `kept` is given. It reads the table and
// copies none of it.
LutContent make_lut(const Cells& cells, Endpoints endpoints, const ChordTable& table, uint32_t bits,
                    const std::vector<std::string>& names, double code_tolerance = 0.5,
                    const std::vector<uint64_t>* kept = nullptr);
// The same, consuming the table: each float channel is released once it is
// quantized, so the peak is the float table plus one channel of codes.
LutContent make_lut(const Cells& cells, Endpoints endpoints, ChordTable&& table, uint32_t bits,
                    const std::vector<std::string>& names, double code_tolerance = 0.5,
                    const std::vector<uint64_t>* kept = nullptr);

// The .tlut bytes. max_error > 0 (prans and prans32 only, at most
// lut_max_code_error) is the near-lossless mode: every decoded code is
// within max_error of the content's, and the table gets smaller. Throws
// Error(Status::usage) when the content breaks the format's rules (counts,
// sizes, names).
std::vector<uint8_t> encode_lut(const LutContent& content, LutCodec codec = LutCodec::prans32, uint32_t max_error = 0);

// Writes bytes to path through a temporary file renamed over it, so a
// failed write never leaves a partial file. Throws Error(Status::io).
// The LIGHTS section of a .tlut that lut_load() accepted (empty directions
// when it has none). Throws Error(Status::invalid_input) for a LIGHTS
// section that breaks format/SPEC.md section 5.5.
LutLights read_lut_lights(const uint8_t* data, size_t size);

void write_file_bytes(const std::string& path, const std::vector<uint8_t>& bytes);

// Reads a whole file of at most max_bytes. Throws Error(Status::io) when it
// cannot be read, Error(Status::invalid_input) when it is larger.
std::vector<uint8_t> read_file_bytes(const std::string& path, uint64_t max_bytes = uint64_t(16) << 30);

// The bytes of one channel's PRANS data (the codec part of its section),
// exposed for the benchmark and the tests.
std::vector<uint8_t> prans_encode(const LutContent& content, size_t channel, uint32_t max_error = 0,
                                  LutCodec codec = LutCodec::prans32);

}  // namespace lucent
