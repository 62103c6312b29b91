// The LUT file: encoder (baker/lut.hpp) against the runtime reader
// (lucent/lut.hpp), and the voxel chords engine that feeds it.
#include <catch2/catch.hpp>

#include "lucent/baker/chords.hpp"
#include "lucent/baker/error.hpp"
#include "lucent/baker/lut.hpp"
#include "lucent/baker/pipeline.hpp"
#include "lucent/baker/samples.hpp"
#include "lucent/baker/vec3.hpp"
#include "lucent/lut.hpp"

#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <random>

using namespace lucent;

namespace {

// A content of m cells on a grid with codes from a smooth field plus noise
// of the given amplitude (in codes).
LutContent make_content(uint32_t m, uint32_t channels, uint32_t bits, uint32_t noise, uint32_t seed = 7) {
    LutContent c;
    c.bits = bits;
    c.grid.origin = {-3.0, 1.0, 0.25};
    c.grid.voxel_size = 0.05;
    c.grid.dims = {64, 64, 64};
    std::mt19937 rng(seed);
    for (uint32_t i = 0; i < m; ++i) {
        LutCellRecord r;
        r.voxel = {uint16_t(i % 64), uint16_t((i / 64) % 64), uint16_t(i / 4096)};
        r.offset = {uint16_t(rng()), uint16_t(rng()), uint16_t(rng())};
        c.cells.push_back(r);
    }
    const uint32_t max_code = (1u << bits) - 1;
    for (uint32_t ch = 0; ch < channels; ++ch) {
        LutChannel channel;
        channel.name = "medium " + std::to_string(ch);
        channel.scale = 0.001 * (ch + 1);
        for (uint32_t j = 0; j < m; ++j)
            for (uint32_t i = 0; i <= j; ++i) {
                double d = 0.0;
                for (size_t a = 0; a < 3; ++a) d += std::pow(double(c.cells[i].voxel[a]) - c.cells[j].voxel[a], 2);
                uint64_t v = uint64_t(std::sqrt(d) * max_code / 120.0) + (noise ? rng() % (noise + 1) : 0);
                v = std::min<uint64_t>(v, max_code);
                if (bits == 8) channel.codes8.push_back(uint8_t(v));
                else channel.codes16.push_back(uint16_t(v));
            }
        c.channels.push_back(std::move(channel));
    }
    return c;
}

void require_same(const LutContent& c, const Lut& lut) {
    REQUIRE(lut.cell_count() == c.cells.size());
    REQUIRE(lut.channel_count() == c.channels.size());
    REQUIRE(lut.bits() == c.bits);
    for (size_t i = 0; i < c.cells.size(); ++i) {
        CHECK(lut.cells()[i].voxel == c.cells[i].voxel);
        for (size_t a = 0; a < 3; ++a) {
            const double want = c.grid.origin[a] + (c.cells[i].voxel[a] + c.cells[i].offset[a] / 65536.0) * c.grid.voxel_size;
            CHECK(std::abs(lut.cells()[i].point[a] - want) <= 1e-12);
        }
    }
    for (uint32_t ch = 0; ch < c.channels.size(); ++ch) {
        CHECK(lut.scale(ch) == c.channels[ch].scale);
        CHECK(lut.channel_name(ch) == c.channels[ch].name);
        const uint32_t m = lut.cell_count();
        size_t wrong = 0;
        for (uint32_t j = 0; j < m; ++j)
            for (uint32_t i = 0; i <= j; ++i) {
                const uint64_t k = packed_index(i, j);
                const uint32_t want = c.bits == 8 ? c.channels[ch].codes8[k] : c.channels[ch].codes16[k];
                wrong += lut.code(i, j, ch) != want || lut.code(j, i, ch) != want;
            }
        CHECK(wrong == 0);
    }
}

}  // namespace

TEST_CASE("lut round trip: raw, prans and prans32, 8 and 16 bits, smooth and noisy codes", "[lut]") {
    for (uint32_t bits : {8u, 16u})
        for (uint32_t noise : {0u, 3u, 255u, 40000u})
            for (LutCodec codec : {LutCodec::raw, LutCodec::prans, LutCodec::prans32}) {
                if (bits == 8 && noise > 255) continue;
                CAPTURE(bits, noise, int(codec));
                const LutContent c = make_content(150, 2, bits, noise);
                const std::vector<uint8_t> file = encode_lut(c, codec);
                Lut lut;
                REQUIRE(lut_load(file.data(), file.size(), lut) == LutResult::ok);
                require_same(c, lut);
                // Deterministic: the same content gives the same bytes.
                CHECK(encode_lut(c, codec) == file);
            }
}

TEST_CASE("lut round trip at the smallest tables: M = 1, 2, 3 and an all-zero channel", "[lut][extremes]") {
    for (uint32_t m : {1u, 2u, 3u}) {
        LutContent c = make_content(m, 1, 8, 5);
        c.channels[0].scale = 0.0;
        std::fill(c.channels[0].codes8.begin(), c.channels[0].codes8.end(), 0);
        const std::vector<uint8_t> file = encode_lut(c);
        Lut lut;
        REQUIRE(lut_load(file.data(), file.size(), lut) == LutResult::ok);
        require_same(c, lut);
        CHECK(lut.thickness(0, m - 1) == 0.0f);
    }
}

TEST_CASE("prans is smaller than raw on smooth tables and never much larger on noise", "[lut]") {
    const LutContent smooth = make_content(300, 1, 8, 1);
    const size_t raw = encode_lut(smooth, LutCodec::raw).size();
    const size_t coded = encode_lut(smooth, LutCodec::prans).size();
    CHECK(coded * 2 < raw);
    // Uniform noise over all 16 bits: incompressible; the overhead stays small.
    const LutContent noise = make_content(120, 1, 16, 65535);
    CHECK(encode_lut(noise, LutCodec::prans).size() < encode_lut(noise, LutCodec::raw).size() * 11 / 10 + 2048);
}

TEST_CASE("every proper prefix of a .tlut is TRUNCATED and trailing bytes are refused", "[lut]") {
    const LutContent c = make_content(20, 2, 16, 9);
    const std::vector<uint8_t> file = encode_lut(c);
    LutView view;
    for (size_t n = 0; n < file.size(); ++n) {
        CAPTURE(n);
        REQUIRE(lut_parse(file.data(), n, view) == LutResult::truncated);
    }
    std::vector<uint8_t> longer = file;
    longer.push_back(0);
    CHECK(lut_parse(longer.data(), longer.size(), view) == LutResult::trailing_bytes);
    CHECK(lut_parse(nullptr, 0, view) == LutResult::truncated);
    CHECK(lut_parse(nullptr, 5, view) == LutResult::invalid_argument);
}

TEST_CASE("every single-byte corruption of a .tlut is rejected without a crash", "[lut]") {
    const LutContent c = make_content(24, 2, 8, 2);
    const std::vector<uint8_t> file = encode_lut(c);
    size_t accepted = 0;
    for (size_t at = 0; at < file.size(); ++at) {
        std::vector<uint8_t> bad = file;
        bad[at] ^= 0x21;
        Lut lut;
        const LutResult r = lut_load(bad.data(), bad.size(), lut);
        accepted += r == LutResult::ok;
        CHECK(lut.cell_count() == (r == LutResult::ok ? c.cells.size() : 0));
    }
    // The checksums cover every byte, so no corruption goes unnoticed.
    CHECK(accepted == 0);
}

TEST_CASE("lut_decode honours the allocation cap before allocating", "[lut]") {
    const LutContent c = make_content(200, 3, 16, 0);
    const std::vector<uint8_t> file = encode_lut(c);
    LutView view;
    REQUIRE(lut_parse(file.data(), file.size(), view) == LutResult::ok);
    Lut lut;
    LutLimits small;
    small.max_decoded_bytes = 3 * packed_count(200) * 2;  // the tables alone, no room for the cells
    CHECK(lut_decode(view, lut, small) == LutResult::limit_exceeded);
    CHECK(lut.cell_count() == 0);
    LutLimits enough;
    enough.max_decoded_bytes = 3 * packed_count(200) * 2 + 200 * 128;
    CHECK(lut_decode(view, lut, enough) == LutResult::ok);
}

TEST_CASE("cell_of finds a cell's voxel, its neighbours within the radius, and nothing outside", "[lut]") {
    const LutContent c = make_content(10, 1, 8, 0);
    const std::vector<uint8_t> file = encode_lut(c);
    Lut lut;
    REQUIRE(lut_load(file.data(), file.size(), lut) == LutResult::ok);
    for (uint32_t i = 0; i < lut.cell_count(); ++i) CHECK(lut.cell_of(lut.cells()[i].point) == i);
    const LutGrid& g = lut.grid();
    auto centre = [&](uint32_t x, uint32_t y, uint32_t z) {
        return std::array<float, 3>{float(g.origin[0] + (x + 0.5) * g.voxel_size),
                                    float(g.origin[1] + (y + 0.5) * g.voxel_size),
                                    float(g.origin[2] + (z + 0.5) * g.voxel_size)};
    };
    // Cells are voxels (0..9, 0, 0): the voxel (4, 1, 0) has none, so the
    // nearest point among the 3 x 3 x 3 around it wins; radius 0 finds none.
    const std::array<float, 3> above = centre(4, 1, 0);
    const uint32_t near = lut.cell_of(above);
    REQUIRE(near != no_cell);
    CHECK(lut.cells()[near].voxel[0] >= 3);
    CHECK(lut.cells()[near].voxel[0] <= 5);
    CHECK(lut.cell_of(above, 0) == no_cell);
    CHECK(lut.cell_of(centre(30, 30, 30)) == no_cell);
    CHECK(lut.cell_of(std::array<float, 3>{NAN, 0.0f, 0.0f}) == no_cell);
    CHECK(lut.cell_of(std::array<float, 3>{-1e30f, 0.0f, 0.0f}) == no_cell);
    CHECK(lut.cell_of(std::array<float, 3>{INFINITY, 0.0f, 0.0f}) == no_cell);
    CHECK(lut.cell_of(std::array<double, 3>{1e300, 1e300, 1e300}, 65535) == no_cell);
    // A wide radius scans the cells instead of the voxels and finds the
    // nearest representative point.
    const std::array<double, 3> far = {g.origin[0] + 40.5 * g.voxel_size, g.origin[1] + 0.5 * g.voxel_size,
                                       g.origin[2] + 0.5 * g.voxel_size};
    CHECK(lut.cell_of(far, 1) == no_cell);
    uint32_t nearest = 0;
    double best = INFINITY;
    for (uint32_t i = 0; i < lut.cell_count(); ++i) {
        const double d = std::pow(lut.cells()[i].point[0] - far[0], 2) + std::pow(lut.cells()[i].point[1] - far[1], 2) +
                         std::pow(lut.cells()[i].point[2] - far[2], 2);
        if (d < best) {
            best = d;
            nearest = i;
        }
    }
    CHECK(lut.cell_of(far, 65535) == nearest);
}

TEST_CASE("grids beyond 1e30 are refused and a float-rounded point still finds its cell at the grid edge", "[lut][extremes]") {
    // The writer refuses them (the reader's side is a conformance vector).
    LutContent c = make_content(5, 1, 8, 0);
    c.grid.origin = {1e300, 0.0, 0.0};
    CHECK_THROWS_AS(encode_lut(c), Error);
    c = make_content(5, 1, 8, 0);
    c.grid.origin = {1e30 - 1.0, 0.0, 0.0};  // the far side past 1e30
    c.grid.voxel_size = 1e27;
    CHECK_THROWS_AS(encode_lut(c), Error);
    std::vector<uint8_t> file;
    // float(0.7) is below 0.7: the point of a cell at offset 0 on the grid's
    // lower face rounds to just outside the grid.
    c = make_content(5, 1, 8, 0);
    c.grid.origin = {0.7, 0.7, 0.7};
    for (LutCellRecord& r : c.cells) r.offset = {0, 0, 0};
    file = encode_lut(c);
    Lut lut;
    REQUIRE(lut_load(file.data(), file.size(), lut) == LutResult::ok);
    for (uint32_t i = 0; i < lut.cell_count(); ++i) {
        const std::array<double, 3>& p = lut.cells()[i].point;
        CHECK(lut.cell_of(p) == i);
        CHECK(lut.cell_of(std::array<float, 3>{float(p[0]), float(p[1]), float(p[2])}) == i);
    }
    // A negative zero scale is zero, not negative.
    c = make_content(3, 1, 8, 0);
    c.channels[0].scale = -0.0;
    std::fill(c.channels[0].codes8.begin(), c.channels[0].codes8.end(), 0);
    file = encode_lut(c);
    CHECK(lut_load(file.data(), file.size(), lut) == LutResult::ok);
}

TEST_CASE("thickness is code times scale and transmittance stays finite between 0 and 1", "[lut][extremes]") {
    const LutContent c = make_content(30, 2, 16, 3);
    const std::vector<uint8_t> file = encode_lut(c);
    Lut lut;
    REQUIRE(lut_load(file.data(), file.size(), lut) == LutResult::ok);
    for (uint32_t ch = 0; ch < 2; ++ch)
        CHECK(lut.thickness(3, 17, ch) == float(c.channels[ch].codes16[packed_index(3, 17)] * c.channels[ch].scale));
    CHECK(transmittance(0.0f, 5.0f) == 1.0f);
    CHECK(transmittance(2.0f, 0.0f) == 1.0f);
    CHECK(transmittance(1e4f, 1.0f) == 0.0f);
    CHECK(transmittance(INFINITY, 1.0f) == 0.0f);
    CHECK(transmittance(NAN, 1.0f) == 1.0f);
    CHECK(transmittance(INFINITY, 0.0f) == 1.0f);  // inf * 0 is NaN: no attenuation
    CHECK(std::abs(transmittance(0.5f, 2.0f) - std::exp(-1.0f)) < 1e-7f);
    const float sigma[3] = {1.0f, 2.0f, NAN}, d[3] = {0.5f, 0.25f, 1.0f};
    CHECK(std::abs(transmittance(sigma, d, 3) - std::exp(-1.0f)) < 1e-7f);
    const float big[2] = {1e30f, 1e30f}, far[2] = {1e30f, 1e30f};
    CHECK(transmittance(big, far, 2) == 0.0f);
}

TEST_CASE("volume_sigma and world_thickness follow the extension's attenuation and units rules", "[lut]") {
    // sigma = -ln(color) / distance; the bottle's liquid: 0.2 over 0.25.
    CHECK(volume_sigma(0.2f, 0.25f) == Approx(-std::log(0.2) / 0.25).epsilon(1e-6));
    CHECK(volume_sigma(1.0f, 0.25f) == 0.0f);
    CHECK(volume_sigma(1.5f, 0.25f) == 0.0f);
    CHECK(volume_sigma(0.5f, INFINITY) == 0.0f);  // KHR_materials_volume's default distance
    CHECK(volume_sigma(0.5f, 0.0f) == 0.0f);
    CHECK(volume_sigma(0.5f, NAN) == 0.0f);
    CHECK(volume_sigma(NAN, 1.0f) == 0.0f);
    CHECK(std::isinf(volume_sigma(0.0f, 1.0f)));
    // An attenuation colour of 0: opaque where the chord is inside, clear where it is not.
    CHECK(transmittance(volume_sigma(0.0f, 1.0f), 0.1f) == 0.0f);
    CHECK(transmittance(volume_sigma(0.0f, 1.0f), 0.0f) == 1.0f);
    // e^-1 after one attenuationDistance of a colour of 1/e: the definition.
    CHECK(transmittance(volume_sigma(std::exp(-1.0f), 2.0f), 2.0f) == Approx(std::exp(-1.0)).epsilon(1e-6));

    const float a[3] = {0, 0, 0}, b[3] = {3, 4, 0};
    const float identity[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    const float uniform[9] = {2, 0, 0, 0, 2, 0, 0, 0, 2};
    const float stretch_x[9] = {3, 0, 0, 0, 1, 0, 0, 0, 1};  // chord (3, 4, 0) becomes (9, 4, 0)
    const float rotate_z[9] = {0, 1, 0, -1, 0, 0, 0, 0, 1};
    CHECK(world_thickness(1.5f, identity, a, b) == 1.5f);
    CHECK(world_thickness(1.5f, uniform, a, b) == Approx(3.0f));
    CHECK(world_thickness(1.0f, stretch_x, a, b) == Approx(std::sqrt(97.0f) / 5.0f));
    CHECK(world_thickness(1.0f, rotate_z, a, b) == Approx(1.0f));
    CHECK(world_thickness(0.7f, stretch_x, a, a) == 0.7f);  // the diagonal: no direction, no scale
}

TEST_CASE("quantize_channel: largest value to the largest code, halves up, NaN and negatives to 0", "[lut]") {
    const std::vector<float> d = {0.0f, 1.0f, 0.5f, -2.0f, NAN, 255.0f / 255.0f * 0.25f};
    const LutChannel ch = quantize_channel(d, 8, "x");
    CHECK(ch.scale == Approx(1.0 / 255.0));
    CHECK(ch.codes8[1] == 255);
    CHECK(ch.codes8[2] == 128);  // 127.5 rounds up
    CHECK(ch.codes8[3] == 0);
    CHECK(ch.codes8[4] == 0);
    CHECK(ch.codes8[5] == 64);  // 63.75
    const LutChannel zero = quantize_channel({0.0f, 0.0f}, 16, "z");
    CHECK(zero.scale == 0.0);
    CHECK_THROWS_AS(quantize_channel(d, 12, "bad"), Error);
}

TEST_CASE("encode_lut refuses content the format cannot hold", "[lut]") {
    LutContent c = make_content(4, 1, 8, 0);
    c.channels[0].codes8.pop_back();
    CHECK_THROWS_AS(encode_lut(c), Error);
    c = make_content(4, 1, 8, 0);
    c.channels[0].name = std::string("a\0b", 3);
    CHECK_THROWS_AS(encode_lut(c), Error);
    c = make_content(4, 1, 8, 0);
    c.channels[0].scale = -1.0;
    CHECK_THROWS_AS(encode_lut(c), Error);
    c = make_content(4, 1, 8, 0);
    c.channels.clear();
    CHECK_THROWS_AS(encode_lut(c), Error);
}

TEST_CASE("voxel_segment_length sums the chord's length in marked voxels", "[chords]") {
    Grid g;
    g.origin = {0.0, 0.0, 0.0};
    g.voxel_size = 0.5;
    g.dims = {8, 8, 8};
    // A block of marked voxels x in [2, 6), y, z in [2, 6): [1, 3)^3 in space.
    std::vector<uint8_t> bits(g.voxel_count(), 0);
    for (uint32_t z = 2; z < 6; ++z)
        for (uint32_t y = 2; y < 6; ++y)
            for (uint32_t x = 2; x < 6; ++x) bits[g.index(x, y, z)] = 1;
    CHECK(voxel_segment_length(g, bits, 1, {0.1, 2.1, 2.1}, {3.9, 2.1, 2.1}) == Approx(2.0));
    CHECK(voxel_segment_length(g, bits, 1, {3.9, 2.1, 2.1}, {0.1, 2.1, 2.1}) == Approx(2.0));
    // The space diagonal of the block through its corners (edges and vertices).
    CHECK(voxel_segment_length(g, bits, 1, {0.5, 0.5, 0.5}, {3.5, 3.5, 3.5}) == Approx(2.0 * std::sqrt(3.0)));
    // On a voxel face (y = 2.0, the boundary of the block): counted in the voxel above.
    CHECK(voxel_segment_length(g, bits, 1, {0.0, 2.0, 2.25}, {4.0, 2.0, 2.25}) == Approx(2.0));
    CHECK(voxel_segment_length(g, bits, 1, {1.2, 1.2, 1.2}, {1.2, 1.2, 1.2}) == 0.0);
    CHECK(voxel_segment_length(g, bits, 2, {0.1, 2.1, 2.1}, {3.9, 2.1, 2.1}) == 0.0);
}

TEST_CASE("voxel chords of the bottle: bounded by the chord, zero on the diagonal, same for any thread count", "[chords]") {
    CellsJob job;
    job.resolution = 20;
    const CellsResult r = run_to_cells(make_sample("bottle"), job);
    ChordsJob cj;
    const ChordTable t = voxel_chords(r.voxels, r.cells, cj);
    const uint32_t m = t.cell_count;
    REQUIRE(t.thickness.size() == 2);
    size_t over = 0;
    for (uint32_t j = 0; j < m; ++j) {
        CHECK(t.thickness[0][packed_index(j, j)] == 0.0f);
        for (uint32_t i = 0; i < j; ++i) {
            const double len = length(sub(r.cells.cells[i].point, r.cells.cells[j].point));
            const double sum = double(t.thickness[0][packed_index(i, j)]) + t.thickness[1][packed_index(i, j)];
            over += sum > len * (1 + 1e-6);  // glass and liquid never share a voxel
        }
    }
    CHECK(over == 0);
    cj.merge_media = true;
    const ChordTable merged = voxel_chords(r.voxels, r.cells, cj);
    size_t differ = 0;
    for (uint64_t k = 0; k < packed_count(m); ++k)
        differ += std::abs(merged.thickness[0][k] - (t.thickness[0][k] + t.thickness[1][k])) > 1e-5f;
    CHECK(differ == 0);
    for (size_t threads : {1, 2, 8}) {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
        cj.merge_media = false;
        CHECK(voxel_chords(r.voxels, r.cells, cj).thickness == t.thickness);
    }
    // And through the file: the table of the bottle survives encode/decode.
    const LutContent lut = make_lut(r.cells, Endpoints::surface, t, 16, {"glass", "liquid"});
    const std::vector<uint8_t> file = encode_lut(lut);
    Lut back;
    REQUIRE(lut_load(file.data(), file.size(), back) == LutResult::ok);
    require_same(lut, back);
    // Quantization: within half a code step of the float table.
    for (uint32_t ch = 0; ch < 2; ++ch)
        for (uint32_t j = 0; j < m; j += 7)
            for (uint32_t i = 0; i <= j; i += 5)
                CHECK(std::abs(back.thickness(i, j, ch) - t.thickness[ch][packed_index(i, j)]) <=
                      0.5 * back.scale(ch) * 1.0001 + 1e-7);
    for (uint32_t i = 0; i < m; ++i) CHECK(back.cell_of(back.cells()[i].point) == i);
}

namespace {

// The codes of every channel of a decoded table, in packed order.
std::vector<uint32_t> all_codes(const Lut& lut) {
    std::vector<uint32_t> out;
    for (uint32_t ch = 0; ch < lut.channel_count(); ++ch)
        for (uint64_t k = 0; k < packed_count(lut.cell_count()); ++k)
            out.push_back(lut.bits() == 8 ? static_cast<const uint8_t*>(lut.codes(ch))[k]
                                          : static_cast<const uint16_t*>(lut.codes(ch))[k]);
    return out;
}

// lut_detail::decode() with and without the AVX2 passes: the same result
// and, when accepted, the same codes. Returns the result.
LutResult decode_both_ways(const LutView& view, std::vector<uint32_t>* codes = nullptr) {
    Lut vector_lut, scalar_lut;
    const LutResult with = lut_detail::decode(view, vector_lut, {}, true);
    const LutResult without = lut_detail::decode(view, scalar_lut, {}, false);
    REQUIRE(with == without);
    if (with == LutResult::ok) {
        const std::vector<uint32_t> a = all_codes(vector_lut);
        REQUIRE(a == all_codes(scalar_lut));
        if (codes) *codes = a;
    }
    return with;
}

}  // namespace

TEST_CASE("prans32 and prans: the same codes on every decoder path, at every column length", "[lut]") {
#if LUCENT_LUT_AVX2
    if (!lut_detail::prans_cpu_has_avx2()) WARN("this CPU has no AVX2: only the scalar decoder runs");
#else
    WARN("built without the AVX2 decoder passes: only the scalar decoder runs");
#endif
    // Column lengths around the blocks of 8 and 32, escapes (noise), 8 and
    // 16 bits, lossless and near-lossless.
    for (uint32_t m : {1u, 7u, 31u, 32u, 33u, 40u, 64u, 65u, 97u, 300u})
        for (uint32_t bits : {8u, 16u})
            for (uint32_t noise : {0u, 2u, 200u})
                for (uint32_t delta : {0u, 2u}) {
                    CAPTURE(m, bits, noise, delta);
                    const LutContent c = make_content(m, 2, bits, noise, m + noise);
                    std::vector<uint32_t> codes[2];
                    size_t sizes[2];
                    int n = 0;
                    for (LutCodec codec : {LutCodec::prans, LutCodec::prans32}) {
                        const std::vector<uint8_t> file = encode_lut(c, codec, delta);
                        sizes[n] = file.size();
                        LutView view;
                        REQUIRE(lut_parse(file.data(), file.size(), view) == LutResult::ok);
                        CHECK(view.channels[0].codec == uint32_t(codec));
                        REQUIRE(decode_both_ways(view, &codes[n]) == LutResult::ok);
                        ++n;
                    }
                    // Both within delta of the content (near-lossless
                    // codes can differ: each codec keeps whichever
                    // predictor came out smaller, and the sizes differ).
                    uint32_t worst = 0;
                    for (int q = 0; q < 2; ++q) {
                        size_t at = 0;
                        for (const LutChannel& ch : c.channels)
                            for (size_t k = 0; k < ch.codes8.size() + ch.codes16.size(); ++k, ++at) {
                                const int64_t want = bits == 8 ? ch.codes8[k] : ch.codes16[k];
                                worst = std::max<uint32_t>(worst, uint32_t(std::llabs(int64_t(codes[q][at]) - want)));
                            }
                    }
                    CHECK(worst <= delta);
                    // 24 more states per channel (96 header bytes); each
                    // state's last two words move from the stream into the
                    // header, so the stream is up to 48 bytes shorter.
                    CHECK(sizes[1] + 2 * 48 + 16 >= sizes[0] + 2 * 96);
                    CHECK(sizes[1] <= sizes[0] + 2 * 96 + 16);
                }
}

TEST_CASE("corrupt codec data gives the same result with and without the AVX2 passes", "[lut]") {
    // The checksums are checked by lut_parse(); changing the parsed bytes
    // afterwards reaches the decoder. Only fields the decoder checks are
    // changed: frequencies, states, stream words and extra bits (the sizes
    // and the length fields are lut_parse()'s, which the view relies on).
    std::mt19937 rng(99);
    size_t accepted = 0, rejected = 0;
    for (LutCodec codec : {LutCodec::prans, LutCodec::prans32})
        for (uint32_t bits : {8u, 16u}) {
            const LutContent c = make_content(90, 1, bits, bits == 8 ? 20 : 3000, bits);
            const std::vector<uint8_t> file = encode_lut(c, codec);
            const uint32_t states = prans_state_count(uint32_t(codec));
            for (int trial = 0; trial < 300; ++trial) {
                std::vector<uint8_t> bytes = file;
                LutView view;
                REQUIRE(lut_parse(bytes.data(), bytes.size(), view) == LutResult::ok);
                uint8_t* data = const_cast<uint8_t*>(view.channels[0].data);
                const size_t header = prans_header_bytes(states);
                const size_t size = size_t(view.channels[0].data_bytes);
                for (int edit = 0; edit < 1 + trial % 3; ++edit) {
                    size_t at;
                    switch (rng() % 4) {
                        case 0: at = rng() % prans_freq_bytes; break;                      // frequencies
                        case 1: at = prans_freq_bytes + 16 + rng() % (4 * states); break;  // states
                        default: at = header + rng() % (size - header); break;             // stream, extra bits
                    }
                    data[at] = uint8_t(data[at] ^ (1u << (rng() % 8)));
                }
                CAPTURE(int(codec), bits, trial);
                (decode_both_ways(view) == LutResult::ok ? accepted : rejected) += 1;
            }
        }
    // Most changes break the stream; a few land on bits no decision reads.
    CHECK(rejected > accepted);
}

TEST_CASE("near-lossless prans: every code within the stated error, smaller, deterministic", "[lut]") {
    for (uint32_t bits : {8u, 16u}) {
        const LutContent c = make_content(180, 2, bits, bits == 8 ? 6 : 900);
        const size_t lossless = encode_lut(c).size();
        size_t last = lossless;
        for (uint32_t delta : {1u, 2u, 7u, 15u}) {
            CAPTURE(bits, delta);
            const std::vector<uint8_t> file = encode_lut(c, LutCodec::prans, delta);
            CHECK(encode_lut(c, LutCodec::prans, delta) == file);
            CHECK(file.size() < last);
            last = file.size();
            Lut lut;
            REQUIRE(lut_load(file.data(), file.size(), lut) == LutResult::ok);
            uint32_t worst = 0;
            for (uint32_t ch = 0; ch < 2; ++ch)
                for (uint32_t j = 0; j < 180; ++j)
                    for (uint32_t i = 0; i <= j; ++i) {
                        const uint64_t k = packed_index(i, j);
                        const int64_t want = bits == 8 ? c.channels[ch].codes8[k] : c.channels[ch].codes16[k];
                        worst = std::max<uint32_t>(worst, uint32_t(std::llabs(int64_t(lut.code(i, j, ch)) - want)));
                    }
            CHECK(worst <= delta);
            CHECK(worst > 0);  // it does trade accuracy
        }
    }
    const LutContent c = make_content(10, 1, 8, 0);
    CHECK_THROWS_AS(encode_lut(c, LutCodec::raw, 1), Error);
    CHECK_THROWS_AS(encode_lut(c, LutCodec::prans, 16), Error);
}

namespace {

// Thickness values for make_content()'s cells: the distance field of the
// codes there, in mesh units, with a fraction of a code of noise (so the
// nearest codes are not already the predicted ones), and the values a
// bake can hand over at the extremes (NaN, infinity, negatives, -0, tiny).
std::vector<float> smooth_thickness(const LutContent& c, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> noise(0.0f, 0.4f);
    const uint32_t m = uint32_t(c.cells.size());
    std::vector<float> d(packed_count(m));
    for (uint32_t j = 0; j < m; ++j)
        for (uint32_t i = 0; i <= j; ++i) {
            double s = 0.0;
            for (size_t a = 0; a < 3; ++a) s += std::pow(double(c.cells[i].voxel[a]) - c.cells[j].voxel[a], 2);
            d[packed_index(i, j)] = i == j ? 0.0f : float(std::sqrt(s) * 0.05) * (1.0f + 0.01f * noise(rng));
        }
    const float specials[] = {NAN, -1.0f, -0.0f, 1e-30f, 0.0f};
    for (size_t k = 0; k < 5; ++k) d[packed_index(uint32_t(k), uint32_t(m - 1 - k))] = specials[k];
    return d;
}

}  // namespace

TEST_CASE("quantize_channel_predictable: every code within the tolerance and the predicted one where it can be, lossless decode, any thread count",
          "[lut]") {
    // 1500 cells, 1.1 M entries: the columns run in the encoder's eight
    // blocks, in parallel.
    LutContent c = make_content(1500, 1, 8, 0, 5);
    const uint32_t m = uint32_t(c.cells.size());
    const std::vector<float> d = smooth_thickness(c, 3);
    for (uint32_t bits : {8u, 16u}) {
        const double max_code = double((1u << bits) - 1);
        const LutChannel nearest = quantize_channel(d, bits, "n");
        c.bits = bits;
        for (double tolerance : {0.5, 1.0, 2.5, 8.5}) {
            CAPTURE(bits, tolerance);
            const LutChannel ch = quantize_channel_predictable(d, bits, "p", c.cells, c.grid.voxel_size, tolerance);
            CHECK(ch.scale == nearest.scale);
            CHECK(ch.name == "p");
            auto code = [&](const LutChannel& x, size_t k) { return bits == 8 ? double(x.codes8[k]) : double(x.codes16[k]); };
            size_t outside = 0, moved = 0, diagonal = 0;
            for (size_t k = 0; k < d.size(); ++k) {
                const double v = d[k] > 0.0f ? std::min(max_code, double(d[k]) / ch.scale) : 0.0;
                outside += std::abs(code(ch, k) - v) > tolerance * (1.0 + 1e-12);
                moved += code(ch, k) != code(nearest, k);
            }
            for (uint32_t j = 0; j < m; ++j) diagonal += code(ch, packed_index(j, j)) != 0.0;
            CHECK(outside == 0);
            CHECK(diagonal == 0);
            if (tolerance == 0.5) CHECK(moved == 0);  // quantize_channel's codes, halves up
            else CHECK(moved > 0);
            // NaN and negatives read as 0, and stay within the tolerance of it.
            CHECK(code(ch, packed_index(0, m - 1)) <= tolerance);
            CHECK(code(ch, packed_index(1, m - 2)) <= tolerance);
            // The file is a lossless one of these codes.
            LutContent shaped = c;
            shaped.channels.assign(1, ch);
            const std::vector<uint8_t> file = encode_lut(shaped);
            Lut lut;
            REQUIRE(lut_load(file.data(), file.size(), lut) == LutResult::ok);
            require_same(shaped, lut);
            if (tolerance > 0.5) {
                // The codes follow the predictor the file uses: wherever its
                // prediction (SPEC.md 5.4.1-5.4.2 over the stored codes) is
                // within reach, the code is the prediction, but for the first
                // column of each of the encoder's blocks, which keeps the
                // nearest codes.
                const std::vector<uint8_t> data = prans_encode(shaped, 0);
                const lut_detail::PransParams prm = lut_detail::prans_params(data.data(), lut_codec_prans32);
                std::vector<std::array<int64_t, 3>> position(m);
                for (uint32_t i = 0; i < m; ++i)
                    for (size_t a = 0; a < 3; ++a)
                        position[i][a] = (int64_t(c.cells[i].voxel[a]) << 8) + (c.cells[i].offset[a] >> 8);
                std::vector<int32_t> prev(m + 1, 0), cur(m + 1, 0);
                uint64_t reach = 0, hit = 0;
                for (uint32_t j = 0; j < m; ++j) {
                    for (uint32_t i = 0; i <= j; ++i) {
                        const size_t k = packed_index(i, j);
                        const int32_t len = int32_t(
                            lut_detail::prans_length_code(position[i], position[j], prm.length_mul, prm.length_shift, uint32_t(max_code)));
                        const int32_t want = len - lut_detail::prans_predict(cur.data(), prev.data(), i, j);
                        const double v = d[k] > 0.0f ? std::min(max_code, double(d[k]) / ch.scale) : 0.0;
                        if (i < j && want >= std::ceil(v - tolerance) && want <= std::floor(v + tolerance)) {
                            ++reach;
                            hit += code(ch, k) == want;
                        }
                        cur[i] = len - int32_t(code(ch, k));
                    }
                    std::swap(prev, cur);
                }
                CHECK(double(hit) >= 0.99 * double(reach));
                // On this smooth table the prediction is mostly in reach and
                // the file smaller than the nearest codes' (not a guarantee:
                // on other tables a tolerance can cost a few bytes).
                if (bits == 8) {
                    CHECK(double(reach) >= 0.5 * double(d.size()));
                    LutContent plain = c;
                    plain.channels.assign(1, nearest);
                    CHECK(double(file.size()) <= (tolerance >= 2.5 ? 0.9 : 0.98) * double(encode_lut(plain).size()));
                }
            }
            // The same codes on one thread.
            tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
            const LutChannel serial = quantize_channel_predictable(d, bits, "p", c.cells, c.grid.voxel_size, tolerance);
            CHECK(serial.codes8 == ch.codes8);
            CHECK(serial.codes16 == ch.codes16);
        }
    }
    // An infinite thickness is the largest code, as quantize_channel has it.
    {
        std::vector<float> inf = d;
        inf[packed_index(3, m - 2)] = INFINITY;
        const LutChannel ch = quantize_channel_predictable(inf, 8, "i", c.cells, c.grid.voxel_size, 2.0);
        const LutChannel ref = quantize_channel(inf, 8, "i");
        CHECK(ch.scale == ref.scale);
        CHECK(ch.codes8[packed_index(3, m - 2)] >= 253);
    }
    // An all-zero table stays zero.
    const LutChannel zero = quantize_channel_predictable(std::vector<float>(d.size(), 0.0f), 8, "z", c.cells, c.grid.voxel_size, 3.0);
    CHECK(zero.scale == 0.0);
    CHECK(std::all_of(zero.codes8.begin(), zero.codes8.end(), [](uint8_t v) { return v == 0; }));
    // Usage errors: tolerances outside 0.5..255 or not a number, bits, sizes.
    for (double bad : {0.49, 0.0, -1.0, 255.5, double(NAN), double(INFINITY)})
        CHECK_THROWS_AS(quantize_channel_predictable(d, 8, "x", c.cells, c.grid.voxel_size, bad), Error);
    CHECK_THROWS_AS(quantize_channel_predictable(d, 12, "x", c.cells, c.grid.voxel_size, 1.0), Error);
    CHECK_THROWS_AS(quantize_channel_predictable(std::vector<float>(d.begin(), d.end() - 1), 8, "x", c.cells, c.grid.voxel_size, 1.0),
                    Error);
}

TEST_CASE("the decoder's length codes equal the integer definition at the format's extremes", "[lut][extremes]") {
    // prans_length_column() computes SPEC.md's length code in binary64
    // lanes (SSE2, AVX2 where the CPU has it, or scalar), exact only under
    // the limits on positions, mul and shift; prans_length_code() is the
    // definition in 64-bit integers. Cells at the grid's corners (voxel 0
    // and 65535, offsets 0 and 65535) and random ones; mul and shift at
    // their limits and between; 8- and 16-bit codes.
    std::mt19937 rng(20261217);
    const uint16_t corners[] = {0, 1, 65534, 65535};
    std::vector<uint8_t> cells;
    auto put16 = [&](uint16_t v) {
        cells.push_back(uint8_t(v & 0xFF));
        cells.push_back(uint8_t(v >> 8));
    };
    for (uint32_t c = 0; c < 67; ++c) {
        for (size_t a = 0; a < 3; ++a) put16(c < 16 ? corners[(c >> a) & 3] : uint16_t(rng()));
        for (size_t a = 0; a < 3; ++a) put16(c < 16 ? corners[(c + a) & 3] * uint16_t(c & 1) : uint16_t(rng()));
    }
    const uint32_t m = uint32_t(cells.size() / 12);
    std::vector<std::array<int64_t, 3>> pos(m);
    std::vector<double> x(m), y(m), z(m);
    for (uint32_t i = 0; i < m; ++i) {
        pos[i] = lut_detail::prans_position(cells.data() + 12 * i);
        x[i] = double(pos[i][0]);
        y[i] = double(pos[i][1]);
        z[i] = double(pos[i][2]);
    }
    // The farthest corners are 2^24 sqrt(3) apart in positions: codes from
    // 0 to saturated for every mul and shift below.
    const uint32_t muls[] = {1u, 3u, 1000003u, prans_max_length_mul, uint32_t(rng()) & prans_max_length_mul};
    const uint32_t shifts[] = {1u, 12u, 25u, 33u, 40u, 51u, prans_max_length_shift};
    // The AVX2 pass only where the CPU has it (it is not asked inside).
#if LUCENT_LUT_AVX2
    const bool paths[] = {false, lut_detail::prans_cpu_has_avx2()};
    if (!paths[1]) WARN("this CPU has no AVX2: only the SSE2 and scalar paths run");
#else
    const bool paths[] = {false, false};
    WARN("built without the AVX2 decoder passes: only the SSE2 and scalar paths run");
#endif
    size_t compared = 0, saturated = 0, zero = 0;
    for (uint32_t mul : muls)
        for (uint32_t shift : shifts)
            for (uint32_t bits : {8u, 16u})
                for (bool avx2 : paths) {
                    CAPTURE(mul, shift, bits, avx2);
                    const uint32_t max_code = (1u << bits) - 1;
                    std::vector<int32_t> len(m);
                    for (uint32_t j = 0; j < m; ++j) {
                        const lut_detail::PransLengthColumn column(x.data(), y.data(), z.data(), j, mul, shift, max_code);
                        lut_detail::prans_length_column(column, j, len.data(), avx2);
                        for (uint32_t i = 0; i <= j; ++i) {
                            const uint32_t want = lut_detail::prans_length_code(pos[i], pos[j], mul, shift, max_code);
                            if (uint32_t(len[i]) != want) FAIL("chord " << i << "-" << j << ": " << len[i] << " != " << want);
                            ++compared;
                            saturated += want == max_code;
                            zero += want == 0;
                        }
                    }
                }
    // Both ends of the code range were reached, and the middle.
    CHECK(saturated > 0);
    CHECK(zero > 0);
    CHECK(compared - saturated - zero > compared / 8);
}

TEST_CASE("a large lossless channel round-trips and encodes to the same bytes on 1 and all threads", "[lut]") {
    // 1500 cells, 1.1 M entries: past 2^20 entries the encoder's first pass
    // runs in blocks of columns in parallel, whose counts and extra bits
    // (noise gives escape tokens) are joined in order.
    for (uint32_t bits : {8u, 16u}) {
        CAPTURE(bits);
        const LutContent c = make_content(1500, 1, bits, bits == 8 ? 40 : 3000, 11);
        std::vector<uint8_t> serial;
        {
            tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
            serial = encode_lut(c, LutCodec::prans32, 0);
        }
        const std::vector<uint8_t> parallel = encode_lut(c, LutCodec::prans32, 0);
        CHECK(serial == parallel);
        LutView view;
        REQUIRE(lut_parse(parallel.data(), parallel.size(), view) == LutResult::ok);
        std::vector<uint32_t> codes;
        REQUIRE(decode_both_ways(view, &codes) == LutResult::ok);
        const LutChannel& ch = c.channels[0];
        REQUIRE(codes.size() == ch.codes8.size() + ch.codes16.size());
        size_t wrong = 0;
        for (size_t k = 0; k < codes.size(); ++k) wrong += codes[k] != (bits == 8 ? ch.codes8[k] : ch.codes16[k]);
        CHECK(wrong == 0);
    }
}
