// LUT codec: size and decode speed of lucent's PRANS32 codec (the default;
// also its scalar decoder, and codec 1, PRANS with 8 states) against general
// compressors on the same packed bytes, in the same run:
//   zstd -19            (libzstd, ZSTD_compress level 19, single thread)
//   libdeflate level 12 (raw DEFLATE, libdeflate's strongest level)
// Sizes are bits per stored value (packed upper triangle, diagonal included).
// Decode speed is decoded bytes per second on one thread (16-bit codes are
// 2 bytes), median of runs:
// lucent's is lut_load() of the whole file (the runtime's own path, AVX2
// where the CPU has it; "scalar" rows keep the decoder off its AVX2 passes);
// the others decompress the packed bytes.
//
// Tables:
//   cube-cavity  analytic: chord length minus its overlap with the cavity
//                sphere (r = 0.3), between the cells' surface points;
//   torus, bottle  the exact engine (exact_chords(), what `lucent bake`
//                writes by default) over the real cells; the bottle both as
//                one medium (the paper's) and as two channels (glass,
//                liquid), and at 16 bits;
//   cube-cavity at N = 60, which gives M near 20000, analytic (an exact bake
//                of its 204 M chords would add about a minute at the torus
//                bake's 3.45 M pairs/s, bench_chords 2026-12-17).
// Until 2026-12-17 the torus and the bottle were voxel-engine tables, from
// before the exact engine; issue 4's earlier figures are on those.
// The paper's dense 8-bit bottle table at 56^3 is 17.5 MB; the goal is at
// most 1/16 of it (1.09 MB) for the bottle at 56.
// Each 8-bit table up to 60 M values also gets rows at code tolerances 1,
// 1.5, 2.5 and 8.5 (quantize_channel_predictable, `bake --code-tolerance`):
// the file, its decode speed, and its codes' largest and mean error against
// the float table, to set beside near-lossless +-1, +-2 and +-8.
//
// Usage: bench_lut [samples-dir] [runs] [--quick] [--no-baselines] [--write DIR]
//   --quick: no M ~ 20000 table; --no-baselines: lucent only; --write: keep the .tlut files
#include "lucent/baker/chords.hpp"
#include "lucent/baker/load.hpp"
#include "lucent/baker/lut.hpp"
#include "lucent/baker/pipeline.hpp"
#include "lucent/baker/vec3.hpp"
#include "lucent/lut.hpp"
#include "lucent/packed.hpp"

#include "bench_util.hpp"

#include <libdeflate.h>
#include <zstd.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

using lucent::bench::median;
using lucent::bench::peak_rss_mib;

// Median seconds of lut_parse() + the decoder over runs (lut_load() when
// avx2; the decoder kept off its AVX2 passes otherwise); 0 when a decode
// fails or its codes differ from the table's.
double decode_seconds(const std::vector<uint8_t>& file, const lucent::LutContent& want, int runs, bool avx2) {
    std::vector<double> times;
    for (int k = 0; k < runs; ++k) {
        lucent::Lut lut;
        const auto t0 = Clock::now();
        lucent::LutView view;
        lucent::LutResult r = lucent::lut_parse(file.data(), file.size(), view);
        if (r == lucent::LutResult::ok) r = lucent::lut_detail::decode(view, lut, {}, avx2);
        times.push_back(seconds_since(t0));
        if (r != lucent::LutResult::ok) return 0.0;
        if (k == 0)
            for (size_t c = 0; c < want.channels.size(); ++c)
                if (want.bits == 8 ? std::memcmp(lut.codes(uint32_t(c)), want.channels[c].codes8.data(), want.channels[c].codes8.size()) != 0
                                   : std::memcmp(lut.codes(uint32_t(c)), want.channels[c].codes16.data(),
                                                 want.channels[c].codes16.size() * 2) != 0)
                    return 0.0;
    }
    return median(times);
}

// Length of [p, q] inside the sphere |x| < r.
double sphere_overlap(const lucent::Vec3& p, const lucent::Vec3& q, double r) {
    const lucent::Vec3 d = lucent::sub(q, p);
    const double a = lucent::dot(d, d);
    if (a == 0.0) return 0.0;
    const double b = lucent::dot(p, d), c = lucent::dot(p, p) - r * r;
    const double disc = b * b - a * c;
    if (disc <= 0.0) return 0.0;
    const double s = std::sqrt(disc);
    const double t0 = std::max(0.0, (-b - s) / a), t1 = std::min(1.0, (-b + s) / a);
    return t1 > t0 ? (t1 - t0) * std::sqrt(a) : 0.0;
}

// The table quantized by quantize_channel_predictable() at one code
// tolerance: its file, and its codes' error against the float table, in
// code steps (measured where the floats still exist).
struct ToleranceRow {
    double tolerance = 0.0;
    std::vector<uint8_t> file;
    double max_error = 0.0, mean_error = 0.0;
    bool round_trip = false;  // the file decodes to the codes it was made from
};

struct Table {
    std::string name;
    lucent::LutContent lut;
    std::vector<ToleranceRow> tolerances;
};

// 8-bit tables up to 60 M values (the M = 20186 one is left out: three more
// copies of its codes would need 0.6 GB).
std::vector<ToleranceRow> tolerance_rows(const lucent::CellsResult& r, const lucent::ChordTable& t, uint32_t bits,
                                         const std::vector<std::string>& names) {
    std::vector<ToleranceRow> rows;
    if (bits != 8 || lucent::packed_count(uint32_t(r.cells.cells.size())) * t.thickness.size() > 60000000) return rows;
    for (double tolerance : {1.0, 1.5, 2.5, 8.5}) {
        const lucent::LutContent lut = lucent::make_lut(r.cells, lucent::Endpoints::surface, t, bits, names, tolerance);
        ToleranceRow row;
        row.tolerance = tolerance;
        row.file = lucent::encode_lut(lut);
        uint64_t n = 0;
        double sum = 0.0;
        for (size_t c = 0; c < lut.channels.size(); ++c)
            for (size_t k = 0; k < t.thickness[c].size(); ++k) {
                const float d = t.thickness[c][k];
                const double v = d > 0.0f && lut.channels[c].scale > 0.0 ? std::min(255.0, d / lut.channels[c].scale) : 0.0;
                const double e = std::fabs(lut.channels[c].codes8[k] - v);
                row.max_error = std::max(row.max_error, e);
                sum += e;
                ++n;
            }
        row.mean_error = n ? sum / double(n) : 0.0;
        lucent::Lut back;
        row.round_trip = lucent::lut_load(row.file.data(), row.file.size(), back) == lucent::LutResult::ok;
        for (size_t c = 0; c < lut.channels.size() && row.round_trip; ++c)
            row.round_trip = std::memcmp(back.codes(uint32_t(c)), lut.channels[c].codes8.data(), lut.channels[c].codes8.size()) == 0;
        rows.push_back(std::move(row));
    }
    return rows;
}

lucent::CellsResult cells_of(const std::string& path, uint32_t n) {
    lucent::CellsJob job;
    job.resolution = n;
    return lucent::run_to_cells(lucent::load_scene(path), job);
}

Table analytic_cube(const std::string& samples, uint32_t n) {
    const lucent::CellsResult r = cells_of(samples + "/cube-cavity.glb", n);
    const auto& cells = r.cells.cells;
    const uint32_t m = uint32_t(cells.size());
    lucent::ChordTable t;
    t.cell_count = m;
    t.thickness.assign(1, std::vector<float>(lucent::packed_count(m)));
    tbb::parallel_for(uint32_t(0), m, [&](uint32_t j) {
        for (uint32_t i = 0; i <= j; ++i) {
            const lucent::Vec3& p = cells[i].point;
            const lucent::Vec3& q = cells[j].point;
            t.thickness[0][lucent::packed_index(i, j)] =
                float(lucent::length(lucent::sub(q, p)) - sphere_overlap(p, q, 0.3));
        }
    });
    Table out{"cube-cavity N=" + std::to_string(n) + " analytic", {}, {}};
    out.lut = lucent::make_lut(r.cells, lucent::Endpoints::surface, t, 8, {"cube-material"});
    out.tolerances = tolerance_rows(r, t, 8, {"cube-material"});
    return out;
}

std::vector<Table> exact_tables(const std::string& path, const std::string& label, uint32_t n, bool with_16_bits) {
    const lucent::CellsResult r = cells_of(path, n);
    std::vector<Table> out;
    std::vector<std::string> names;
    for (const lucent::Solid& s : r.solids) names.push_back(s.name);
    for (bool merge : {true, false}) {
        if (!merge && r.solids.size() < 2) continue;
        lucent::ChordsJob job;
        job.merge_media = merge;
        const lucent::ChordTable t = lucent::exact_chords(r.solid_ptrs, r.cells, job);
        for (uint32_t bits : {8u, 16u}) {
            if (bits == 16 && !(merge && with_16_bits)) continue;
            Table tab{label + " N=" + std::to_string(n) + " exact" + (merge ? "" : " 2 media") + (bits == 16 ? " 16-bit" : ""), {}, {}};
            const std::vector<std::string> channel_names = merge ? std::vector<std::string>{"all"} : names;
            tab.lut = lucent::make_lut(r.cells, lucent::Endpoints::surface, t, bits, channel_names);
            tab.tolerances = tolerance_rows(r, t, bits, channel_names);
            out.push_back(std::move(tab));
        }
    }
    return out;
}

// The packed codes as stored by the RAW codec (16-bit little-endian).
std::vector<uint8_t> packed_bytes(const lucent::LutContent& lut, size_t c) {
    if (lut.bits == 8) return lut.channels[c].codes8;
    std::vector<uint8_t> out;
    out.reserve(lut.channels[c].codes16.size() * 2);
    for (uint16_t v : lut.channels[c].codes16) {
        out.push_back(uint8_t(v));
        out.push_back(uint8_t(v >> 8));
    }
    return out;
}

bool g_baselines = true;
std::string g_write_dir;  // --write DIR: keep each table's .tlut there

void run(const Table& t, int runs) {
    const uint32_t m = uint32_t(t.lut.cells.size());
    const uint64_t values = lucent::packed_count(m) * t.lut.channels.size();
    const double raw_bytes = double(values) * (t.lut.bits / 8);

    auto t0 = Clock::now();
    const std::vector<uint8_t> file = lucent::encode_lut(t.lut);
    const double encode_s = seconds_since(t0);
    if (!g_write_dir.empty()) {
        std::string name = t.name;
        for (char& ch : name)
            if (ch == ' ' || ch == '=') ch = '_';
        if (FILE* f = std::fopen((g_write_dir + "/" + name + ".tlut").c_str(), "wb")) {
            std::fwrite(file.data(), 1, file.size(), f);
            std::fclose(f);
        }
    }
    uint64_t channel_bytes = 0;
    {
        lucent::LutView view;
        lucent::lut_parse(file.data(), file.size(), view);
        for (const auto& ch : view.channels) channel_bytes += ch.section_bytes;
    }
    const double decode_s = decode_seconds(file, t.lut, runs, true);
    bool same = decode_s > 0;

    // General compressors, channel by channel on the packed bytes.
    uint64_t zbytes = 0, dbytes = 0;
    double zenc = 0, denc = 0;
    std::vector<double> zdec(size_t(runs), 0.0), ddec(size_t(runs), 0.0);
    libdeflate_compressor* dc = libdeflate_alloc_compressor(12);
    libdeflate_decompressor* dd = libdeflate_alloc_decompressor();
    for (size_t c = 0; c < t.lut.channels.size() && g_baselines; ++c) {
        const std::vector<uint8_t> raw = packed_bytes(t.lut, c);
        std::vector<uint8_t> z(ZSTD_compressBound(raw.size())), back(raw.size());
        t0 = Clock::now();
        const size_t zn = ZSTD_compress(z.data(), z.size(), raw.data(), raw.size(), 19);
        zenc += seconds_since(t0);
        zbytes += zn;
        std::vector<uint8_t> d(libdeflate_deflate_compress_bound(dc, raw.size()));
        t0 = Clock::now();
        const size_t dn = libdeflate_deflate_compress(dc, raw.data(), raw.size(), d.data(), d.size());
        denc += seconds_since(t0);
        dbytes += dn;
        for (int k = 0; k < runs; ++k) {
            t0 = Clock::now();
            const size_t got = ZSTD_decompress(back.data(), back.size(), z.data(), zn);
            zdec[size_t(k)] += seconds_since(t0);
            same = same && got == raw.size() && back == raw;
            t0 = Clock::now();
            size_t out_n = 0;
            libdeflate_deflate_decompress(dd, d.data(), dn, back.data(), back.size(), &out_n);
            ddec[size_t(k)] += seconds_since(t0);
            same = same && out_n == raw.size() && back == raw;
        }
    }
    libdeflate_free_compressor(dc);
    libdeflate_free_decompressor(dd);
    // Channels together against apart: zstd -19 over the channels
    // interleaved value by value (what one RGBA texel holds) against the
    // channels one after another, to show what a joint codec could gain.
    uint64_t z_interleaved = 0, z_concatenated = 0;
    if (g_baselines && t.lut.channels.size() > 1) {
        std::vector<std::vector<uint8_t>> raws;
        for (size_t c = 0; c < t.lut.channels.size(); ++c) raws.push_back(packed_bytes(t.lut, c));
        const size_t unit = t.lut.bits / 8, n = raws[0].size() / unit;
        std::vector<uint8_t> inter, concat;
        inter.reserve(raws[0].size() * raws.size());
        for (size_t k = 0; k < n; ++k)
            for (const auto& r : raws) inter.insert(inter.end(), r.begin() + long(k * unit), r.begin() + long((k + 1) * unit));
        for (const auto& r : raws) concat.insert(concat.end(), r.begin(), r.end());
        std::vector<uint8_t> z(ZSTD_compressBound(inter.size()));
        z_interleaved = ZSTD_compress(z.data(), z.size(), inter.data(), inter.size(), 19);
        z_concatenated = ZSTD_compress(z.data(), z.size(), concat.data(), concat.size(), 19);
    }

    const double bpv = 8.0 * double(channel_bytes) / double(values);
    const double zbpv = 8.0 * double(zbytes) / double(values);
    const double dbpv = 8.0 * double(dbytes) / double(values);
    const double mbs = same ? raw_bytes / decode_s / 1e6 : 0.0;
    std::printf("%s\n  M = %u, %u channel(s), %u bits, %.1f M values, raw %.2f MB, file %.3f MB (%.1f%% cells and headers)%s\n",
                t.name.c_str(), m, unsigned(t.lut.channels.size()), t.lut.bits, double(values) / 1e6, raw_bytes / 1e6,
                double(file.size()) / 1e6, 100.0 * double(file.size() - channel_bytes) / double(file.size()),
                same ? "" : "  ROUND TRIP FAILED");
    std::printf("  %-20s %8s %10s %10s %12s\n", "codec", "bits/val", "MB", "encode s", "decode MB/s");
    std::printf("  %-20s %8.3f %10.3f %10.2f %12.0f\n", "lucent prans32", bpv, channel_bytes / 1e6, encode_s, mbs);
    {
        // The same file on the decoder's scalar path (a CPU without AVX2),
        // and codec 1 (8 states), the format's first PRANS, both ways.
        const double scalar_s = decode_seconds(file, t.lut, runs, false);
        t0 = Clock::now();
        const std::vector<uint8_t> file8 = lucent::encode_lut(t.lut, lucent::LutCodec::prans);
        const double encode8_s = seconds_since(t0);
        const double s8 = decode_seconds(file8, t.lut, runs, true), s8_scalar = decode_seconds(file8, t.lut, runs, false);
        same = same && scalar_s > 0 && s8 > 0 && s8_scalar > 0;
        const double bpv8 = bpv + 8.0 * (double(file8.size()) - double(file.size())) / double(values);
        std::printf("  %-20s %8s %10s %10s %12.0f\n", "  prans32 scalar", "", "", "", scalar_s > 0 ? raw_bytes / scalar_s / 1e6 : 0.0);
        std::printf("  %-20s %8.3f %10.3f %10.2f %12.0f\n", "lucent prans (8)", bpv8, bpv8 * double(values) / 8e6, encode8_s,
                    s8 > 0 ? raw_bytes / s8 / 1e6 : 0.0);
        std::printf("  %-20s %8s %10s %10s %12.0f\n", "  prans (8) scalar", "", "", "", s8_scalar > 0 ? raw_bytes / s8_scalar / 1e6 : 0.0);
    }
    std::printf("  %-20s %8.3f %10.3f %10.2f %12.0f\n", "zstd -19", zbpv, zbytes / 1e6, zenc,
                raw_bytes / median(zdec) / 1e6);
    std::printf("  %-20s %8.3f %10.3f %10.2f %12.0f\n", "libdeflate 12", dbpv, dbytes / 1e6, denc,
                raw_bytes / median(ddec) / 1e6);
    // Near-lossless (decoded codes within delta of the table, so within
    // delta + 1/2 of the thickness: delta 1, 2 and 8 against the code
    // tolerances 1.5, 2.5 and 8.5 below).
    for (uint32_t delta : {1u, 2u, 8u}) {
        const std::vector<uint8_t> nl = lucent::encode_lut(t.lut, lucent::LutCodec::prans32, delta);
        std::vector<double> nd;
        uint32_t worst = 0;
        for (int k = 0; k < runs; ++k) {
            lucent::Lut lut;
            t0 = Clock::now();
            if (lucent::lut_load(nl.data(), nl.size(), lut) != lucent::LutResult::ok) break;
            nd.push_back(seconds_since(t0));
            if (k == 0)
                for (size_t c = 0; c < t.lut.channels.size(); ++c)
                    for (uint64_t q = 0; q < lucent::packed_count(m); ++q) {
                        const int64_t want = t.lut.bits == 8 ? t.lut.channels[c].codes8[q] : t.lut.channels[c].codes16[q];
                        const int64_t got = t.lut.bits == 8 ? static_cast<const uint8_t*>(lut.codes(uint32_t(c)))[q]
                                                            : static_cast<const uint16_t*>(lut.codes(uint32_t(c)))[q];
                        worst = std::max<uint32_t>(worst, uint32_t(std::llabs(got - want)));
                    }
        }
        std::printf("  %-20s %8.3f %10.3f %10s %12.0f   (file %.3f MB, max code error %u)\n",
                    ("near-lossless +-" + std::to_string(delta)).c_str(), 8.0 * double(nl.size()) / double(values),
                    double(nl.size()) / 1e6, "", raw_bytes / median(nd) / 1e6, double(nl.size()) / 1e6, worst);
    }
    // The code tolerance (quantize_channel_predictable): lossless files of
    // codes within the tolerance of the thickness, the one the predictor
    // expects; decoded by the lossless path.
    for (const ToleranceRow& row : t.tolerances) {
        std::vector<double> nd;
        for (int k = 0; k < runs && row.round_trip; ++k) {
            lucent::Lut lut;
            t0 = Clock::now();
            if (lucent::lut_load(row.file.data(), row.file.size(), lut) != lucent::LutResult::ok) break;
            nd.push_back(seconds_since(t0));
        }
        char label[48];
        std::snprintf(label, sizeof label, "code tolerance %.1f", row.tolerance);
        std::printf("  %-20s %8.3f %10.3f %10s %12.0f   (max code error %.3f, mean %.3f%s)\n", label,
                    8.0 * double(row.file.size()) / double(values), double(row.file.size()) / 1e6, "",
                    nd.empty() ? 0.0 : raw_bytes / median(nd) / 1e6, row.max_error, row.mean_error,
                    row.round_trip ? "" : "; ROUND TRIP FAILED");
    }
    if (z_interleaved)
        std::printf("  channels together vs apart (zstd -19): interleaved %.3f MB, one after another %.3f MB, each alone %.3f MB; "
                    "lucent prans, each alone: %.3f MB\n",
                    z_interleaved / 1e6, z_concatenated / 1e6, zbytes / 1e6, channel_bytes / 1e6);
    std::printf("  ratios: size lucent/zstd-19 %.3f, lucent/libdeflate-12 %.3f; decode speed lucent/zstd %.2f\n",
                bpv / zbpv, bpv / dbpv, same ? median(zdec) / decode_s : 0.0);
    std::printf("  peak RSS so far %.0f MiB\n", peak_rss_mib());
    std::fflush(stdout);
}

}  // namespace

static int run_bench(int argc, char** argv) {
    std::string samples = "samples";
    int runs = 3;
    bool quick = false;
    int positional = 0;
    for (int a = 1; a < argc; ++a) {
        if (std::strcmp(argv[a], "--quick") == 0) quick = true;
        else if (std::strcmp(argv[a], "--no-baselines") == 0) g_baselines = false;
        else if (std::strcmp(argv[a], "--write") == 0 && a + 1 < argc) g_write_dir = argv[++a];
        else if (positional++ == 0) samples = argv[a];
        else runs = std::max(1, std::atoi(argv[a]));
    }
    // An exception reaches bench_main(): "bench_lut: message", exit 1.
    run(analytic_cube(samples, 25), runs);
    for (const Table& t : exact_tables(samples + "/torus.glb", "torus", 60, false)) run(t, runs);
    for (const Table& t : exact_tables(samples + "/bottle.glb", "bottle", 56, true)) run(t, runs);
    std::printf("paper: the bottle's dense 8-bit table at 56^3 is 17.5 MB; the goal is 1/16 of it, 1.094 MB\n");
    if (!quick) run(analytic_cube(samples, 60), runs);  // M near 20000
    return 0;
}

int main(int argc, char** argv) {
    return lucent::bench::bench_main(argc, argv, "bench_lut",
                                     "[--quick] [--no-baselines] [--write DIR] [SAMPLES_DIR=samples] [RUNS=3]",
                                     [&] { return run_bench(argc, argv); });
}
