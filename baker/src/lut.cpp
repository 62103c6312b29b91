#include "lucent/baker/lut.hpp"

#include "lucent/baker/error.hpp"
#include "load_internal.hpp"
#include "lucent/lut.hpp"
#include "lucent/packed.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <type_traits>

namespace lucent {
namespace {

void put_u16(std::vector<uint8_t>& out, uint32_t v) {
    out.push_back(uint8_t(v));
    out.push_back(uint8_t(v >> 8));
}
void put_u32(std::vector<uint8_t>& out, uint32_t v) {
    for (int b = 0; b < 4; ++b) out.push_back(uint8_t(v >> (8 * b)));
}
void put_u64(std::vector<uint8_t>& out, uint64_t v) {
    for (int b = 0; b < 8; ++b) out.push_back(uint8_t(v >> (8 * b)));
}
void put_f64(std::vector<uint8_t>& out, double d) {
    uint64_t u;
    std::memcpy(&u, &d, sizeof u);
    put_u64(out, u);
}
void set_u32(std::vector<uint8_t>& out, size_t at, uint32_t v) {
    for (int b = 0; b < 4; ++b) out[at + size_t(b)] = uint8_t(v >> (8 * b));
}
void set_u64(std::vector<uint8_t>& out, size_t at, uint64_t v) {
    for (int b = 0; b < 8; ++b) out[at + size_t(b)] = uint8_t(v >> (8 * b));
}
void pad8(std::vector<uint8_t>& out) {
    while (out.size() % 8 != 0) out.push_back(0);
}

// Frequencies summing to prans_prob_total, every seen token at least 1 and
// every frequency at most prans_max_freq (4095, so that a decode entry fits
// 32 bits). Deterministic: floors, then single steps on the largest entry
// (lowest token on ties) until the sum is exact. When only one token was
// seen it gets 4095 and the next token the spare slot, which costs
// log2(4096/4095) bits per entry.
void normalize(const uint64_t* counts, uint16_t* freq) {
    uint64_t total = 0;
    for (uint32_t s = 0; s < prans_tokens; ++s) total += counts[s];
    std::fill(freq, freq + prans_tokens, uint16_t(0));
    if (total == 0) return;
    uint32_t sum = 0;
    for (uint32_t s = 0; s < prans_tokens; ++s) {
        if (counts[s] == 0) continue;
        freq[s] = uint16_t(std::clamp<uint64_t>(counts[s] * prans_prob_total / total, 1, prans_max_freq));
        sum += freq[s];
    }
    auto largest = [&](bool below_cap) {
        uint32_t best = prans_tokens;
        for (uint32_t s = 0; s < prans_tokens; ++s)
            if (freq[s] > 0 && (!below_cap || freq[s] < prans_max_freq) && (best == prans_tokens || freq[s] > freq[best]))
                best = s;
        return best;
    };
    while (sum > prans_prob_total) {
        --freq[largest(false)];  // > 1: 32 tokens summing past 4096 means one is above 128
        --sum;
    }
    while (sum < prans_prob_total) {
        uint32_t s = largest(true);
        if (s == prans_tokens) s = (largest(false) + 1) % prans_tokens;  // one token at the cap
        ++freq[s];
        ++sum;
    }
}

// The cells as the file stores them (12 bytes each), which is also what the
// length predictor reads.
std::vector<uint8_t> cell_records(const std::vector<LutCellRecord>& cells) {
    std::vector<uint8_t> out;
    out.reserve(cells.size() * 12);
    for (const LutCellRecord& c : cells) {
        for (uint16_t v : c.voxel) put_u16(out, v);
        for (uint16_t o : c.offset) put_u16(out, o);
    }
    return out;
}

// The length predictor's fixed-point factor: codes per 1/256 voxel, as
// mul / 2^shift with mul < 2^26 and the largest shift <= 52 that allows.
void length_factor(double voxel_size, double scale, uint32_t& mul, uint32_t& shift) {
    mul = 0;
    shift = 0;
    if (!(scale > 0.0)) return;
    const double factor = voxel_size / 256.0 / scale;
    for (uint32_t sh = prans_max_length_shift; sh >= 1; --sh) {
        const double m = std::floor(std::ldexp(factor, int(sh)) + 0.5);
        if (m <= double(prans_max_length_mul)) {
            if (m >= 1.0) {
                mul = uint32_t(m);
                shift = sh;
            }
            return;
        }
    }
}

// The length predictor over a channel's cells (SPEC.md 5.4.1): the cells'
// integer positions, by axis, as the decoder's column pass reads them.
struct LengthModel {
    std::vector<double> x, y, z;
    uint32_t mul, shift, max_code;
    bool avx2 = false;
    LengthModel(const std::vector<uint8_t>& cells, uint32_t bits, uint32_t mul_, uint32_t shift_)
        : x(cells.size() / 12), y(x.size()), z(x.size()), mul(mul_), shift(shift_), max_code((1u << bits) - 1) {
        for (size_t i = 0; i < x.size(); ++i) {
            const std::array<int64_t, 3> p = lut_detail::prans_position(cells.data() + i * 12);
            x[i] = double(p[0]);
            y[i] = double(p[1]);
            z[i] = double(p[2]);
        }
#if LUCENT_LUT_AVX2
        avx2 = lut_detail::prans_cpu_has_avx2();
#endif
    }
    // The length codes of column j, len[i] for i <= j: the decoder's own
    // pass (vector lanes where the CPU has them, the same values).
    void column(uint32_t j, int32_t* len) const {
        const lut_detail::PransLengthColumn lengths(x.data(), y.data(), z.data(), j, mul, shift, max_code);
        lut_detail::prans_length_column(lengths, j, len, avx2);
    }
    // Column j's deficits against codes, deficit[i] = len[i] - code for
    // i <= j (len: the column's length codes, left there).
    template <class T>
    void deficits(uint32_t j, const T* codes, int32_t* len, int32_t* deficit) const {
        column(j, len);
        const uint64_t at = packed_count(j);
        for (uint32_t i = 0; i <= j; ++i) deficit[i] = len[i] - int32_t(codes[at + i]);
    }
};

// The blocks of columns a channel's sequential passes run in, in parallel:
// bounds[b] is block b's first column and the last entry is m. A channel
// of 2^20 entries or more (when split) is cut in 8 blocks of about equal
// entries, else it is one block; the cut depends on m alone, so what the
// blocks compute does not depend on the thread count.
std::vector<uint32_t> column_blocks(uint32_t m, bool split) {
    const uint32_t blocks = split && packed_count(m) >= (uint64_t(1) << 20) ? 8 : 1;
    std::vector<uint32_t> bounds(blocks + 1, m);
    for (uint32_t b = 0; b < blocks; ++b)
        bounds[b] = uint32_t(std::min<double>(m, std::floor(double(m) * std::sqrt(double(b) / blocks))));
    return bounds;
}

// Bits appended first bit first (bit 0 of byte 0 first), whole bytes
// stored as they fill.
struct BitWriter {
    std::vector<uint8_t> bytes;
    uint64_t pending = 0;  // bits not yet stored, the first in bit 0
    uint32_t pending_bits = 0;

    // The low `count` bits of v (count <= 32).
    void put(uint32_t v, uint32_t count) {
        pending |= uint64_t(v) << pending_bits;
        pending_bits += count;
        for (; pending_bits >= 8; pending_bits -= 8, pending >>= 8) bytes.push_back(uint8_t(pending));
    }
    // Another writer's bits after these.
    void append(const BitWriter& other) {
        if (pending_bits == 0) {
            bytes.insert(bytes.end(), other.bytes.begin(), other.bytes.end());
        } else {
            for (uint8_t b : other.bytes) put(b, 8);
        }
        put(uint32_t(other.pending), other.pending_bits);
    }
    // The bytes, the last one padded with zero bits.
    std::vector<uint8_t> finish() {
        if (pending_bits > 0) bytes.push_back(uint8_t(pending));
        pending = 0;
        pending_bits = 0;
        return std::move(bytes);
    }
};

template <class T>
std::vector<uint8_t> prans_encode_codes(const T* codes, const std::vector<uint8_t>& cells, uint32_t bits,
                                        uint32_t mul, uint32_t shift, uint32_t max_error, uint32_t states) {
    using namespace lut_detail;
    // Entry k uses state k & (states - 1).
    if (states == 0 || (states & (states - 1)) != 0 || states > prans_max_states)
        throw Error(Status::runtime, "PRANS state count not a power of two up to 32");
    const uint32_t m = uint32_t(cells.size() / 12);
    const uint32_t max_code = (1u << bits) - 1;
    const int32_t step = int32_t(2 * max_error + 1);
    const LengthModel model(cells, bits, mul, shift);
    // The residual as coded: itself (lossless, without a division by 1), or
    // rounded to a multiple of step.
    auto quantize = [&](int32_t r) {
        if (max_error == 0) return r;
        return r >= 0 ? (r + int32_t(max_error)) / step : -((-r + int32_t(max_error)) / step);
    };

    // Pass 1, forward: each entry's slot (its context and token, which the
    // rANS pass reads back instead of recomputing the predictions: two
    // bytes an entry, uninitialized until pass 1 writes every one, freed
    // before the output is built), the token counts per context, and the
    // extra bits. Columns [first, last) from column first - 1's deficits in
    // prev (length code less code; near-lossless: less the code the decoder
    // will reconstruct, which the predictions must see); cur gets column
    // j's as it goes.
    static_assert(prans_contexts * prans_tokens <= 65536, "a slot fits 16 bits");
    const uint64_t entries = packed_count(m);
    std::unique_ptr<uint16_t[]> slots(new uint16_t[size_t(entries)]);
    const size_t slot_count = size_t(prans_contexts) * prans_tokens;
    struct Part {
        std::vector<uint64_t> counts;
        BitWriter extra;
    };
    auto run_columns = [&](uint32_t first, uint32_t last, std::vector<int32_t>& prev, Part& part) {
        std::vector<int32_t> cur(m + 1, 0), len(m + 1);
        part.counts.assign(slot_count, 0);
        for (uint32_t j = first; j < last; ++j) {
            const uint64_t column = packed_count(j);
            model.column(j, len.data());
            for (uint32_t i = 0; i <= j; ++i) {
                const int32_t pred = prans_predict(cur.data(), prev.data(), i, j);
                const int32_t lc = len[i];
                const int32_t e = lc - int32_t(codes[column + i]);
                const int32_t q = quantize(e - pred);
                cur[i] = max_error > 0 ? lc - std::clamp(lc - (pred + q * step), 0, int32_t(max_code)) : e;
                const uint32_t u = zigzag(q);
                const uint32_t token = prans_token(u);
                const uint32_t slot = prans_context(prev.data(), i, j) * prans_tokens + token;
                slots[column + i] = uint16_t(slot);
                ++part.counts[slot];
                // The token's low bits of u (u < 2^20: token - 12 <= 19).
                if (token >= 16) part.extra.put(u & ((1u << (token - 12)) - 1), token - 12);
            }
            std::swap(prev, cur);
        }
    };
    // Lossless, each column's predictions read the codes alone, so blocks
    // of columns run in parallel, each from the deficits of the column
    // before it, and their counts and bits join in order: the same slots,
    // counts and bits as one pass (blocks of about equal entries; their
    // number is fixed, so the bytes do not depend on the threads either).
    // Near-lossless, each column reads the reconstruction of the one
    // before: one block.
    const std::vector<uint32_t> bounds = column_blocks(m, max_error == 0);
    const uint32_t blocks = uint32_t(bounds.size() - 1);
    std::vector<Part> parts(blocks);
    tbb::parallel_for(uint32_t(0), blocks, [&](uint32_t b) {
        std::vector<int32_t> prev(m + 1, 0);
        const uint32_t first = bounds[b];
        if (first > 0) {
            std::vector<int32_t> len(m + 1);
            model.deficits(first - 1, codes, len.data(), prev.data());
        }
        run_columns(first, bounds[b + 1], prev, parts[b]);
    });
    std::vector<uint64_t> counts(slot_count, 0);
    BitWriter extra_bits;
    for (const Part& part : parts) {
        for (size_t k = 0; k < slot_count; ++k) counts[k] += part.counts[k];
        extra_bits.append(part.extra);
    }
    std::vector<uint8_t> extra = extra_bits.finish();
    std::vector<uint16_t> freq(slot_count);
    std::vector<uint16_t> cum(slot_count);
    for (uint32_t c = 0; c < prans_contexts; ++c) {
        normalize(&counts[size_t(c) * prans_tokens], &freq[size_t(c) * prans_tokens]);
        uint32_t sum = 0;
        for (uint32_t s = 0; s < prans_tokens; ++s) {
            cum[size_t(c) * prans_tokens + s] = uint16_t(sum);
            sum += freq[size_t(c) * prans_tokens + s];
        }
    }
    // s / f as a multiply: floor(s * magic / 2^64) with magic =
    // floor((2^64 - 1) / f) + 1 (the ceiling of 2^64 / f) is floor(s / f)
    // for every s < 2^32 and 2 <= f < 2^32 (the product's excess, below
    // s / 2^64 < 2^-32, cannot reach the next integer, which is at least
    // 1 / f away). f = 1 takes s itself (magic 0, add_s set).
    std::vector<uint64_t> magic(freq.size());
    std::vector<uint32_t> add_s(freq.size());
    for (size_t k = 0; k < freq.size(); ++k) {
        magic[k] = freq[k] > 1 ? ~uint64_t(0) / freq[k] + 1 : 0;
        add_s[k] = freq[k] == 1 ? ~0u : 0u;
    }

    // Pass 2, backward: rANS with interleaved states (entry k uses state
    // k mod states); words come out in reverse decoding order.
    uint32_t x[prans_max_states];
    std::fill(x, x + states, prans_state_low);
    std::vector<uint16_t> words;
    for (uint64_t k = entries; k-- > 0;) {
        const size_t at = slots[size_t(k)];
        const uint32_t f = freq[at];
        uint32_t& s = x[k & (states - 1)];
        // Renormalize first so that the step keeps the state below 2^32.
        if (uint64_t(s) >= (uint64_t(f) << (32 - prans_prob_bits))) {
            words.push_back(uint16_t(s));
            s >>= 16;
        }
        const uint32_t quotient = uint32_t((unsigned __int128)s * magic[at] >> 64) + (s & add_s[at]);
        s = (quotient << prans_prob_bits) + (s - quotient * f) + cum[at];
    }
    slots.reset();
    std::reverse(words.begin(), words.end());

    std::vector<uint8_t> out;
    out.reserve(prans_header_bytes(states) + words.size() * 2 + extra.size());
    for (uint16_t f : freq) put_u16(out, f);
    put_u64(out, uint64_t(words.size()) * 2);
    put_u64(out, extra.size());
    for (uint32_t k = 0; k < states; ++k) put_u32(out, x[k]);
    put_u32(out, mul);
    out.push_back(uint8_t(shift));
    out.push_back(0);
    out.push_back(0);
    out.push_back(0);
    for (uint16_t w : words) put_u16(out, w);
    out.insert(out.end(), extra.begin(), extra.end());
    return out;
}

// Rewrites nearest codes (quantize_channel's, of `thickness` at `scale`)
// to the codes quantize_channel_predictable() promises, in the codec's
// order (column j, then row i), predicting each from the codes already
// chosen exactly as prans_encode_codes() will (length codes by mul and
// shift, then the plane), and keeping the prediction when it lies within
// `tolerance` of d / scale, else the nearer end of that range. A column
// reads the one before it, so the columns run in the encoder's fixed
// blocks, each starting from its first column's nearest codes, which it
// leaves as they are: blocks in parallel, the same codes for any thread
// count. Diagonal entries keep their codes (0: a chord from a cell to
// itself has no length), and so do the pairs `kept` drops (the caller has
// zeroed their nearest codes).
template <class T>
void shape_codes(T* codes, const float* thickness, double scale, const std::vector<uint8_t>& cells, uint32_t bits,
                 uint32_t mul, uint32_t shift, double tolerance, const std::vector<uint64_t>* kept) {
    using namespace lut_detail;
    const uint32_t m = uint32_t(cells.size() / 12);
    const double max_code = double((1u << bits) - 1);
    const LengthModel model(cells, bits, mul, shift);
    const std::vector<uint32_t> bounds = column_blocks(m, true);
    tbb::parallel_for(uint32_t(0), uint32_t(bounds.size() - 1), [&](uint32_t b) {
        const uint32_t first = bounds[b], last = bounds[b + 1];
        if (first >= last) return;
        std::vector<int32_t> prev(m + 1, 0), cur(m + 1, 0), len(m + 1);
        model.deficits(first, codes, len.data(), prev.data());
        for (uint32_t j = first + 1; j < last; ++j) {
            const uint64_t column = packed_count(j);
            model.column(j, len.data());
            for (uint32_t i = 0; i < j; ++i) {
                const float d = thickness[column + i];
                // d as quantize_channel reads it, in code steps.
                const bool dropped = kept && !pair_kept(*kept, column + i);
                const double v = d > 0.0f && !dropped ? std::min(max_code, double(d) / scale) : 0.0;
                // A dropped pair must read 0. (A chord without material may
                // read up to the tolerance, like any other: holding those at
                // 0 too cost the torus at 60 a third more bytes at 8.5.)
                const double lo = std::max(0.0, std::ceil(v - tolerance));
                const double hi = dropped ? 0.0 : std::min(max_code, std::floor(v + tolerance));
                const double want = double(len[i] - prans_predict(cur.data(), prev.data(), i, j));
                const int32_t code = int32_t(std::clamp(want, lo, hi));
                codes[column + i] = T(code);
                cur[i] = len[i] - code;
            }
            cur[j] = len[j] - int32_t(codes[column + j]);
            std::swap(prev, cur);
        }
    });
}

}  // namespace

std::vector<LutCellRecord> lut_cells(const Cells& cells, Endpoints endpoints) {
    const Grid& g = cells.grid;
    for (uint32_t d : g.dims)
        if (d > lut_max_grid_dim) throw Error(Status::unsupported, "grid sides above 65535 do not fit a .tlut");
    if (cells.cells.size() > lut_max_cells)
        throw Error(Status::unsupported, std::to_string(cells.cells.size()) +
                                             " cells do not fit a .tlut (at most 65535); lower --resolution");
    std::vector<LutCellRecord> out(cells.cells.size());
    for (size_t i = 0; i < out.size(); ++i) {
        const Cell& c = cells.cells[i];
        const Vec3& p = c.endpoint(endpoints);
        for (size_t a = 0; a < 3; ++a) {
            out[i].voxel[a] = uint16_t(c.voxel[a]);
            const double f = ((p[a] - g.origin[a]) / g.voxel_size - c.voxel[a]) * 65536.0;
            out[i].offset[a] = uint16_t(std::clamp(std::floor(f + 0.5), 0.0, 65535.0));
        }
    }
    return out;
}

LutChannel quantize_channel(const std::vector<float>& thickness, uint32_t bits, const std::string& name) {
    if (bits != 8 && bits != 16) throw Error(Status::usage, "--bits must be 8 or 16");
    const uint32_t max_code = (1u << bits) - 1;
    // The largest value (NaN compares false), in eight running maxima: one
    // would chain every comparison on the one before (the maximum is the
    // same in any order).
    float most[8] = {};
    const size_t whole = thickness.size() / 8 * 8;
    for (size_t k = 0; k < whole; k += 8)
        for (size_t lane = 0; lane < 8; ++lane)
            most[lane] = thickness[k + lane] > most[lane] ? thickness[k + lane] : most[lane];
    float largest = 0.0f;
    for (size_t k = whole; k < thickness.size(); ++k) largest = thickness[k] > largest ? thickness[k] : largest;
    for (float m : most) largest = m > largest ? m : largest;
    LutChannel ch;
    ch.name = name;
    ch.scale = largest > 0.0f ? double(largest) / max_code : 0.0;
    // min(max_code, floor(x)) as floor(min(max_code, x)), the floor a
    // conversion (x >= 0.5): no libm call per value. A NaN quotient (an
    // infinite thickness) still gives max_code. Without branches, so that
    // blocks of values convert in vector lanes (ch.scale is positive
    // whenever some value is).
    const double scale = ch.scale > 0.0 ? ch.scale : 1.0;
    auto code = [&](float d) -> uint32_t {
        const double q = std::min<double>(max_code, double(d) / scale + 0.5);
        return d > 0.0f ? uint32_t(q) : 0u;
    };
    // Each code depends on its value alone: blocks in parallel, the same
    // codes for any thread count.
    auto fill = [&](auto* out) {
        tbb::parallel_for(tbb::blocked_range<size_t>(0, thickness.size(), size_t(1) << 20),
                          [&](const tbb::blocked_range<size_t>& r) {
                              for (size_t k = r.begin(); k != r.end(); ++k)
                                  out[k] = static_cast<std::remove_pointer_t<decltype(out)>>(code(thickness[k]));
                          });
    };
    if (bits == 8) {
        ch.codes8.resize(thickness.size());
        fill(ch.codes8.data());
    } else {
        ch.codes16.resize(thickness.size());
        fill(ch.codes16.data());
    }
    return ch;
}

// Both make_lut()s: the channels are quantized from the table as it is
// (quantize_channel reads the floats, it needs no copy); `release`, when
// set, frees each float channel once its codes exist.
namespace {
LutContent make_lut_from(const Cells& cells, Endpoints endpoints, const ChordTable& table, uint32_t bits,
                         const std::vector<std::string>& names, double code_tolerance, const std::vector<uint64_t>* kept,
                         ChordTable* release) {
    LutContent lut;
    lut.bits = bits;
    lut.endpoints = endpoints;
    lut.grid = cells.grid;
    lut.cells = lut_cells(cells, endpoints);
    for (size_t c = 0; c < table.thickness.size(); ++c) {
        const std::string name = c < names.size() ? names[c] : "";
        lut.channels.push_back(code_tolerance == 0.5 && !kept
                                   ? quantize_channel(table.thickness[c], bits, name)
                                   : quantize_channel_predictable(table.thickness[c], bits, name, lut.cells, lut.grid.voxel_size,
                                                                  code_tolerance, kept));
        if (release) std::vector<float>().swap(release->thickness[c]);
    }
    return lut;
}
}  // namespace

LutContent make_lut(const Cells& cells, Endpoints endpoints, ChordTable&& table, uint32_t bits,
                    const std::vector<std::string>& names, double code_tolerance, const std::vector<uint64_t>* kept) {
    return make_lut_from(cells, endpoints, table, bits, names, code_tolerance, kept, &table);
}

LutContent make_lut(const Cells& cells, Endpoints endpoints, const ChordTable& table, uint32_t bits,
                    const std::vector<std::string>& names, double code_tolerance, const std::vector<uint64_t>* kept) {
    return make_lut_from(cells, endpoints, table, bits, names, code_tolerance, kept, nullptr);
}

// Estimated bits of a lossless PRANS channel (token entropy per context
// plus extra bits) over every `stride`-th column, for choosing a predictor
// without encoding twice. Each sampled column's neighbours come straight
// from the codes, so the sample needs no sequential pass.
template <class T>
double estimate_bits(const T* codes, const std::vector<uint8_t>& cells, uint32_t bits, uint32_t mul, uint32_t shift,
                     uint32_t stride) {
    using namespace lut_detail;
    const uint32_t m = uint32_t(cells.size() / 12);
    const LengthModel model(cells, bits, mul, shift);
    std::vector<uint64_t> counts(size_t(prans_contexts) * prans_tokens, 0);
    std::vector<int32_t> prev(m + 1, 0), cur(m + 1, 0), len(m + 1);
    double extra = 0.0;
    for (uint32_t j = 0; j < m; j += stride) {
        if (j > 0) model.deficits(j - 1, codes, len.data(), prev.data());
        model.deficits(j, codes, len.data(), cur.data());
        for (uint32_t i = 0; i <= j; ++i) {
            const int32_t pred = prans_predict(cur.data(), prev.data(), i, j);
            const uint32_t token = prans_token(zigzag(cur[i] - pred));
            ++counts[size_t(prans_context(prev.data(), i, j)) * prans_tokens + token];
            if (token >= 16) extra += token - 12;
        }
    }
    double total = extra;
    for (uint32_t c = 0; c < prans_contexts; ++c) {
        uint64_t n = 0;
        for (uint32_t t = 0; t < prans_tokens; ++t) n += counts[size_t(c) * prans_tokens + t];
        for (uint32_t t = 0; t < prans_tokens; ++t)
            if (const uint64_t k = counts[size_t(c) * prans_tokens + t]) total -= double(k) * std::log2(double(k) / double(n));
    }
    return total;
}

namespace {
// Whether the channel's codes are estimated smaller without the length
// prediction than with it (mul, shift), over every stride-th column; ties
// keep the length prediction.
bool plain_prediction_smaller(const LutChannel& ch, uint32_t bits, const std::vector<uint8_t>& records, uint32_t mul,
                              uint32_t shift, uint32_t stride) {
    if (bits == 8)
        return estimate_bits(ch.codes8.data(), records, 8, 0, 0, stride) < estimate_bits(ch.codes8.data(), records, 8, mul, shift, stride);
    return estimate_bits(ch.codes16.data(), records, 16, 0, 0, stride) < estimate_bits(ch.codes16.data(), records, 16, mul, shift, stride);
}
}  // namespace

void drop_pairs(LutChannel& channel, uint32_t bits, const std::vector<uint64_t>& kept) {
    const size_t n = bits == 8 ? channel.codes8.size() : channel.codes16.size();
    if (kept.size() < (n + 63) / 64) throw Error(Status::usage, "the kept-pairs mask is shorter than the table");
    for (size_t k = 0; k < n; ++k) {
        if (pair_kept(kept, k)) continue;
        if (bits == 8) channel.codes8[k] = 0;
        else channel.codes16[k] = 0;
    }
}

LutChannel quantize_channel_predictable(const std::vector<float>& thickness, uint32_t bits, const std::string& name,
                                        const std::vector<LutCellRecord>& cells, double voxel_size, double tolerance,
                                        const std::vector<uint64_t>* kept) {
    if (!(tolerance >= 0.5) || !(tolerance <= lut_max_code_tolerance))
        throw Error(Status::usage, "the code tolerance must be from 0.5 to 255 code steps");
    if (cells.size() > lut_max_cells)
        throw Error(Status::usage, std::to_string(cells.size()) + " cells do not fit a .tlut (at most 65535)");
    if (thickness.size() != packed_count(uint32_t(cells.size())))
        throw Error(Status::usage, "a table of " + std::to_string(thickness.size()) + " values for " + std::to_string(cells.size()) +
                                       " cells (it needs M (M + 1) / 2)");
    LutChannel ch = quantize_channel(thickness, bits, name);
    if (kept) drop_pairs(ch, bits, *kept);
    if (tolerance == 0.5 || !(ch.scale > 0.0)) return ch;
    const std::vector<uint8_t> records = cell_records(cells);
    uint32_t mul, shift;
    length_factor(voxel_size, ch.scale, mul, shift);
    // The predictor prans_encode() would pick for the nearest codes; the
    // codes are then shaped for it (and it keeps picking it).
    const uint32_t m = uint32_t(cells.size());
    const uint32_t stride = m < 2048 ? 1 : 8;
    if (mul != 0 && plain_prediction_smaller(ch, bits, records, mul, shift, stride)) mul = shift = 0;
    if (bits == 8) shape_codes(ch.codes8.data(), thickness.data(), ch.scale, records, 8, mul, shift, tolerance, kept);
    else shape_codes(ch.codes16.data(), thickness.data(), ch.scale, records, 16, mul, shift, tolerance, kept);
    return ch;
}

std::vector<uint8_t> prans_encode(const LutContent& lut, size_t channel, uint32_t max_error, LutCodec codec) {
    if (codec != LutCodec::prans && codec != LutCodec::prans32) throw Error(Status::usage, "prans_encode needs a prans codec");
    const uint32_t states = prans_state_count(uint32_t(codec));
    const LutChannel& ch = lut.channels.at(channel);
    const std::vector<uint8_t> cells = cell_records(lut.cells);
    uint32_t mul, shift;
    length_factor(lut.grid.voxel_size, ch.scale, mul, shift);
    auto encode = [&](uint32_t mu, uint32_t sh) {
        return lut.bits == 8 ? prans_encode_codes(ch.codes8.data(), cells, 8, mu, sh, max_error, states)
                             : prans_encode_codes(ch.codes16.data(), cells, 16, mu, sh, max_error, states);
    };
    if (mul == 0) return encode(0, 0);
    // The length predictor pays where chords run inside the medium (one
    // solid medium); for a thin medium seen through air (a glass shell) the
    // plain prediction can be smaller. Small tables are encoded both ways
    // and the smaller kept (the length predictor on ties); large ones are
    // chosen by the estimated size of every 8th column, which costs an
    // eighth of an encode instead of a whole one.
    const uint32_t m = uint32_t(lut.cells.size());
    if (m < 2048) {
        std::vector<uint8_t> with_length = encode(mul, shift);
        std::vector<uint8_t> plain = encode(0, 0);
        return plain.size() < with_length.size() ? plain : with_length;
    }
    return plain_prediction_smaller(ch, lut.bits, cells, mul, shift, 8) ? encode(0, 0) : encode(mul, shift);
}

std::vector<uint8_t> encode_lut(const LutContent& lut, LutCodec codec, uint32_t max_error) {
    if (max_error > lut_max_code_error)
        throw Error(Status::usage, "the near-lossless error is at most " + std::to_string(lut_max_code_error) + " codes");
    const bool prans = codec == LutCodec::prans || codec == LutCodec::prans32;
    if (codec != LutCodec::raw && !prans) throw Error(Status::usage, "unknown codec " + std::to_string(uint32_t(codec)));
    if (max_error > 0 && !prans) throw Error(Status::usage, "near-lossless needs a prans codec");
    const uint32_t m = uint32_t(lut.cells.size());
    if (lut.cells.empty() || lut.cells.size() > lut_max_cells)
        throw Error(Status::usage, "a .tlut holds 1 to 65535 cells, not " + std::to_string(lut.cells.size()));
    if (lut.channels.empty() || lut.channels.size() > lut_max_channels)
        throw Error(Status::usage, "a .tlut holds 1 to 16 channels, not " + std::to_string(lut.channels.size()));
    if (lut.bits != 8 && lut.bits != 16) throw Error(Status::usage, "bits must be 8 or 16");
    for (uint32_t d : lut.grid.dims)
        if (d < 1 || d > lut_max_grid_dim) throw Error(Status::usage, "grid sides must be 1 to 65535");
    if (!(lut.grid.voxel_size > 0.0) || !std::isfinite(lut.grid.voxel_size))
        throw Error(Status::usage, "the voxel size must be finite and positive");
    for (size_t a = 0; a < 3; ++a)
        if (!(std::fabs(lut.grid.origin[a]) <= lut_max_coordinate) ||
            !(std::fabs(lut.grid.origin[a] + lut.grid.voxel_size * lut.grid.dims[a]) <= lut_max_coordinate))
            throw Error(Status::unsupported, "the grid must lie within +-1e30 mesh units");
    const uint64_t values = packed_count(m);
    for (const LutChannel& ch : lut.channels) {
        const size_t n = lut.bits == 8 ? ch.codes8.size() : ch.codes16.size();
        if (n != values)
            throw Error(Status::usage, "channel '" + ch.name + "' has " + std::to_string(n) + " codes, not " +
                                           std::to_string(values));
        if (ch.name.size() > 255 || ch.name.find('\0') != std::string::npos)
            throw Error(Status::usage, "channel names are at most 255 bytes without NUL");
        if (!std::isfinite(ch.scale) || ch.scale < 0.0)
            throw Error(Status::usage, "channel scales must be finite and not negative");
    }
    if (lut.lights.directions.size() > lut_max_light_directions)
        throw Error(Status::usage, "at most " + std::to_string(lut_max_light_directions) + " light directions");
    if (!(lut.lights.cone_degrees >= 0.0 && lut.lights.cone_degrees <= 90.0)) throw Error(Status::usage, "the light cone is 0 to 90 degrees");
    for (const auto& d : lut.lights.directions)
        if (!(std::fabs(std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) - 1.0) <= 1e-6))
            throw Error(Status::usage, "light directions must be of unit length (format/SPEC.md 5.5)");
    const bool lights = !lut.lights.directions.empty();
    const uint32_t sections = 1 + uint32_t(lut.channels.size()) + (lights ? 1 : 0);

    std::vector<uint8_t> out(lut_identifier, lut_identifier + sizeof lut_identifier);
    put_u32(out, lut_format_version_1);
    put_u32(out, m);
    put_u16(out, uint32_t(lut.channels.size()));
    out.push_back(uint8_t(lut.bits));
    out.push_back(lut.endpoints == Endpoints::surface ? lut_endpoints_surface : lut_endpoints_centre);
    for (uint32_t d : lut.grid.dims) put_u32(out, d);
    put_u32(out, sections);
    for (double o : lut.grid.origin) put_f64(out, o);
    put_f64(out, lut.grid.voxel_size);
    put_u64(out, 0);  // file bytes, set below
    put_u32(out, 0);  // flags
    put_u32(out, 0);  // reserved
    put_u32(out, 0);  // reserved
    put_u32(out, 0);  // header CRC, set below
    const size_t table_at = out.size();
    out.resize(out.size() + size_t(sections) * lut_section_entry_bytes, 0);

    auto begin_section = [&](uint32_t s, uint32_t kind, uint32_t index) {
        pad8(out);
        const size_t e = table_at + size_t(s) * lut_section_entry_bytes;
        set_u32(out, e, kind);
        set_u32(out, e + 4, index);
        set_u64(out, e + 8, out.size());
        return out.size();
    };
    auto end_section = [&](uint32_t s, size_t start) {
        const size_t e = table_at + size_t(s) * lut_section_entry_bytes;
        set_u64(out, e + 16, out.size() - start);
        set_u32(out, e + 24, lut_detail::crc32c_update(0, out.data() + start, out.size() - start));
    };

    size_t start = begin_section(0, lut_section_cells, 0);
    const std::vector<uint8_t> records = cell_records(lut.cells);
    out.insert(out.end(), records.begin(), records.end());
    end_section(0, start);

    // The channels' codec data are independent: encoded side by side, all
    // of them for 8-bit codes, half of them at a time for 16-bit ones. Each
    // channel in flight holds two bytes an entry of slots; a bake has freed
    // the float table's four (make_lut) but holds its codes' one or two, so
    // with 16-bit codes all channels at once would raise its peak (the
    // bottle at 56, two channels, peak RSS: 292.7 MiB before the slots,
    // 305.5 MiB with both channels in flight, 293.1 MiB with one).
    std::vector<std::vector<uint8_t>> encoded(lut.channels.size());
    const size_t in_flight = lut.bits == 8 ? lut.channels.size() : (lut.channels.size() + 1) / 2;
    if (prans)
        for (size_t first = 0; first < lut.channels.size(); first += in_flight)
            tbb::parallel_for(first, std::min(lut.channels.size(), first + in_flight),
                              [&](size_t c) { encoded[c] = prans_encode(lut, c, max_error, codec); });
    for (uint32_t c = 0; c < lut.channels.size(); ++c) {
        const LutChannel& ch = lut.channels[c];
        start = begin_section(c + 1, lut_section_channel, c);
        put_u32(out, uint32_t(codec));
        put_u32(out, 0);  // flags
        put_f64(out, ch.scale);
        put_u64(out, values);
        put_u16(out, uint32_t(ch.name.size()));
        out.push_back(uint8_t(max_error));  // 0: lossless
        out.push_back(0);
        put_u32(out, 0);
        out.insert(out.end(), ch.name.begin(), ch.name.end());
        pad8(out);
        if (codec == LutCodec::raw) {
            if (lut.bits == 8) {
                out.insert(out.end(), ch.codes8.begin(), ch.codes8.end());
            } else {
                for (uint16_t v : ch.codes16) put_u16(out, v);
            }
        } else {
            out.insert(out.end(), encoded[c].begin(), encoded[c].end());
            encoded[c] = {};
        }
        end_section(c + 1, start);
    }

    if (lights) {  // section 5.5
        start = begin_section(sections - 1, lut_section_lights, 0);
        put_u32(out, uint32_t(lut.lights.directions.size()));
        put_u32(out, 0);  // reserved
        put_f64(out, lut.lights.cone_degrees);
        for (const auto& d : lut.lights.directions)
            for (double v : d) put_f64(out, v);
        end_section(sections - 1, start);
    }

    set_u64(out, 72, out.size());
    uint32_t crc = lut_detail::crc32c_update(0, out.data(), 92);
    crc = lut_detail::crc32c_update(crc, out.data() + table_at, size_t(sections) * lut_section_entry_bytes);
    set_u32(out, 92, crc);
    return out;
}

void write_file_bytes(const std::string& path, const std::vector<uint8_t>& bytes) {
    const std::string tmp = path + ".part";
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) throw Error(Status::io, "cannot write '" + path + "'");
    const bool wrote = bytes.empty() || std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
    const bool closed = std::fclose(f) == 0;
    if (!wrote || !closed || std::rename(tmp.c_str(), path.c_str()) != 0) {
        std::remove(tmp.c_str());
        throw Error(Status::io, "error writing '" + path + "'");
    }
}

std::vector<uint8_t> read_file_bytes(const std::string& path, uint64_t max_bytes) {
    return detail::read_file(path, max_bytes);
}

}  // namespace lucent

namespace lucent {

LutLights read_lut_lights(const uint8_t* data, size_t size) {
    using namespace lut_detail;
    LutLights lights;
    if (size < lut_header_bytes) return lights;
    const uint32_t sections = load_u32(data + 36);
    bool seen = false;
    for (uint32_t s = 0; s < sections; ++s) {
        const uint64_t e = lut_header_bytes + uint64_t(s) * lut_section_entry_bytes;
        if (e + lut_section_entry_bytes > size || load_u32(data + e) != lut_section_lights) continue;
        const uint64_t offset = load_u64(data + e + 8), length = load_u64(data + e + 16);
        if (seen) throw Error(Status::invalid_input, "INVALID_LIGHTS: more than one LIGHTS section");
        seen = true;
        if (offset > size || length > size - offset || length < 16)
            throw Error(Status::invalid_input, "INVALID_LIGHTS: the LIGHTS section is shorter than its 16-byte header");
        const uint8_t* p = data + offset;
        const uint32_t count = load_u32(p);
        if (count == 0 || count > lut_max_light_directions || length != 16 + uint64_t(count) * 24 || load_u32(p + 4) != 0)
            throw Error(Status::invalid_input, "INVALID_LIGHTS: the LIGHTS section's count and length disagree");
        lights.cone_degrees = load_f64(p + 8);
        if (!(lights.cone_degrees >= 0.0 && lights.cone_degrees <= 90.0))
            throw Error(Status::invalid_input, "INVALID_LIGHTS: the cone is outside 0..90 degrees");
        for (uint32_t d = 0; d < count; ++d) {
            std::array<double, 3> v{};
            for (size_t a = 0; a < 3; ++a) v[a] = load_f64(p + 16 + 24 * uint64_t(d) + 8 * a);
            const double n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            if (!(std::fabs(n - 1.0) <= 1e-6)) throw Error(Status::invalid_input, "INVALID_LIGHTS: a direction is not of unit length");
            lights.directions.push_back(v);
        }
    }
    return lights;
}

}  // namespace lucent
