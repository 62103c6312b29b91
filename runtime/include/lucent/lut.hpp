// lucent runtime: reading a thickness table (.tlut, format/SPEC.md).
//
// Header-only, C++17, standard library only. Include it anywhere; there is
// no implementation macro to define.
//
//     std::vector<uint8_t> bytes = ...;           // the whole file, or a bufferView
//     lucent::Lut lut;
//     lucent::LutResult r = lucent::lut_load(bytes.data(), bytes.size(), lut);
//     if (r != lucent::LutResult::ok) { puts(lucent::lut_result_name(r)); return; }
//     uint32_t a = lut.cell_of(entry_point), b = lut.cell_of(exit_point);
//     if (a != lucent::no_cell && b != lucent::no_cell) {
//         float d = lut.thickness(a, b, 0);       // mesh units
//         float t = lucent::transmittance(sigma, d);
//     }
//
// Steps, each usable alone:
//   lut_parse()  checks the header, the section table, every checksum and
//                every count against the bytes present; it allocates nothing
//                and keeps pointers into the caller's bytes (LutView).
//   lut_decode() decodes the cells and every channel into a Lut, which owns
//                its memory and no longer needs the input bytes. Its tables
//                take at most LutLimits::max_decoded_bytes (checked before
//                any allocation); decoding also uses a fixed 256 KiB of
//                codec tables, about 60 bytes per cell of scratch, and a
//                copy of a channel's extra bits (never more than the file).
//                Table memory is allocated without being written, so a
//                stream that fails early touches little of it; a valid,
//                highly compressible file can still ask for the whole cap,
//                so engines SHOULD set a cap that fits their budget.
//   Lut          answers cell_count(), grid(), cell_of(point), thickness(i,
//                j, channel) and codes(channel) (the packed table, for a
//                texture upload).
//
// Speed: the PRANS decoder has SSE2 passes where the compiler targets SSE2
// and, with GCC or Clang on x86-64, AVX2 passes chosen at run time where the
// CPU has AVX2 (codec 2, PRANS32, is built for them; define
// LUCENT_LUT_NO_AVX2 to leave them out). Every path gives the same codes.
//
// Safety: every function accepts any bytes. Sizes and offsets are checked
// with subtraction (never `offset + len > size`), all index math is 64-bit,
// and a failure leaves the output empty. Errors are reported by LutResult,
// never by exceptions, except std::bad_alloc when the system refuses memory
// below the caller's cap (lut_decode catches it and returns out_of_memory).
#pragma once

#include "lucent/packed.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <new>
#include <stdexcept>
#include <string>
#include <vector>

#if defined(__GNUC__) || defined(__clang__)
#define LUCENT_LUT_INLINE __attribute__((always_inline))
#else
#define LUCENT_LUT_INLINE
#endif

#if defined(__SSE2__) || defined(_M_X64)
#include <emmintrin.h>  // compiler-provided; the PRANS decoder's vector passes
#define LUCENT_LUT_SSE2 1
#endif

// GCC and Clang on x86-64 also build AVX2 versions of the PRANS decoder's
// passes (the token loop of codec 2; the length codes, contexts, deficits
// and codes of both codecs), used where the CPU has AVX2 (checked once at
// run time); the rest stays at the compiler's baseline. They compute the
// same values as the baseline code. Define LUCENT_LUT_NO_AVX2 to leave them
// out.
#if !defined(LUCENT_LUT_NO_AVX2) && defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>  // compiler-provided
#define LUCENT_LUT_AVX2 1
#define LUCENT_LUT_TARGET_AVX2 __attribute__((target("avx2")))
#endif

namespace lucent {

// The file format version this reader implements (format/SPEC.md, revision
// table). Independent of the library version in version.hpp.
constexpr uint32_t lut_format_version_1 = 1;
constexpr uint32_t lut_format_version = lut_format_version_1;

// The 12-byte identifier every .tlut starts with: «TLUT 1»\r\n\x1A\n.
constexpr uint8_t lut_identifier[12] = {0xAB, 'T', 'L', 'U', 'T', ' ', '1', 0xBB, '\r', '\n', 0x1A, '\n'};

constexpr size_t lut_header_bytes = 96;
constexpr size_t lut_section_entry_bytes = 32;
constexpr uint32_t lut_max_cells = 65535;
constexpr uint32_t lut_max_channels = 16;
constexpr uint32_t lut_max_sections = 64;
constexpr uint32_t lut_max_grid_dim = 65535;
constexpr double lut_max_coordinate = 1e30;  // the grid's extent, so points fit a float

constexpr uint32_t lut_section_cells = 1;
constexpr uint32_t lut_section_channel = 2;
// Optional (readers may skip it): the fixed lights a reduced table keeps the
// pairs of (format/SPEC.md section 5.5).
constexpr uint32_t lut_section_lights = 0x80000001u;
constexpr uint32_t lut_section_optional_bit = 0x80000000u;  // readers skip unknown kinds with this bit

constexpr uint32_t lut_codec_raw = 0;
constexpr uint32_t lut_codec_prans = 1;    // 8 interleaved rANS states
constexpr uint32_t lut_codec_prans32 = 2;  // the same codec with 32 states (SPEC.md 5.4.9), for vector decoders

constexpr uint8_t lut_endpoints_surface = 0;
constexpr uint8_t lut_endpoints_centre = 1;

// Constants of the PRANS codec (SPEC.md, "Codec 1: PRANS").
constexpr uint32_t prans_contexts = 16;
constexpr uint32_t prans_tokens = 32;
constexpr uint32_t prans_prob_bits = 12;
constexpr uint32_t prans_prob_total = 1u << prans_prob_bits;
constexpr uint32_t prans_state_low = 1u << 16;  // decoder states live in [2^16, 2^32)
constexpr uint32_t prans_max_states = 32;        // interleaved: entry k uses state k mod the codec's count
constexpr uint32_t prans_max_freq = prans_prob_total - 1;  // so an entry fits 12 bits
constexpr uint32_t prans_max_length_mul = (1u << 26) - 1;
constexpr uint32_t prans_max_length_shift = 52;
constexpr uint32_t lut_max_code_error = 15;  // near-lossless: decoded codes within this of the original
// The codec header: frequency tables (u16), stream bytes (u64), extra bytes
// (u64), the states (u32 each), the length multiplier (u32), the length
// shift (u8) and 3 reserved bytes.
constexpr size_t prans_freq_bytes = prans_contexts * prans_tokens * 2;

constexpr bool lut_codec_is_prans(uint32_t codec) { return codec == lut_codec_prans || codec == lut_codec_prans32; }
// The interleaved states of a PRANS codec: 8 (codec 1) or 32 (codec 2).
constexpr uint32_t prans_state_count(uint32_t codec) { return codec == lut_codec_prans32 ? 32u : 8u; }
// The bytes of the codec header before the word stream: 1080 (8 states) or
// 1176 (32 states).
constexpr size_t prans_header_bytes(uint32_t states) { return prans_freq_bytes + 16 + 4 * size_t(states) + 8; }

// The one result type of the runtime. The names returned by lut_result_name()
// are the spec's error names (SPEC.md, "Errors"), in the order a reader
// checks for them.
enum class LutResult : int {
    ok = 0,
    truncated,             // fewer bytes than the header says the file has
    bad_identifier,        // not a .tlut file
    unsupported_version,   // a .tlut of a format version this reader does not know
    trailing_bytes,        // more bytes than the header says the file has
    invalid_header,        // a header field out of its range
    bad_header_checksum,   // (checked once the section count is known; before the other fields)
    invalid_section_table, // sections out of order, overlapping, misaligned, missing or unknown
    bad_section_checksum,
    invalid_cells,         // cells section inconsistent with the header or the grid
    invalid_channel,       // channel section inconsistent (sizes, codec, scale)
    corrupt_stream,        // the coded data does not decode to exactly the table
    limit_exceeded,        // decoding would allocate more than LutLimits allows
    out_of_memory,
    invalid_argument,      // a null pointer with a non-zero size
};

inline const char* lut_result_name(LutResult r) {
    switch (r) {
        case LutResult::ok: return "OK";
        case LutResult::truncated: return "TRUNCATED";
        case LutResult::bad_identifier: return "BAD_IDENTIFIER";
        case LutResult::unsupported_version: return "UNSUPPORTED_VERSION";
        case LutResult::trailing_bytes: return "TRAILING_BYTES";
        case LutResult::invalid_header: return "INVALID_HEADER";
        case LutResult::bad_header_checksum: return "BAD_HEADER_CHECKSUM";
        case LutResult::invalid_section_table: return "INVALID_SECTION_TABLE";
        case LutResult::bad_section_checksum: return "BAD_SECTION_CHECKSUM";
        case LutResult::invalid_cells: return "INVALID_CELLS";
        case LutResult::invalid_channel: return "INVALID_CHANNEL";
        case LutResult::corrupt_stream: return "CORRUPT_STREAM";
        case LutResult::limit_exceeded: return "LIMIT_EXCEEDED";
        case LutResult::out_of_memory: return "OUT_OF_MEMORY";
        case LutResult::invalid_argument: return "INVALID_ARGUMENT";
    }
    return "UNKNOWN";
}

// ---------------------------------------------------------------------------
// Little-endian field access and CRC-32C, shared with the encoder.

namespace lut_detail {

inline uint16_t load_u16(const uint8_t* p) { return uint16_t(p[0] | (p[1] << 8)); }
inline uint32_t load_u32(const uint8_t* p) {
    return uint32_t(p[0]) | (uint32_t(p[1]) << 8) | (uint32_t(p[2]) << 16) | (uint32_t(p[3]) << 24);
}
inline uint64_t load_u64(const uint8_t* p) { return uint64_t(load_u32(p)) | (uint64_t(load_u32(p + 4)) << 32); }
// Finiteness and sign from the bits, so that -ffast-math (which lets a
// compiler assume std::isfinite is true) cannot switch the checks off.
inline bool finite_f64(double d) {
    uint64_t u;
    std::memcpy(&u, &d, sizeof u);
    return ((u >> 52) & 0x7FF) != 0x7FF;
}
inline bool negative_f64(double d) {  // below zero; -0.0 is not
    uint64_t u;
    std::memcpy(&u, &d, sizeof u);
    return (u >> 63) != 0 && (u << 1) != 0;
}

inline double load_f64(const uint8_t* p) {
    const uint64_t u = load_u64(p);
    double d;
    std::memcpy(&d, &u, sizeof d);
    return d;
}

// CRC-32C (Castagnoli, reflected polynomial 0x82F63B78), slicing by 8.
struct Crc32cTables {
    uint32_t t[8][256];
    Crc32cTables() {
        for (uint32_t n = 0; n < 256; ++n) {
            uint32_t c = n;
            for (int k = 0; k < 8; ++k) c = (c & 1) ? (c >> 1) ^ 0x82F63B78u : c >> 1;
            t[0][n] = c;
        }
        for (uint32_t n = 0; n < 256; ++n)
            for (int s = 1; s < 8; ++s) t[s][n] = (t[s - 1][n] >> 8) ^ t[0][t[s - 1][n] & 0xFF];
    }
};

inline const Crc32cTables& crc32c_tables() {
    static const Crc32cTables tables;
    return tables;
}

// Continues a CRC-32C: crc32c_update(0, ...) starts one; the value is the
// final (already inverted) CRC, so calls chain over consecutive pieces.
inline uint32_t crc32c_update(uint32_t crc, const uint8_t* p, size_t n) {
    const auto& T = crc32c_tables().t;
    uint32_t c = ~crc;
    while (n >= 8) {
        const uint32_t lo = load_u32(p) ^ c, hi = load_u32(p + 4);
        c = T[7][lo & 0xFF] ^ T[6][(lo >> 8) & 0xFF] ^ T[5][(lo >> 16) & 0xFF] ^ T[4][lo >> 24] ^
            T[3][hi & 0xFF] ^ T[2][(hi >> 8) & 0xFF] ^ T[1][(hi >> 16) & 0xFF] ^ T[0][hi >> 24];
        p += 8;
        n -= 8;
    }
    while (n--) c = (c >> 8) ^ T[0][(c ^ *p++) & 0xFF];
    return ~c;
}

inline uint64_t align8(uint64_t v) { return (v + 7) & ~uint64_t(7); }

// Number of bits needed for v (0 for 0), at most 32.
inline uint32_t bit_length(uint32_t v) {
#if defined(__GNUC__) || defined(__clang__)
    return v ? 32u - uint32_t(__builtin_clz(v)) : 0u;
#else
    uint32_t n = 0;
    while (v) { v >>= 1; ++n; }
    return n;
#endif
}

// Token of a zigzagged residual u (SPEC.md, "Residual tokens"): u itself
// below 16, else 12 + floor(log2 u) followed by floor(log2 u) extra bits.
inline uint32_t prans_token(uint32_t u) { return u < 16 ? u : 11 + bit_length(u); }

// The integer position of a cell for the length predictor, in 1/256 voxel.
inline std::array<int64_t, 3> prans_position(const uint8_t* cell_record) {
    std::array<int64_t, 3> p;
    for (size_t a = 0; a < 3; ++a)
        p[a] = (int64_t(load_u16(cell_record + 2 * a)) << 8) + (load_u16(cell_record + 6 + 2 * a) >> 8);
    return p;
}

// The predicted code of the chord's full length (SPEC.md, "Length
// prediction"): floor of the correctly rounded binary64 square root of the
// exact integer squared distance (below 2^51), times mul, rounded at shift
// bits, at most max_code. mul = 0 turns the predictor off; otherwise
// mul < 2^26 and 1 <= shift <= 52, which keeps every step exact in binary64
// (the decoder computes it that way, two cells at a time).
inline uint32_t prans_length_code(const std::array<int64_t, 3>& p, const std::array<int64_t, 3>& q, uint32_t mul,
                                  uint32_t shift, uint32_t max_code) {
    if (mul == 0) return 0;
    const int64_t dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
    const int64_t n = dx * dx + dy * dy + dz * dz;  // < 2^51, exact as a double
    const uint64_t len = uint64_t(int64_t(std::sqrt(double(n))));
    const uint64_t code = (len * mul + (uint64_t(1) << (shift - 1))) >> shift;
    return code < max_code ? uint32_t(code) : max_code;
}

// The context of entry (i, j) from the previous column's deficits prev
// (SPEC.md, "Contexts"): the bit length of the local activity |b - c| +
// |d - b|, at most 15, with b = prev[i], c = prev[i - 1] and d = prev[i + 1]
// where they exist (else b). The diagonal entry (i = j) has context 0. It
// depends only on column j - 1, never on the entry just decoded, so the
// entropy decoder does not wait for the value reconstruction.
inline uint32_t prans_activity_context(int32_t b, int32_t c, int32_t d) {
    // Deficits are within +-2^17, so the sum fits an int32.
    const int32_t g = std::abs(b - c) + std::abs(d - b);
    return bit_length(uint32_t(g < 0x7FFF ? g : 0x7FFF));  // <= 15
}
inline uint32_t prans_context(const int32_t* prev, uint32_t i, uint32_t j) {
    if (i >= j) return 0;
    const int32_t b = prev[i];
    const int32_t c = i > 0 ? prev[i - 1] : b;
    const int32_t d = i + 1 < j ? prev[i + 1] : b;
    return prans_activity_context(b, c, d);
}

// The prediction of the deficit of entry (i, j) (SPEC.md, "Prediction"):
// the plane through its three decoded neighbours, a + b - c, with a the
// entry before in the same column, b the same row of the previous column
// and c their diagonal neighbour; b alone at the top of a column (i = 0),
// and 0 on the diagonal (a chord from a cell to itself has no length).
// Along a column the prediction error a - c carries over, so a decoder
// needs only a running sum (see prans_decode).
inline int32_t prans_predict(const int32_t* cur, const int32_t* prev, uint32_t i, uint32_t j) {
    if (i == j) return 0;
    if (i == 0) return prev[0];
    return cur[i - 1] + prev[i] - prev[i - 1];
}

struct PransParams {
    uint64_t stream_bytes = 0, extra_bytes = 0;
    uint32_t state_count = 8;  // 8 or 32
    uint32_t state[prans_max_states] = {};
    uint32_t length_mul = 0, length_shift = 0;
};

// The header fields of a PRANS channel's data of `codec` (at least
// prans_header_bytes() bytes, checked by the caller).
inline PransParams prans_params(const uint8_t* data, uint32_t codec) {
    const uint8_t* q = data + prans_freq_bytes;
    PransParams p;
    p.state_count = prans_state_count(codec);
    p.stream_bytes = load_u64(q);
    p.extra_bytes = load_u64(q + 8);
    for (uint32_t k = 0; k < p.state_count; ++k) p.state[k] = load_u32(q + 16 + 4 * k);
    p.length_mul = load_u32(q + 16 + 4 * p.state_count);
    p.length_shift = q[20 + 4 * p.state_count];
    return p;
}

inline uint32_t zigzag(int32_t r) { return r >= 0 ? uint32_t(r) * 2u : uint32_t(-(r + 1)) * 2u + 1u; }
inline int32_t unzigzag(uint32_t u) { return (u & 1) ? -int32_t(u >> 1) - 1 : int32_t(u >> 1); }

}  // namespace lut_detail

// ---------------------------------------------------------------------------
// Parsing.

struct LutGrid {
    std::array<double, 3> origin{};  // minimum corner of voxel (0, 0, 0), mesh units
    double voxel_size = 0.0;
    std::array<uint32_t, 3> dims{};
};

// One channel (one medium) as stored: points into the parsed bytes.
struct LutChannelView {
    uint32_t codec = 0;
    uint32_t max_error = 0;  // 0: lossless; else near-lossless, codes within this of the bake's
    double scale = 0.0;  // thickness of one code step, mesh units
    std::string name;    // UTF-8, may be empty
    const uint8_t* data = nullptr;  // the codec's bytes
    uint64_t data_bytes = 0;
    uint64_t section_bytes = 0;
};

// What lut_parse() learned: all counts checked, nothing decoded yet.
struct LutView {
    uint32_t format_version = 0;
    uint32_t cell_count = 0;
    uint32_t channel_count = 0;
    uint32_t bits = 0;  // 8 or 16
    uint8_t endpoints = 0;
    LutGrid grid;
    uint64_t file_bytes = 0;
    const uint8_t* cells = nullptr;  // cell_count * 12 bytes
    std::vector<LutChannelView> channels;
    uint32_t skipped_sections = 0;  // optional sections this reader does not know
};

namespace lut_detail {
inline LutResult parse(const void* data, size_t size, LutView& out) {
    using namespace lut_detail;
    out = LutView{};
    if (data == nullptr && size != 0) return LutResult::invalid_argument;
    const uint8_t* p = static_cast<const uint8_t*>(data);

    // 1. Identifier and version, before any other field: a later version may
    // lay the header out differently.
    const size_t id_bytes = size < sizeof lut_identifier ? size : sizeof lut_identifier;
    if (id_bytes != 0 && std::memcmp(p, lut_identifier, id_bytes) != 0) return LutResult::bad_identifier;
    if (size < lut_header_bytes) return LutResult::truncated;
    const uint32_t version = load_u32(p + 12);
    if (version != lut_format_version_1) return LutResult::unsupported_version;

    // 2. Length: every prefix of a file is "truncated", whatever it cuts.
    const uint64_t file_bytes = load_u64(p + 72);
    if (file_bytes > size) return LutResult::truncated;
    if (file_bytes < size) return LutResult::trailing_bytes;

    // 3. The section table's extent, then the checksum over the header and
    // the table, then the other header fields.
    const uint32_t section_count = load_u32(p + 36);
    if (section_count < 2 || section_count > lut_max_sections) return LutResult::invalid_header;
    const uint64_t table_bytes = lut_header_bytes + uint64_t(section_count) * lut_section_entry_bytes;
    if (table_bytes > file_bytes) return LutResult::invalid_header;
    uint32_t crc = crc32c_update(0, p, 92);
    crc = crc32c_update(crc, p + lut_header_bytes, size_t(table_bytes - lut_header_bytes));
    if (crc != load_u32(p + 92)) return LutResult::bad_header_checksum;

    const uint32_t cell_count = load_u32(p + 16);
    const uint32_t channel_count = load_u16(p + 20);
    const uint32_t bits = p[22];
    const uint8_t endpoints = p[23];
    LutGrid grid;
    for (int a = 0; a < 3; ++a) grid.dims[size_t(a)] = load_u32(p + 24 + 4 * a);
    for (int a = 0; a < 3; ++a) grid.origin[size_t(a)] = load_f64(p + 40 + 8 * a);
    grid.voxel_size = load_f64(p + 64);
    const uint32_t flags = load_u32(p + 80);
    const uint32_t reserved0 = load_u32(p + 84), reserved1 = load_u32(p + 88);
    bool ok = cell_count >= 1 && cell_count <= lut_max_cells && channel_count >= 1 &&
              channel_count <= lut_max_channels && (bits == 8 || bits == 16) &&
              (endpoints == lut_endpoints_surface || endpoints == lut_endpoints_centre) && flags == 0 &&
              reserved0 == 0 && reserved1 == 0 && finite_f64(grid.voxel_size) && grid.voxel_size > 0.0;
    // The grid lies within +-1e30 (SPEC.md 3.2), so every point fits a float.
    for (int a = 0; a < 3; ++a) {
        const double lo = grid.origin[size_t(a)];
        ok = ok && grid.dims[size_t(a)] >= 1 && grid.dims[size_t(a)] <= lut_max_grid_dim && finite_f64(lo) &&
             std::fabs(lo) <= lut_max_coordinate &&
             std::fabs(lo + grid.voxel_size * grid.dims[size_t(a)]) <= lut_max_coordinate;
    }
    if (!ok) return LutResult::invalid_header;

    // 5. Section table: sections follow each other in table order, each at the
    // next multiple of 8, and the last one ends the file.
    struct Entry {
        uint32_t kind;
        uint64_t offset, length;
        uint32_t crc;
    };
    Entry entries[lut_max_sections];
    uint64_t cursor = table_bytes;
    uint32_t cells_sections = 0, channel_sections = 0;
    for (uint32_t s = 0; s < section_count; ++s) {
        const uint8_t* e = p + lut_header_bytes + size_t(s) * lut_section_entry_bytes;
        Entry& en = entries[s];
        en.kind = load_u32(e);
        const uint32_t index = load_u32(e + 4);
        en.offset = load_u64(e + 8);
        en.length = load_u64(e + 16);
        en.crc = load_u32(e + 24);
        const uint32_t reserved = load_u32(e + 28);
        if (reserved != 0 || en.offset != align8(cursor) || en.offset > file_bytes ||
            en.length > file_bytes - en.offset)
            return LutResult::invalid_section_table;
        for (uint64_t pad = cursor; pad < en.offset; ++pad)
            if (p[pad] != 0) return LutResult::invalid_section_table;
        cursor = en.offset + en.length;
        if (en.kind == lut_section_cells) {
            if (s != 0 || index != 0) return LutResult::invalid_section_table;
            ++cells_sections;
        } else if (en.kind == lut_section_channel) {
            if (index != channel_sections) return LutResult::invalid_section_table;
            ++channel_sections;
        } else if ((en.kind & lut_section_optional_bit) == 0) {
            return LutResult::invalid_section_table;
        } else if (index != 0) {
            return LutResult::invalid_section_table;
        }
    }
    if (cursor != file_bytes || cells_sections != 1 || channel_sections != channel_count)
        return LutResult::invalid_section_table;

    // 6. Section checksums.
    for (uint32_t s = 0; s < section_count; ++s)
        if (crc32c_update(0, p + entries[s].offset, size_t(entries[s].length)) != entries[s].crc)
            return LutResult::bad_section_checksum;

    // 7. Cells: the section's size is exactly that of the header's count.
    if (entries[0].length / 12 != cell_count || entries[0].length % 12 != 0) return LutResult::invalid_cells;

    // 8. Channels.
    const uint64_t values = packed_count(cell_count);
    const uint64_t code_bytes = bits / 8;
    std::vector<LutChannelView> channels;
    channels.reserve(channel_count);
    for (uint32_t s = 1; s < section_count; ++s) {
        if (entries[s].kind != lut_section_channel) {
            ++out.skipped_sections;
            continue;
        }
        const uint8_t* c = p + entries[s].offset;
        const uint64_t len = entries[s].length;
        if (len < 32) return LutResult::invalid_channel;
        LutChannelView ch;
        ch.codec = load_u32(c);
        const uint32_t ch_flags = load_u32(c + 4);
        ch.scale = load_f64(c + 8);
        const uint64_t value_count = load_u64(c + 16);
        const uint32_t name_bytes = load_u16(c + 24);
        const uint32_t max_error = c[26];
        const uint32_t ch_reserved = uint32_t(c[27]) | load_u32(c + 28);
        if (ch_flags != 0 || max_error > lut_max_code_error || (max_error != 0 && !lut_codec_is_prans(ch.codec)) ||
            ch_reserved != 0 || value_count != values ||
            !finite_f64(ch.scale) || negative_f64(ch.scale) || name_bytes > 255)
            return LutResult::invalid_channel;
        const uint64_t head = align8(32 + uint64_t(name_bytes));
        if (head > len) return LutResult::invalid_channel;
        ch.max_error = max_error;
        ch.name.assign(reinterpret_cast<const char*>(c + 32), name_bytes);
        if (ch.name.find('\0') != std::string::npos) return LutResult::invalid_channel;
        for (uint64_t pad = 32 + name_bytes; pad < head; ++pad)
            if (c[pad] != 0) return LutResult::invalid_channel;
        ch.data = c + head;
        ch.data_bytes = len - head;
        ch.section_bytes = len;
        if (ch.codec == lut_codec_raw) {
            if (ch.data_bytes / code_bytes != values || ch.data_bytes % code_bytes != 0)
                return LutResult::invalid_channel;
        } else if (lut_codec_is_prans(ch.codec)) {
            const size_t fixed_bytes = prans_header_bytes(prans_state_count(ch.codec));
            if (ch.data_bytes < fixed_bytes) return LutResult::invalid_channel;
            const PransParams prm = prans_params(ch.data, ch.codec);
            const uint8_t* q = ch.data + fixed_bytes - 3;
            const bool reserved_zero = q[0] == 0 && q[1] == 0 && q[2] == 0;
            const bool length_ok = prm.length_mul == 0 ? prm.length_shift == 0
                                                       : (prm.length_mul <= prans_max_length_mul && prm.length_shift >= 1 &&
                                                          prm.length_shift <= prans_max_length_shift);
            const uint64_t rest = ch.data_bytes - fixed_bytes;
            if (prm.stream_bytes > rest || prm.extra_bytes != rest - prm.stream_bytes || prm.stream_bytes % 2 != 0 ||
                !reserved_zero || !length_ok)
                return LutResult::invalid_channel;
        } else {
            return LutResult::invalid_channel;
        }
        channels.push_back(std::move(ch));
    }

    out.format_version = version;
    out.cell_count = cell_count;
    out.channel_count = channel_count;
    out.bits = bits;
    out.endpoints = endpoints;
    out.grid = grid;
    out.file_bytes = file_bytes;
    out.cells = p + entries[0].offset;
    out.channels = std::move(channels);
    return LutResult::ok;
}
}  // namespace lut_detail

inline LutResult lut_parse(const void* data, size_t size, LutView& out) {
    try {
        return lut_detail::parse(data, size, out);
    } catch (const std::bad_alloc&) {  // channel names and the channel list
        out = LutView{};
        return LutResult::out_of_memory;
    }
}

// ---------------------------------------------------------------------------
// Decoding.

struct LutLimits {
    // Most bytes lut_decode() may allocate for cells and tables; 0 means the
    // default of 8 GiB (less on 32-bit targets: half the address space). A
    // table of M cells, C channels and B bits needs C * M(M+1)/2 * B/8
    // bytes, plus 48 bytes per cell.
    uint64_t max_decoded_bytes = 0;
};

struct LutCell {
    std::array<uint16_t, 3> voxel{};
    // Representative point, mesh units: origin + (voxel + offset / 65536) *
    // voxel_size with one rounding (a fused multiply-add), the same on
    // every platform.
    std::array<double, 3> point{};
};

class Lut;
namespace lut_detail {
inline LutResult decode(const LutView& view, Lut& out, const LutLimits& limits, bool use_avx2);
}

class Lut {
public:
    uint32_t cell_count() const { return uint32_t(cells_.size()); }
    uint32_t channel_count() const { return uint32_t(scales_.size()); }
    uint32_t bits() const { return bits_; }
    uint8_t endpoints() const { return endpoints_; }
    const LutGrid& grid() const { return grid_; }
    const std::vector<LutCell>& cells() const { return cells_; }
    const std::string& channel_name(uint32_t c) const { return names_[c]; }
    double scale(uint32_t c) const { return scales_[c]; }

    // The packed codes of channel c: packed_count(M) entries, entry
    // packed_index(i, j), as uint8_t (bits() == 8) or uint16_t in host byte
    // order (bits() == 16). Ready for an R8UI or R16UI texture (texel k at
    // (k % W, k / W)).
    const void* codes(uint32_t c) const {
        return bits_ == 8 ? static_cast<const void*>(codes8_[c].get()) : static_cast<const void*>(codes16_[c].get());
    }
    // Bytes of codes(c); the same for every channel.
    uint64_t code_bytes(uint32_t /*c*/ = 0) const { return packed_count(cell_count()) * (bits_ / 8); }

    // The stored code of chord (i, j) in channel c; i and j in either order.
    // Preconditions: i, j < cell_count(), c < channel_count().
    uint32_t code(uint32_t i, uint32_t j, uint32_t c) const {
        const size_t k = size_t(packed_index(i, j));
        return bits_ == 8 ? codes8_[c][k] : codes16_[c][k];
    }
    // Thickness of chord (i, j) in medium c, mesh units: code * scale.
    float thickness(uint32_t i, uint32_t j, uint32_t c = 0) const { return float(code(i, j, c) * scales_[c]); }

    // The voxel of p, or false when p is outside the grid or not finite.
    bool voxel_of(const std::array<double, 3>& p, std::array<uint32_t, 3>& voxel) const {
        std::array<int64_t, 3> v;
        if (!grid_voxel(p, 0, v)) return false;
        for (size_t a = 0; a < 3; ++a) voxel[a] = uint32_t(v[a]);
        return true;
    }
    // The cell of the voxel holding p; when that voxel has no cell (or p is
    // just outside the grid), the cell whose representative point is nearest
    // p among the voxels up to `radius` voxels away on every axis (ties:
    // lowest ID); no_cell when there is none. A point on a curved surface
    // can fall in a voxel between cells, and a point rounded to float can
    // fall just outside its voxel, which is why the default looks one voxel
    // around. The search costs min((2 radius + 1)^3, cell_count()) steps.
    uint32_t cell_of(const std::array<double, 3>& p, uint32_t radius = 1) const {
        std::array<int64_t, 3> v;
        if (!grid_voxel(p, radius, v)) return no_cell;
        const bool inside = v[0] >= 0 && v[1] >= 0 && v[2] >= 0 && v[0] < int64_t(grid_.dims[0]) &&
                            v[1] < int64_t(grid_.dims[1]) && v[2] < int64_t(grid_.dims[2]);
        if (inside) {
            const uint32_t direct = cell_at({uint32_t(v[0]), uint32_t(v[1]), uint32_t(v[2])});
            if (direct != no_cell || radius == 0) return direct;
        }
        if (radius == 0) return no_cell;
        // The search box, clipped to the grid.
        std::array<int64_t, 3> lo, hi;
        uint64_t volume = 1;
        for (size_t a = 0; a < 3; ++a) {
            lo[a] = std::max<int64_t>(v[a] - int64_t(radius), 0);
            hi[a] = std::min<int64_t>(v[a] + int64_t(radius), int64_t(grid_.dims[a]) - 1);
            if (lo[a] > hi[a]) return no_cell;
            volume *= uint64_t(hi[a] - lo[a] + 1);
        }
        uint32_t best = no_cell;
        double best_d2 = 0.0;
        auto offer = [&](uint32_t id) {
            const std::array<double, 3>& q = cells_[id].point;
            const double dx = q[0] - p[0], dy = q[1] - p[1], dz = q[2] - p[2];
            const double d2 = std::fma(dz, dz, std::fma(dy, dy, dx * dx));
            if (best == no_cell || d2 < best_d2 || (d2 == best_d2 && id < best)) {
                best = id;
                best_d2 = d2;
            }
        };
        if (volume > cells_.size()) {
            // A wide radius: every cell once is cheaper than every voxel.
            for (uint32_t id = 0; id < cells_.size(); ++id) {
                const std::array<uint16_t, 3>& w = cells_[id].voxel;
                if (w[0] >= lo[0] && w[0] <= hi[0] && w[1] >= lo[1] && w[1] <= hi[1] && w[2] >= lo[2] && w[2] <= hi[2])
                    offer(id);
            }
            return best;
        }
        for (int64_t z = lo[2]; z <= hi[2]; ++z)
            for (int64_t y = lo[1]; y <= hi[1]; ++y)
                for (int64_t x = lo[0]; x <= hi[0]; ++x) {
                    const uint32_t id = cell_at({uint32_t(x), uint32_t(y), uint32_t(z)});
                    if (id != no_cell) offer(id);
                }
        return best;
    }
    uint32_t cell_of(const std::array<float, 3>& p, uint32_t radius = 1) const {
        return cell_of(std::array<double, 3>{double(p[0]), double(p[1]), double(p[2])}, radius);
    }
    // The cell of a voxel, or no_cell.
    uint32_t cell_at(const std::array<uint32_t, 3>& voxel) const {
        const uint64_t key = voxel_key(voxel);
        auto it = std::lower_bound(by_voxel_.begin(), by_voxel_.end(), key,
                                   [](const std::pair<uint64_t, uint32_t>& e, uint64_t k) { return e.first < k; });
        return (it != by_voxel_.end() && it->first == key) ? it->second : no_cell;
    }

private:
    friend LutResult lut_detail::decode(const LutView& view, Lut& out, const LutLimits& limits, bool use_avx2);
    // The voxel coordinates of p, which may lie up to `margin` voxels
    // outside the grid; false for a point further out or not finite.
    bool grid_voxel(const std::array<double, 3>& p, uint32_t margin, std::array<int64_t, 3>& v) const {
        for (size_t a = 0; a < 3; ++a) {
            if (!lut_detail::finite_f64(p[a])) return false;
            // 2^-24 voxel of slack: a point on a voxel's lower face (a cell
            // record with offset 0) can come out a rounding error below it
            // and still belongs to that voxel. Offsets are 2^-16 apart.
            const double u = (p[a] - grid_.origin[a]) / grid_.voxel_size + 0x1p-24;
            if (!(u >= -double(margin)) || !(u < double(grid_.dims[a]) + double(margin))) return false;
            v[a] = int64_t(std::floor(u));
        }
        return true;
    }
    uint64_t voxel_key(const std::array<uint32_t, 3>& v) const {
        return (uint64_t(v[2]) * grid_.dims[1] + v[1]) * grid_.dims[0] + v[0];
    }

    uint32_t bits_ = 0;
    uint8_t endpoints_ = 0;
    LutGrid grid_;
    std::vector<LutCell> cells_;
    std::vector<std::pair<uint64_t, uint32_t>> by_voxel_;  // sorted voxel key -> cell
    std::vector<double> scales_;
    std::vector<std::string> names_;
    // Allocated with new[] and not value-initialized: pages are touched only
    // as decoding writes them.
    std::vector<std::unique_ptr<uint8_t[]>> codes8_;
    std::vector<std::unique_ptr<uint16_t[]>> codes16_;
};

namespace lut_detail {

// Decode table of one channel: per context and slot one 32-bit entry,
// freq << 20 | (slot - cum) << 8 | low, so a symbol costs one load. low is
// the residual plus 8 for the 16 direct tokens (their residuals are -8..7)
// and the token itself (16..31) for those with extra bits. An unused
// context maps every slot to 255, which no stream may contain.
inline bool prans_build_table(const uint8_t* freq_bytes, std::vector<uint32_t>& table) {
    table.assign(size_t(prans_contexts) * prans_prob_total, 255u);
    for (uint32_t ctx = 0; ctx < prans_contexts; ++ctx) {
        uint32_t sum = 0;
        for (uint32_t s = 0; s < prans_tokens; ++s) {
            const uint32_t f = load_u16(freq_bytes + 2 * (ctx * prans_tokens + s));
            if (f > prans_max_freq) return false;
            sum += f;
        }
        if (sum == 0) continue;
        if (sum != prans_prob_total) return false;
        uint32_t* row = table.data() + size_t(ctx) * prans_prob_total;
        uint32_t cum = 0;
        for (uint32_t s = 0; s < prans_tokens; ++s) {
            const uint32_t f = load_u16(freq_bytes + 2 * (ctx * prans_tokens + s));
            const uint32_t low = s < 16 ? uint32_t(unzigzag(s) + 8) : s;
            for (uint32_t k = 0; k < f; ++k) row[cum + k] = (f << 20) | (k << 8) | low;
            cum += f;
        }
    }
    return true;
}

// The length codes of chords (i, j) for one column j: the binary64 form of
// prans_length_code(), exact under its limits on mul and shift (so a
// contracted multiply-add gives the same value).
struct PransLengthColumn {
    const double *px, *py, *pz;  // cell positions (prans_position), by cell
    double qx, qy, qz;           // cell j's
    double mul, half, inv, top;
    bool on;                     // mul != 0

    PransLengthColumn(const double* x, const double* y, const double* z, uint32_t j, uint32_t length_mul,
                      uint32_t shift, uint32_t max_code)
        : px(x), py(y), pz(z), qx(x[j]), qy(y[j]), qz(z[j]), mul(double(length_mul)),
          half(length_mul ? std::ldexp(1.0, int(shift) - 1) : 0.0), inv(std::ldexp(1.0, -int(shift))),
          top(double(max_code)), on(length_mul != 0) {}

    int32_t code(uint32_t i) const {
        if (!on) return 0;
        const double dx = px[i] - qx, dy = py[i] - qy, dz = pz[i] - qz;
        const double root = std::floor(std::sqrt(dx * dx + dy * dy + dz * dz));
        return int32_t(std::min(std::floor((root * mul + half) * inv), top));
    }
#if LUCENT_LUT_SSE2
    // Chords i .. i + 3, as four int32 lanes.
    __m128i code4(uint32_t i) const {
        if (!on) return _mm_setzero_si128();
        const __m128d vx = _mm_set1_pd(qx), vy = _mm_set1_pd(qy), vz = _mm_set1_pd(qz);
        auto two = [&](uint32_t at) LUCENT_LUT_INLINE {
            const __m128d dx = _mm_sub_pd(_mm_loadu_pd(px + at), vx);
            const __m128d dy = _mm_sub_pd(_mm_loadu_pd(py + at), vy);
            const __m128d dz = _mm_sub_pd(_mm_loadu_pd(pz + at), vz);
            // Each square is below 2^48 and the sum below 2^50: exact.
            const __m128d n = _mm_add_pd(_mm_add_pd(_mm_mul_pd(dx, dx), _mm_mul_pd(dy, dy)), _mm_mul_pd(dz, dz));
            const __m128d root = _mm_cvtepi32_pd(_mm_cvttpd_epi32(_mm_sqrt_pd(n)));  // floor, as the root is >= 0
            const __m128d c = _mm_min_pd(
                _mm_mul_pd(_mm_add_pd(_mm_mul_pd(root, _mm_set1_pd(mul)), _mm_set1_pd(half)), _mm_set1_pd(inv)),
                _mm_set1_pd(top));
            return _mm_cvttpd_epi32(c);  // floor of a value >= 0, in the two low lanes
        };
        return _mm_unpacklo_epi64(two(i), two(i + 2));
    }
#endif
};

#if LUCENT_LUT_AVX2
// True where the CPU runs AVX2 code (asked once).
inline bool prans_cpu_has_avx2() {
    static const bool has = __builtin_cpu_supports("avx2") != 0;
    return has;
}

// prans_length_column() four chords at a time: the same operations as
// code4(), so the same values.
LUCENT_LUT_TARGET_AVX2 inline void prans_length_column_avx2(const PransLengthColumn& lc, uint32_t j, int32_t* len) {
    if (!lc.on) {
        std::fill(len, len + j + 1, 0);
        return;
    }
    const __m256d vx = _mm256_set1_pd(lc.qx), vy = _mm256_set1_pd(lc.qy), vz = _mm256_set1_pd(lc.qz);
    const __m256d mul = _mm256_set1_pd(lc.mul), half = _mm256_set1_pd(lc.half), inv = _mm256_set1_pd(lc.inv),
                  top = _mm256_set1_pd(lc.top);
    uint32_t i = 0;
    for (; i + 4 <= j + 1; i += 4) {
        const __m256d dx = _mm256_sub_pd(_mm256_loadu_pd(lc.px + i), vx);
        const __m256d dy = _mm256_sub_pd(_mm256_loadu_pd(lc.py + i), vy);
        const __m256d dz = _mm256_sub_pd(_mm256_loadu_pd(lc.pz + i), vz);
        const __m256d n = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), _mm256_mul_pd(dz, dz));
        const __m256d root = _mm256_round_pd(_mm256_sqrt_pd(n), _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC);
        const __m256d c = _mm256_min_pd(_mm256_mul_pd(_mm256_add_pd(_mm256_mul_pd(root, mul), half), inv), top);
        _mm_storeu_si128(reinterpret_cast<__m128i*>(len + i), _mm256_cvttpd_epi32(c));
    }
    for (; i <= j; ++i) len[i] = lc.code(i);
}

// For each 8-bit mask of lanes that take a word, the index among the
// loaded words of each lane's word: lane l takes word popcount(mask & ((1 <<
// l) - 1)), so the words go to the lanes in lane (entry) order.
struct PransWordSpread {
    alignas(32) int32_t lane[256][8];
    PransWordSpread() {
        for (uint32_t m = 0; m < 256; ++m) {
            int32_t next = 0;
            for (uint32_t l = 0; l < 8; ++l) lane[m][l] = (m >> l) & 1 ? next++ : 0;
        }
    }
};
inline const PransWordSpread& prans_word_spread() {
    static const PransWordSpread spread;
    return spread;
}

// Eight consecutive entries of codec 2, k .. k + 7 with k a multiple of 8,
// states s (lane l is state (k + l) mod 32): prans_step() in eight lanes.
// The lanes that need a word take the next words in lane order, which is
// the spec's entry order; w must have 16 readable bytes. Returns the table
// words.
LUCENT_LUT_TARGET_AVX2 LUCENT_LUT_INLINE inline __m256i prans_step8_avx2(__m256i& s, const uint8_t*& w, const uint32_t* entries,
                                                                     const uint16_t* row, const PransWordSpread& spread) {
    const __m256i slot_mask = _mm256_set1_epi32(int32_t(prans_prob_total - 1));
    const __m256i first = _mm256_cvtepu16_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(row)));
    const __m256i e = _mm256_i32gather_epi32(reinterpret_cast<const int*>(entries),
                                             _mm256_add_epi32(first, _mm256_and_si256(s, slot_mask)), 4);
    const __m256i bias = _mm256_and_si256(_mm256_srli_epi32(e, 8), slot_mask);
    __m256i x = _mm256_add_epi32(_mm256_mullo_epi32(_mm256_srli_epi32(e, 20), _mm256_srli_epi32(s, int(prans_prob_bits))), bias);
    const __m256i need = _mm256_cmpeq_epi32(_mm256_srli_epi32(x, 16), _mm256_setzero_si256());
    const uint32_t mask = uint32_t(_mm256_movemask_ps(_mm256_castsi256_ps(need)));
    const __m256i words = _mm256_cvtepu16_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(w)));
    const __m256i mine = _mm256_permutevar8x32_epi32(words, _mm256_load_si256(reinterpret_cast<const __m256i*>(spread.lane[mask])));
    x = _mm256_blendv_epi8(x, _mm256_or_si256(_mm256_slli_epi32(x, 16), mine), need);
    w += 2 * uint32_t(__builtin_popcount(mask));
    s = x;
    return e;
}

// Codec 2's unchecked token loop: `blocks` blocks of 32 entries, the first
// at a multiple of 32 of k (so the state of entry i is x[i mod 32]); the
// tokens' bytes (the low bytes of the table words) into tok. The caller
// guarantees two stream bytes per entry are left.
LUCENT_LUT_TARGET_AVX2 inline void prans_tokens32_avx2(uint32_t* x, const uint8_t*& words, const uint32_t* entries,
                                                       const uint16_t* row, uint8_t* tok, uint32_t blocks) {
    const PransWordSpread& spread = prans_word_spread();
    __m256i s0 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(x));
    __m256i s1 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(x + 8));
    __m256i s2 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(x + 16));
    __m256i s3 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(x + 24));
    const uint8_t* w = words;
    const __m256i low_byte = _mm256_set1_epi32(0xFF);
    // The packs interleave the four vectors' bytes by 32-bit group; this
    // puts the groups back in entry order.
    const __m256i order = _mm256_setr_epi32(0, 4, 1, 5, 2, 6, 3, 7);
    for (uint32_t b = 0; b < blocks; ++b, row += 32, tok += 32) {
        const __m256i e0 = _mm256_and_si256(prans_step8_avx2(s0, w, entries, row, spread), low_byte);
        const __m256i e1 = _mm256_and_si256(prans_step8_avx2(s1, w, entries, row + 8, spread), low_byte);
        const __m256i e2 = _mm256_and_si256(prans_step8_avx2(s2, w, entries, row + 16, spread), low_byte);
        const __m256i e3 = _mm256_and_si256(prans_step8_avx2(s3, w, entries, row + 24, spread), low_byte);
        const __m256i bytes = _mm256_packus_epi16(_mm256_packus_epi32(e0, e1), _mm256_packus_epi32(e2, e3));
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(tok), _mm256_permutevar8x32_epi32(bytes, order));
    }
    words = w;
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(x), s0);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(x + 8), s1);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(x + 16), s2);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(x + 24), s3);
}
#endif

#if LUCENT_LUT_AVX2
// prans_context_rows() eight entries at a time (1 <= i, i + 8 < j), the
// same arithmetic as prans_context4().
LUCENT_LUT_TARGET_AVX2 inline void prans_context_rows_avx2(const int32_t* prev, uint32_t j, uint16_t* row) {
    uint32_t i = 1;
    const __m256i cap = _mm256_set1_epi32(0x7FFF), zero = _mm256_setzero_si256(), bias = _mm256_set1_epi32(126);
    for (; i + 8 + 1 <= j; i += 8) {
        const __m256i b = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(prev + i));
        const __m256i c = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(prev + i - 1));
        const __m256i d = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(prev + i + 1));
        // The deficits of a decoded column are within +-2^16: no overflow.
        const __m256i g = _mm256_min_epi32(_mm256_add_epi32(_mm256_abs_epi32(_mm256_sub_epi32(b, c)),
                                                            _mm256_abs_epi32(_mm256_sub_epi32(d, b))), cap);
        const __m256i expo = _mm256_srli_epi32(_mm256_castps_si256(_mm256_cvtepi32_ps(g)), 23);
        const __m256i ctx = _mm256_andnot_si256(_mm256_cmpeq_epi32(g, zero), _mm256_sub_epi32(expo, bias));
        const __m256i first = _mm256_slli_epi32(ctx, int(prans_prob_bits));  // below 2^16
        _mm_storeu_si128(reinterpret_cast<__m128i*>(row + i),
                         _mm_packus_epi32(_mm256_castsi256_si128(first), _mm256_extracti128_si256(first, 1)));
    }
    for (; i + 1 < j; ++i)
        row[i] = uint16_t(prans_activity_context(prev[i], prev[i - 1], prev[i + 1]) << prans_prob_bits);
}

LUCENT_LUT_TARGET_AVX2 LUCENT_LUT_INLINE inline void prans_store8_avx2(uint8_t* dst, __m256i code) {
    const __m128i w = _mm_packs_epi32(_mm256_castsi256_si128(code), _mm256_extracti128_si256(code, 1));
    _mm_storel_epi64(reinterpret_cast<__m128i*>(dst), _mm_packus_epi16(w, w));
}
LUCENT_LUT_TARGET_AVX2 LUCENT_LUT_INLINE inline void prans_store8_avx2(uint16_t* dst, __m256i code) {
    const __m128i w = _mm_packus_epi32(_mm256_castsi256_si128(code), _mm256_extracti128_si256(code, 1));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(dst), w);
}

// The lossless deficits and codes of entries 0 .. 8 blocks - 1 of a column
// (none the diagonal), eight at a time: residuals from the token bytes
// (byte - 8), or from resid where escape[b] says block b has a token with
// extra bits (the caller has filled resid for the whole block); then the
// running sum, cur = prev + sum, code = len - cur, stored as T. Returns the
// running sum after the last entry in run and ORs every code and max_code -
// code into range, as the scalar finish does.
template <class T>
LUCENT_LUT_TARGET_AVX2 inline void prans_finish_avx2(const uint8_t* tok, const int32_t* resid, const uint8_t* escape,
                                                     const int32_t* len, const int32_t* prev, int32_t* cur, T* col,
                                                     uint32_t blocks, uint32_t max_code, uint32_t& run, uint32_t& range) {
    const __m256i eight = _mm256_set1_epi32(8), top = _mm256_set1_epi32(int32_t(max_code)), last = _mm256_set1_epi32(7);
    __m256i vrun = _mm256_setzero_si256(), vrange = _mm256_setzero_si256();
    for (uint32_t b = 0, at = 0; b < blocks; ++b, at += 8) {
        __m256i r = escape[b] ? _mm256_loadu_si256(reinterpret_cast<const __m256i*>(resid + at))
                              : _mm256_sub_epi32(_mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(tok + at))), eight);
        // Prefix sum: within each 128-bit half, then the low half's total
        // into the high half, then the sum so far.
        r = _mm256_add_epi32(r, _mm256_slli_si256(r, 4));
        r = _mm256_add_epi32(r, _mm256_slli_si256(r, 8));
        r = _mm256_add_epi32(r, _mm256_permute2x128_si256(_mm256_shuffle_epi32(r, 0xFF), _mm256_shuffle_epi32(r, 0xFF), 0x08));
        r = _mm256_add_epi32(r, vrun);
        vrun = _mm256_permutevar8x32_epi32(r, last);
        const __m256i c = _mm256_add_epi32(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(prev + at)), r);
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(cur + at), c);
        const __m256i code = _mm256_sub_epi32(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(len + at)), c);
        vrange = _mm256_or_si256(vrange, _mm256_or_si256(code, _mm256_sub_epi32(top, code)));
        prans_store8_avx2(col + at, code);
    }
    const __m128i r4 = _mm_or_si128(_mm256_castsi256_si128(vrange), _mm256_extracti128_si256(vrange, 1));
    const __m128i r2 = _mm_or_si128(r4, _mm_shuffle_epi32(r4, 0x4E));
    range |= uint32_t(_mm_cvtsi128_si32(_mm_or_si128(r2, _mm_shuffle_epi32(r2, 0xB1))));
    run = uint32_t(_mm_cvtsi128_si32(_mm256_castsi256_si128(vrun)));  // (_mm256_cvtsi256_si32 needs GCC 11)
}
#endif

#if LUCENT_LUT_SSE2
// Four int32 codes, each within [0, 2^bits) once checked, stored as T.
inline void prans_store4(uint8_t* dst, __m128i code) {
    const __m128i packed = _mm_packus_epi16(_mm_packs_epi32(code, code), code);
    const uint32_t four = uint32_t(_mm_cvtsi128_si32(packed));
    std::memcpy(dst, &four, 4);
}
inline void prans_store4(uint16_t* dst, __m128i code) {
    // Biased into int16 for the signed pack, then back.
    const __m128i biased = _mm_sub_epi32(code, _mm_set1_epi32(32768));
    const __m128i h = _mm_xor_si128(_mm_packs_epi32(biased, biased), _mm_set1_epi16(int16_t(0x8000)));
    alignas(16) uint16_t v[8];
    _mm_store_si128(reinterpret_cast<__m128i*>(v), h);
    std::memcpy(dst, v, 8);
}
#endif

#if LUCENT_LUT_SSE2
// The contexts of entries i .. i + 3 (1 <= i, i + 4 < j, so every neighbour
// exists), from prev = the previous column's deficits: the bit length of
// g < 2^15 is the exponent of float(g), exact.
inline __m128i prans_context4(const int32_t* prev, uint32_t i) {
    const __m128i cap = _mm_set1_epi32(0x7FFF), zero = _mm_setzero_si128(), bias = _mm_set1_epi32(126);
    const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(prev + i));
    const __m128i c = _mm_loadu_si128(reinterpret_cast<const __m128i*>(prev + i - 1));
    const __m128i d = _mm_loadu_si128(reinterpret_cast<const __m128i*>(prev + i + 1));
    auto absdiff = [&](__m128i x, __m128i y) LUCENT_LUT_INLINE {
        const __m128i t = _mm_sub_epi32(x, y);
        const __m128i sign = _mm_srai_epi32(t, 31);
        return _mm_sub_epi32(_mm_xor_si128(t, sign), sign);
    };
    __m128i g = _mm_add_epi32(absdiff(b, c), absdiff(d, b));
    const __m128i over = _mm_cmpgt_epi32(g, cap);
    g = _mm_or_si128(_mm_and_si128(over, cap), _mm_andnot_si128(over, g));
    // float(g) has exponent 127 + floor(log2 g); bit length = that - 126.
    const __m128i expo = _mm_srli_epi32(_mm_castps_si128(_mm_cvtepi32_ps(g)), 23);
    return _mm_andnot_si128(_mm_cmpeq_epi32(g, zero), _mm_sub_epi32(expo, bias));  // g = 0 gives 0
}
#endif

// len[i] for i = 0..j; by the AVX2 pass where avx2 says so.
inline void prans_length_column(const PransLengthColumn& lc, uint32_t j, int32_t* len, bool avx2) {
#if LUCENT_LUT_AVX2
    if (avx2) return prans_length_column_avx2(lc, j, len);
#else
    (void)avx2;
#endif
    uint32_t i = 0;
#if LUCENT_LUT_SSE2
    for (; i + 4 <= j + 1; i += 4) _mm_storeu_si128(reinterpret_cast<__m128i*>(len + i), lc.code4(i));
#endif
    for (; i <= j; ++i) len[i] = lc.code(i);
}

// The decode table row of entry i's context, ctx(i, j) * 4096 (below
// 2^16), for 1 <= i <= j - 2, four at a time where SSE2 is there (eight by
// the AVX2 pass where avx2 says so).
inline void prans_context_rows(const int32_t* prev, uint32_t j, uint16_t* row, bool avx2) {
#if LUCENT_LUT_AVX2
    if (avx2) return prans_context_rows_avx2(prev, j, row);
#else
    (void)avx2;
#endif
    uint32_t i = 1;
#if LUCENT_LUT_SSE2
    for (; i + 4 + 1 <= j; i += 4) {
        const __m128i c = prans_context4(prev, i);  // 0 to 15: packs exactly
        const __m128i r = _mm_slli_epi16(_mm_packs_epi32(c, c), int(prans_prob_bits));
        _mm_storel_epi64(reinterpret_cast<__m128i*>(row + i), r);  // the four low lanes
    }
#endif
    for (; i + 1 < j; ++i)
        row[i] = uint16_t(prans_activity_context(prev[i], prev[i - 1], prev[i + 1]) << prans_prob_bits);
}

// The symbol of state s in the context whose decode-table row starts at
// first_slot (ctx * 4096): s advanced, not yet renormalized; returns the
// entry's table word. A slot of an unused context gives 255 in the low
// byte, which the residual step rejects; the state it leaves is garbage but
// keeps every later load in bounds.
LUCENT_LUT_INLINE inline uint32_t prans_advance(uint32_t& s, const uint32_t* entries, uint32_t first_slot) {
    const uint32_t e = entries[first_slot + (s & (prans_prob_total - 1))];
    s = (e >> 20) * (s >> prans_prob_bits) + ((e >> 8) & 0xFFF);
    return e;
}

// One token of the unchecked loop: prans_advance(), then renormalization
// from the next word at w, which the caller guarantees is there (it is read
// whether or not it is used). By a mask rather than a branch: whether a
// state needs a word is close to random.
LUCENT_LUT_INLINE inline uint32_t prans_step(uint32_t& s, const uint8_t*& w, const uint32_t* entries,
                                             uint32_t first_slot) {
    const uint32_t e = prans_advance(s, entries, first_slot);
    const uint32_t word = load_u16(w);
    const uint32_t need = s < prans_state_low ? 1u : 0u;
    const uint32_t mask = 0u - need;
    s = (s & ~mask) | (((s << 16) | word) & mask);
    w += need * 2;
    return e;
}

// `blocks` blocks of eight entries of the unchecked loop, with the eight
// states g[0..7] (in order) and the word pointer in locals (registers:
// nothing stored can alias them).
LUCENT_LUT_INLINE inline void prans_blocks8(uint32_t* g, const uint8_t*& words, const uint32_t* entries, const uint16_t* r,
                                            uint8_t* t, uint32_t blocks) {
    const uint8_t* w = words;
    uint32_t s0 = g[0], s1 = g[1], s2 = g[2], s3 = g[3], s4 = g[4], s5 = g[5], s6 = g[6], s7 = g[7];
    for (uint32_t b = 0; b < blocks; ++b, r += 8, t += 8) {
        t[0] = uint8_t(prans_step(s0, w, entries, r[0]));
        t[1] = uint8_t(prans_step(s1, w, entries, r[1]));
        t[2] = uint8_t(prans_step(s2, w, entries, r[2]));
        t[3] = uint8_t(prans_step(s3, w, entries, r[3]));
        t[4] = uint8_t(prans_step(s4, w, entries, r[4]));
        t[5] = uint8_t(prans_step(s5, w, entries, r[5]));
        t[6] = uint8_t(prans_step(s6, w, entries, r[6]));
        t[7] = uint8_t(prans_step(s7, w, entries, r[7]));
    }
    g[0] = s0, g[1] = s1, g[2] = s2, g[3] = s3, g[4] = s4, g[5] = s5, g[6] = s6, g[7] = s7;
    words = w;
}

// Decodes one PRANS channel of the cells `cells` (records of 12 bytes) into
// out, packed_count(M) entries. Column by column, in passes: the contexts
// and the length codes (independent per entry, vectorizable), the tokens
// (8 or 32 interleaved rANS states, as many independent chains), the
// deficits (a running sum down the column), then the codes.
//
// codec is lut_codec_prans (8 states) or lut_codec_prans32 (32); avx2 lets
// the AVX2 passes run (the caller has checked the CPU). Every path gives
// the same result.
template <class T>
LutResult prans_decode(const uint8_t* data, uint64_t data_bytes, uint32_t codec, const uint8_t* cells,
                       uint32_t cell_count, uint32_t bits, uint32_t max_error, T* out, bool avx2) {
    std::vector<uint32_t> table;
    if (!prans_build_table(data, table)) return LutResult::corrupt_stream;
    const PransParams prm = prans_params(data, codec);
    const uint32_t states = prm.state_count;
    uint32_t x[prans_max_states];
    for (uint32_t k = 0; k < states; ++k) {
        x[k] = prm.state[k];
        if (x[k] < prans_state_low) return LutResult::corrupt_stream;
    }
    const uint8_t* words = data + prans_header_bytes(states);
    const uint8_t* const words_end = words + prm.stream_bytes;
    // The extra bits, copied with 8 zero bytes of padding so that any field
    // is one unaligned 64-bit read.
    const uint64_t extra_bytes = data_bytes - prans_header_bytes(states) - prm.stream_bytes;
    std::vector<uint8_t> extra_padded(size_t(extra_bytes) + 8, 0);
    if (extra_bytes) std::memcpy(extra_padded.data(), words_end, size_t(extra_bytes));
    const uint8_t* const extra = extra_padded.data();
    const uint64_t extra_bits = extra_bytes * 8;
    uint64_t extra_pos = 0;
    const uint32_t max_code = (1u << bits) - 1;
    const uint32_t max_extra = bits + 2;  // |residual| <= 4 * max_code

    const size_t n = size_t(cell_count) + 1;
    std::vector<double> px(n), py(n), pz(n);
    for (uint32_t i = 0; i < cell_count; ++i) {
        const std::array<int64_t, 3> p = prans_position(cells + size_t(i) * 12);
        px[i] = double(p[0]);
        py[i] = double(p[1]);
        pz[i] = double(p[2]);
    }
    std::vector<int32_t> prev_v(n, 0), cur_v(n, 0), resid(n, 0), len(n, 0);
    std::vector<uint16_t> row(n, 0);  // per entry, its context's first slot in the decode table
    std::vector<uint8_t> tok(n, 0);
    std::vector<uint8_t> escape(avx2 ? n / 8 + 1 : 0, 0);  // per block of eight: a token with extra bits
    const uint32_t* const entries = table.data();
    uint64_t k = 0;

    // The residual of entry `at` from its token byte: a direct token's byte
    // is its residual plus 8; the others (16 to 31) take their extra bits,
    // in entry order; 255 is no token.
    auto escaped = [&](uint32_t at) LUCENT_LUT_INLINE -> bool {
        const uint32_t low = tok[at];
        if (low < 16) {
            resid[at] = int32_t(low) - 8;
            return true;
        }
        const uint32_t nb = low - 12;
        if (nb > max_extra || nb > extra_bits - extra_pos) return false;
        const uint32_t v = uint32_t(load_u64(extra + (extra_pos >> 3)) >> (extra_pos & 7)) & ((1u << nb) - 1);
        extra_pos += nb;
        resid[at] = unzigzag((1u << nb) | v);
        return true;
    };

    for (uint32_t j = 0; j < cell_count; ++j) {
        const int32_t* const prev = prev_v.data();
        int32_t* const cur = cur_v.data();
        T* const col = out + packed_count(j);
        const PransLengthColumn lengths(px.data(), py.data(), pz.data(), j, prm.length_mul, prm.length_shift, max_code);
        // An entry reads at most one word: with enough left for the whole
        // column, no entry checks.
        const bool checked = uint64_t(words_end - words) < 2 * (uint64_t(j) + 1);
        // Deficits and codes: with the planar prediction cur[i] - prev[i] is
        // the running sum of the residuals down the column, and code = len -
        // cur must lie in [0, max_code]. No check is needed on the sum
        // itself: while every entry before it was in range, an entry's
        // deficit is exact (previous deficits within +-2^16, as len and code
        // both lie in [0, 2^16); a residual within +-2^18), so the first bad
        // entry of a corrupt column is seen as bad, and the column is
        // rejected whatever wrapped after it (the arithmetic is unsigned, so
        // wrapping is defined).
        uint32_t run = 0;
        uint32_t range = 0;  // its sign bit is set by any code outside [0, max_code]
        auto finish_entry = [&](uint32_t i, int32_t length_code) LUCENT_LUT_INLINE {
            uint32_t deficit;
            if (i == j) {
                deficit = uint32_t(resid[i]);
            } else {
                run += uint32_t(resid[i]);
                deficit = uint32_t(prev[i]) + run;
            }
            cur[i] = int32_t(deficit);
            const uint32_t code = uint32_t(length_code) - deficit;
            range |= code | (max_code - code);
            col[i] = T(code);
        };
#if LUCENT_LUT_SSE2
        __m128i vrun = _mm_setzero_si128(), vrange = _mm_setzero_si128();
        // Entries at .. at + 3 (none the diagonal) from their residuals r and
        // length codes l, four lanes at a time.
        auto finish4 = [&](__m128i r, __m128i l, uint32_t at) LUCENT_LUT_INLINE {
            r = _mm_add_epi32(r, _mm_slli_si128(r, 4));
            r = _mm_add_epi32(r, _mm_slli_si128(r, 8));
            r = _mm_add_epi32(r, vrun);
            vrun = _mm_shuffle_epi32(r, 0xFF);
            const __m128i c = _mm_add_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(prev + at)), r);
            _mm_storeu_si128(reinterpret_cast<__m128i*>(cur + at), c);
            const __m128i code = _mm_sub_epi32(l, c);
            vrange = _mm_or_si128(vrange, _mm_or_si128(code, _mm_sub_epi32(_mm_set1_epi32(int32_t(max_code)), code)));
            prans_store4(col + at, code);
        };
        // The running sum and range out of the lanes, for scalar entries.
        auto lanes_to_scalar = [&]() LUCENT_LUT_INLINE {
            alignas(16) int32_t v[4];
            _mm_store_si128(reinterpret_cast<__m128i*>(v), vrange);
            range |= uint32_t(v[0] | v[1] | v[2] | v[3]);
            run = uint32_t(_mm_cvtsi128_si32(vrun));
        };
#endif
        // In passes over the column. Contexts: the ends of the column by the
        // general rule, the rest in a loop without branches.
        row[0] = uint16_t(prans_context(prev, 0, j) << prans_prob_bits);
        prans_context_rows(prev, j, row.data(), avx2);
        if (j >= 2) row[j - 1] = uint16_t(prans_context(prev, j - 1, j) << prans_prob_bits);
        row[j] = 0;
        prans_length_column(lengths, j, len.data(), avx2);

        // Tokens, their bytes into tok.
        uint32_t i = 0;
        if (checked) {
            for (; i <= j; ++i, ++k) {
                uint32_t& s = x[k % states];
                const uint32_t e = prans_advance(s, entries, row[i]);
                if (s < prans_state_low) {
                    if (words == words_end) return LutResult::corrupt_stream;
                    s = (s << 16) | load_u16(words);
                    words += 2;
                }
                tok[i] = uint8_t(e);
            }
        } else {
            // Up to a multiple of 8 (of 32 for the AVX2 loop) one by one,
            // then blocks, then the rest one by one.
            const uint32_t align = avx2 && states == 32 ? 32 : 8;
            for (; i <= j && k % align != 0; ++i, ++k) tok[i] = uint8_t(prans_step(x[k % states], words, entries, row[i]));
#if LUCENT_LUT_AVX2
            if (align == 32 && i + 32 <= j + 1) {
                const uint32_t blocks = (j + 1 - i) / 32;
                prans_tokens32_avx2(x, words, entries, row.data() + i, tok.data() + i, blocks);
                i += 32 * blocks;
                k += 32 * uint64_t(blocks);
            }
#endif
            if (states == 8) {
                const uint32_t blocks = (j + 1 - i) / 8;
                prans_blocks8(x, words, entries, row.data() + i, tok.data() + i, blocks);
                i += 8 * blocks;
                k += 8 * uint64_t(blocks);
            } else {
                for (; i + 8 <= j + 1; i += 8, k += 8)
                    prans_blocks8(x + k % states, words, entries, row.data() + i, tok.data() + i, 1);
            }
            for (; i <= j; ++i, ++k) tok[i] = uint8_t(prans_step(x[k % states], words, entries, row[i]));
        }

        if (max_error > 0) {
            // Near-lossless: the residuals first; each counts in steps of
            // 2 max_error + 1, and a value pushed past either end of the
            // code range is clamped (the original is inside, so the error
            // only shrinks). Every deficit depends on the clamped one before
            // it: serial.
            for (uint32_t i1 = 0; i1 <= j; ++i1)
                if (!escaped(i1)) return LutResult::corrupt_stream;
            const int64_t step = 2 * int64_t(max_error) + 1;
            for (uint32_t i2 = 0; i2 <= j; ++i2) {
                const int64_t pred = i2 == j ? 0 : (i2 == 0 ? prev[0] : int64_t(cur[i2 - 1]) + prev[i2] - prev[i2 - 1]);
                const int64_t code = std::min<int64_t>(std::max<int64_t>(len[i2] - (pred + resid[i2] * step), 0), max_code);
                col[i2] = T(code);
                cur[i2] = int32_t(len[i2] - code);
            }
            std::swap(prev_v, cur_v);
            continue;
        }
        // Lossless: residuals, deficits and codes in one pass, sixteen
        // entries at a time (the diagonal excluded); a block with a token
        // that has extra bits takes them one entry at a time.
        uint32_t i2 = 0;
        bool vector_done = false;
        (void)vector_done;  // unused without SSE2
#if LUCENT_LUT_AVX2
        if (avx2) {
            // The blocks of eight below the diagonal: those with a token
            // that has extra bits take them first (in entry order, before
            // the rest of the column's).
            const uint32_t blocks = j / 8;
            for (uint32_t b = 0; b < blocks; ++b) {
                uint64_t bytes;
                std::memcpy(&bytes, tok.data() + 8 * b, 8);
                uint64_t high = bytes & 0xF0F0F0F0F0F0F0F0ull;  // a byte of 16 or more: a token with extra bits
                escape[b] = high != 0;
                if (high == 0) continue;
                for (uint32_t e = 8 * b; e < 8 * b + 8; ++e) resid[e] = int32_t(tok[e]) - 8;
                while (high != 0) {  // in entry order, as the extra bits are
                    const uint32_t byte = uint32_t(__builtin_ctzll(high)) / 8;
                    if (!escaped(8 * b + byte)) return LutResult::corrupt_stream;
                    high &= ~(uint64_t(0xFF) << (8 * byte));
                }
            }
            prans_finish_avx2(tok.data(), resid.data(), escape.data(), len.data(), prev, cur, col, blocks, max_code, run, range);
            i2 = 8 * blocks;
            vector_done = true;
        }
#endif
#if LUCENT_LUT_SSE2
        if (!vector_done) {
            const __m128i high = _mm_set1_epi8(int8_t(0xF0)), zero = _mm_setzero_si128(), eight = _mm_set1_epi32(8);
            for (; i2 + 16 <= j; i2 += 16) {
                const __m128i t = _mm_loadu_si128(reinterpret_cast<const __m128i*>(tok.data() + i2));
                __m128i r[4];
                if (_mm_movemask_epi8(_mm_cmpeq_epi8(_mm_and_si128(t, high), zero)) == 0xFFFF) {
                    const __m128i lo = _mm_unpacklo_epi8(t, zero), hi = _mm_unpackhi_epi8(t, zero);
                    r[0] = _mm_sub_epi32(_mm_unpacklo_epi16(lo, zero), eight);
                    r[1] = _mm_sub_epi32(_mm_unpackhi_epi16(lo, zero), eight);
                    r[2] = _mm_sub_epi32(_mm_unpacklo_epi16(hi, zero), eight);
                    r[3] = _mm_sub_epi32(_mm_unpackhi_epi16(hi, zero), eight);
                } else {
                    for (uint32_t e = i2; e < i2 + 16; ++e)
                        if (!escaped(e)) return LutResult::corrupt_stream;
                    for (uint32_t q = 0; q < 4; ++q)
                        r[q] = _mm_loadu_si128(reinterpret_cast<const __m128i*>(resid.data() + i2 + 4 * q));
                }
                for (uint32_t q = 0; q < 4; ++q)
                    finish4(r[q], _mm_loadu_si128(reinterpret_cast<const __m128i*>(len.data() + i2 + 4 * q)), i2 + 4 * q);
            }
            lanes_to_scalar();
        }
#endif
        for (; i2 <= j; ++i2) {
            if (!escaped(i2)) return LutResult::corrupt_stream;
            finish_entry(i2, len[i2]);
        }
        if (int32_t(range) < 0) return LutResult::corrupt_stream;
        std::swap(prev_v, cur_v);
    }
    // Exactly every word and every extra bit used (the last byte padded with
    // zero bits), and every state back at the encoder's initial value.
    for (uint32_t s = 0; s < states; ++s)
        if (x[s] != prans_state_low) return LutResult::corrupt_stream;
    if (words != words_end || extra_bits - extra_pos >= 8) return LutResult::corrupt_stream;
    if ((extra_pos & 7) != 0 && (extra[extra_pos >> 3] >> (extra_pos & 7)) != 0) return LutResult::corrupt_stream;
    return LutResult::ok;
}

// lut_decode(); use_avx2 = false keeps the decoder off its AVX2 passes (the
// tests compare both).
inline LutResult decode(const LutView& view, Lut& out, const LutLimits& limits, bool use_avx2) {
    out = Lut{};
    if (view.format_version != lut_format_version_1 || view.cells == nullptr || view.channel_count == 0 ||
        view.channels.size() != view.channel_count || (view.bits != 8 && view.bits != 16) || view.cell_count == 0 ||
        view.cell_count > lut_max_cells)
        return LutResult::invalid_argument;
    // Half the address space at most, so that sizes fit ptrdiff_t on 32-bit
    // targets too.
    const uint64_t address_cap = uint64_t(std::numeric_limits<std::ptrdiff_t>::max()) / 2;
    uint64_t cap = limits.max_decoded_bytes ? limits.max_decoded_bytes : (uint64_t(8) << 30);
    cap = std::min(cap, address_cap);
    const uint64_t values = packed_count(view.cell_count);
    const uint64_t channel_bytes = values * (view.bits / 8);  // < 2^33
    const uint64_t cell_bytes = uint64_t(view.cell_count) * (sizeof(LutCell) + 16);
    if (cell_bytes > cap || channel_bytes > (cap - cell_bytes) / view.channel_count) return LutResult::limit_exceeded;

    Lut lut;
    try {
        lut.bits_ = view.bits;
        lut.endpoints_ = view.endpoints;
        lut.grid_ = view.grid;
        lut.cells_.resize(view.cell_count);
        lut.by_voxel_.resize(view.cell_count);
        for (uint32_t i = 0; i < view.cell_count; ++i) {
            const uint8_t* c = view.cells + size_t(i) * 12;
            LutCell& cell = lut.cells_[i];
            std::array<uint32_t, 3> v;
            for (size_t a = 0; a < 3; ++a) {
                v[a] = load_u16(c + 2 * a);
                if (v[a] >= view.grid.dims[a]) return LutResult::invalid_cells;
                cell.voxel[a] = uint16_t(v[a]);
                const double f = load_u16(c + 6 + 2 * a) / 65536.0;
                cell.point[a] = std::fma(double(v[a]) + f, view.grid.voxel_size, view.grid.origin[a]);
            }
            lut.by_voxel_[i] = {lut.voxel_key(v), i};
        }
        std::sort(lut.by_voxel_.begin(), lut.by_voxel_.end());
        for (size_t i = 1; i < lut.by_voxel_.size(); ++i)
            if (lut.by_voxel_[i].first == lut.by_voxel_[i - 1].first) return LutResult::invalid_cells;

        const size_t n = size_t(values);
#if LUCENT_LUT_AVX2
        const bool avx2 = use_avx2 && prans_cpu_has_avx2();
#else
        const bool avx2 = false;
        (void)use_avx2;
#endif
        for (const LutChannelView& ch : view.channels) {
            LutResult r = LutResult::ok;
            if (view.bits == 8) {
                std::unique_ptr<uint8_t[]> codes(new uint8_t[n]);
                if (ch.codec == lut_codec_raw)
                    std::memcpy(codes.get(), ch.data, n);
                else
                    r = prans_decode<uint8_t>(ch.data, ch.data_bytes, ch.codec, view.cells, view.cell_count, 8, ch.max_error,
                                             codes.get(), avx2);
                lut.codes8_.push_back(std::move(codes));
            } else {
                std::unique_ptr<uint16_t[]> codes(new uint16_t[n]);
                if (ch.codec == lut_codec_raw)
                    for (size_t k = 0; k < n; ++k) codes[k] = load_u16(ch.data + 2 * k);
                else
                    r = prans_decode<uint16_t>(ch.data, ch.data_bytes, ch.codec, view.cells, view.cell_count, 16, ch.max_error,
                                              codes.get(), avx2);
                lut.codes16_.push_back(std::move(codes));
            }
            if (r != LutResult::ok) return r;
            lut.scales_.push_back(ch.scale);
            lut.names_.push_back(ch.name);
        }
    } catch (const std::bad_alloc&) {
        return LutResult::out_of_memory;
    } catch (const std::length_error&) {
        return LutResult::out_of_memory;
    }
    out = std::move(lut);
    return LutResult::ok;
}

}  // namespace lut_detail

inline LutResult lut_decode(const LutView& view, Lut& out, const LutLimits& limits = {}) {
    return lut_detail::decode(view, out, limits, true);
}

// lut_parse() then lut_decode().
inline LutResult lut_load(const void* data, size_t size, Lut& out, const LutLimits& limits = {}) {
    out = Lut{};
    LutView view;
    const LutResult r = lut_parse(data, size, view);
    if (r != LutResult::ok) return r;
    return lut_decode(view, out, limits);
}

// ---------------------------------------------------------------------------
// Shading.

// The extinction coefficient of one colour channel from KHR_materials_volume
// (schemas/EXT_mesh_thickness_lut, "Attenuation"): -ln(color) / distance,
// per world unit. 0 for a colour of 1 or more, an infinite distance (the
// extension's default), or a distance that is not positive or NaN; +inf for
// a colour of 0 or less, which transmittance() turns into 0 where d > 0 and
// 1 where d = 0.
inline float volume_sigma(float attenuation_color, float attenuation_distance) {
    if (!(attenuation_distance > 0.0f) || !(attenuation_color < 1.0f)) return 0.0f;  // NaN lands here too
    if (attenuation_color <= 0.0f) return std::numeric_limits<float>::infinity();
    if (attenuation_distance == std::numeric_limits<float>::infinity()) return 0.0f;
    return -std::log(attenuation_color) / attenuation_distance;
}

// A table thickness (mesh units) in world units, for the chord from a to b
// (mesh space) of a node whose global transform has the linear part m
// (column-major 3x3): d * |m (b - a)| / |b - a|; d itself when a == b.
inline float world_thickness(float d, const float m[9], const float a[3], const float b[3]) {
    const float v[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const float len = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (!(len > 0.0f)) return d;
    float w[3];
    for (int r = 0; r < 3; ++r) w[r] = m[r] * v[0] + m[3 + r] * v[1] + m[6 + r] * v[2];
    return d * (std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]) / len);
}

// exp(-sigma * d) for one channel, finite and in [0, 1] for every input:
// sigma or d not positive (or NaN) gives 1 (no attenuation), and optical
// depths past 104 (where float exp underflows to denormals) give 0.
inline float transmittance(float sigma, float d) {
    const float tau = sigma * d;
    if (!(tau > 0.0f)) return 1.0f;
    if (tau > 104.0f) return 0.0f;
    return std::exp(-tau);
}

// exp(-sum_k sigma[k] * d[k]) over n media, with the rules above per term.
inline float transmittance(const float* sigma, const float* d, size_t n) {
    float tau = 0.0f;
    for (size_t k = 0; k < n; ++k) {
        const float t = sigma[k] * d[k];
        if (t > 0.0f) tau += t;  // NaN and negative terms count as 0
    }
    if (tau > 104.0f) return 0.0f;
    return std::exp(-tau);
}

}  // namespace lucent
