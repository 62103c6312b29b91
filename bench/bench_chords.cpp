// Chords: pairs per second of lucent's exact engine against two baselines
// measured on the same chords in the same run, on one thread:
//   reference  lucent's CGAL reference engine (ReferenceChordTracer: an AABB
//              tree's all_intersections plus Side_of_triangle_mesh);
//   embree     a plain Embree 3 loop: rtcIntersect1 per chord with an
//              intersection filter that records every hit and rejects it,
//              then the hits sorted and swept by their facing. Not exact (an
//              edge hit can come back twice or not at all); it is the speed
//              of the obvious fast loop.
// The chords are whole columns of the table (all chords (i, j), i < j, from
// cell j; a sixteenth of the columns: 32 consecutive ones of every 512), so
// each engine gets the fans a bake has; lucent traces them as its bake
// does, a block of 32 columns at a time (ChordTracer::columns()), Embree
// fan by fan. The reference runs on every k-th of them, about 3000 (it is
// slow).
// Then the bake of each sample end to end (cells, exact chords on all
// threads, LUT encode) with its peak RSS, and the goal: the bottle at 56 in
// under 3 s. Last, the voxel engine (--thickness voxel) on each whole table
// against a plain per-voxel DDA on the same chords, both on all threads.
//
// Usage: bench_chords [samples-dir] [runs]
#include "lucent/baker/chords.hpp"
#include "lucent/baker/load.hpp"
#include "lucent/baker/lut.hpp"
#include "lucent/baker/pipeline.hpp"
#include "lucent/baker/vec3.hpp"
#include "lucent/packed.hpp"

#include "bench_util.hpp"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
using lucent::bench::median;
using lucent::bench::peak_rss_mib;
using lucent::Vec3;

struct Hit {
    float t;
    int sign;  // +1 leaving (facing along the ray), -1 entering
    unsigned medium;
};

struct HitContext {
    RTCIntersectContext context;  // first: Embree passes a pointer to it
    std::vector<Hit>* hits;
    const Vec3* dir;
};

void record_hit(const RTCFilterFunctionNArguments* args) {
    const HitContext* ctx = reinterpret_cast<const HitContext*>(args->context);
    const float t = RTCRayN_tfar(args->ray, args->N, 0);
    const float nx = RTCHitN_Ng_x(args->hit, args->N, 0), ny = RTCHitN_Ng_y(args->hit, args->N, 0),
                nz = RTCHitN_Ng_z(args->hit, args->N, 0);
    const double facing = nx * (*ctx->dir)[0] + ny * (*ctx->dir)[1] + nz * (*ctx->dir)[2];
    ctx->hits->push_back(Hit{t, facing > 0 ? 1 : -1, RTCHitN_geomID(args->hit, args->N, 0)});
    args->valid[0] = 0;  // reject: keep looking for the next hit
}

// Embree's scene: one geometry per medium.
struct EmbreeScene {
    RTCDevice device = nullptr;
    RTCScene scene = nullptr;
    size_t media = 0;
    explicit EmbreeScene(const std::vector<const lucent::Solid*>& solids) {
        device = rtcNewDevice("threads=1");
        scene = rtcNewScene(device);
        media = solids.size();
        for (const lucent::Solid* s : solids) {
            RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
            float* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                                   3 * sizeof(float), s->points.size()));
            for (size_t k = 0; k < s->points.size(); ++k)
                for (size_t a = 0; a < 3; ++a) v[3 * k + a] = float(s->points[k][a]);
            unsigned* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
                g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), s->triangles.size()));
            for (size_t k = 0; k < s->triangles.size(); ++k)
                for (size_t a = 0; a < 3; ++a) idx[3 * k + a] = s->triangles[k][a];
            rtcSetGeometryIntersectFilterFunction(g, record_hit);
            rtcCommitGeometry(g);
            rtcAttachGeometry(scene, g);
            rtcReleaseGeometry(g);
        }
        rtcCommitScene(scene);
    }
    ~EmbreeScene() {
        rtcReleaseScene(scene);
        rtcReleaseDevice(device);
    }
    // All hits of the segment p -> p + d (t in [0, 1]).
    void hits(const Vec3& p, const Vec3& d, std::vector<Hit>& out) const {
        out.clear();
        HitContext ctx;
        rtcInitIntersectContext(&ctx.context);
        ctx.hits = &out;
        ctx.dir = &d;
        RTCRayHit rh{};
        rh.ray.org_x = float(p[0]);
        rh.ray.org_y = float(p[1]);
        rh.ray.org_z = float(p[2]);
        rh.ray.dir_x = float(d[0]);
        rh.ray.dir_y = float(d[1]);
        rh.ray.dir_z = float(d[2]);
        rh.ray.tnear = 0.0f;
        rh.ray.tfar = 1.0f;
        rh.ray.mask = ~0u;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(scene, &ctx.context, &rh);
    }
    // The loop a bake would run: per fan, the winding at the origin from one
    // ray up and out, then each chord's hits sorted and swept.
    void fan(const Vec3& o, const Vec3* targets, size_t count, double top, double* out, std::vector<Hit>& h) const {
        std::vector<int> start(media, 0), w(media, 0);
        hits(o, {0.0, 0.0, top - o[2]}, h);
        for (const Hit& x : h) start[x.medium] -= -x.sign;
        for (size_t k = 0; k < count; ++k) {
            const Vec3 d = lucent::sub(targets[k], o);
            hits(o, d, h);
            std::sort(h.begin(), h.end(), [](const Hit& a, const Hit& b) { return a.t < b.t; });
            w = start;
            double prev = 0.0;
            const double len = lucent::length(d);
            for (size_t m = 0; m < media; ++m) out[k * media + m] = 0.0;
            for (const Hit& x : h) {
                for (size_t m = 0; m < media; ++m)
                    if (w[m] != 0) out[k * media + m] += (x.t - prev) * len;
                w[x.medium] -= x.sign;
                prev = x.t;
            }
            for (size_t m = 0; m < media; ++m)
                if (w[m] != 0) out[k * media + m] += (1.0 - prev) * len;
        }
    }
};

// The voxel engine's baseline: the obvious 3D DDA (Amanatides & Woo), one
// voxel at a time, adding each inside voxel's piece of the chord.
void plain_dda(const lucent::Grid& grid, const std::vector<uint8_t>& bits, const Vec3& p, const Vec3& q, size_t media,
               double* sums) {
    const double total = lucent::length(lucent::sub(q, p));
    if (!(total > 0.0)) return;
    double start[3], dir[3], t_max[3], t_delta[3];
    int64_t cell[3], step[3];
    for (int a = 0; a < 3; ++a) {
        start[a] = (p[a] - grid.origin[a]) / grid.voxel_size;
        dir[a] = (q[a] - grid.origin[a]) / grid.voxel_size - start[a];
        cell[a] = std::clamp<int64_t>(int64_t(std::floor(start[a])), 0, int64_t(grid.dims[a]) - 1);
        step[a] = dir[a] > 0.0 ? 1 : dir[a] < 0.0 ? -1 : 0;
        t_delta[a] = step[a] != 0 ? 1.0 / std::fabs(dir[a]) : INFINITY;
        t_max[a] = step[a] > 0 ? (double(cell[a] + 1) - start[a]) / dir[a]
                   : step[a] < 0 ? (double(cell[a]) - start[a]) / dir[a]
                                 : INFINITY;
    }
    double t = 0.0;
    while (t < 1.0) {
        const int a = (t_max[0] <= t_max[1]) ? (t_max[0] <= t_max[2] ? 0 : 2) : (t_max[1] <= t_max[2] ? 1 : 2);
        const double t_next = std::min(t_max[a], 1.0);
        const uint8_t b = bits[grid.index(uint32_t(cell[0]), uint32_t(cell[1]), uint32_t(cell[2]))];
        for (size_t m = 0; m < media; ++m)
            if (b & (1u << m)) sums[m] += (t_next - t) * total;
        t = t_next;
        cell[a] += step[a];
        if (cell[a] < 0 || cell[a] >= int64_t(grid.dims[a])) break;
        t_max[a] += t_delta[a];
    }
}

struct Scene {
    const char* name;
    uint32_t resolution;
};

}  // namespace

static int run_bench(int argc, char** argv) {
    const std::string dir = argc > 1 ? argv[1] : "samples";
    const int runs = argc > 2 ? std::max(1, std::atoi(argv[2])) : 3;
    const Scene scenes[] = {{"cube-cavity", 25}, {"torus", 60}, {"bottle", 56}};
    std::printf("bench_chords: one thread unless stated; median of %d runs; chords = 32 of every 512 columns of the table\n",
                runs);
    std::printf("%-12s %4s %6s %9s | %9s %9s %9s | %7s %7s\n", "scene", "N", "M", "chords", "lucent/s", "embree/s",
                "cgal/s", "x embree", "x cgal");
    std::vector<std::string> bake_lines, voxel_lines;
    for (const Scene& sc : scenes) {
        const lucent::Scene scene = lucent::load_scene(dir + "/" + sc.name + ".glb");
        lucent::CellsJob job;
        job.resolution = sc.resolution;
        const lucent::CellsResult r = lucent::run_to_cells(scene, job);
        const auto& cells = r.cells.cells;
        const uint32_t m = uint32_t(cells.size());
        std::vector<Vec3> points(m);
        for (uint32_t i = 0; i < m; ++i) points[i] = cells[i].point;
        const size_t media = r.solids.size();
        // Blocks [j0, j1) of 32 columns, one every 512.
        std::vector<std::pair<uint32_t, uint32_t>> blocks;
        std::vector<uint32_t> columns;
        uint64_t chords = 0;
        for (uint32_t j0 = 1; j0 < m; j0 += 512) {
            const uint32_t j1 = std::min(m, j0 + 32);
            blocks.emplace_back(j0, j1);
            for (uint32_t j = j0; j < j1; ++j) {
                columns.push_back(j);
                chords += j;
            }
        }
        // One-thread measurements in their own scope: Embree's device with
        // threads=1 limits TBB to one thread while it lives.
        {
        const lucent::ChordTracer tracer(r.solid_ptrs, r.cells.grid);
        const EmbreeScene embree(r.solid_ptrs);
        const double top = r.cells.grid.origin[2] + r.cells.grid.dims[2] * r.cells.grid.voxel_size;
        std::vector<double> out(size_t(m) * media);
        std::vector<double> t_fast, t_embree;
        // What the bake computes once per table, before its fans (timed on
        // its own: the fans below are a sixteenth of the table's).
        auto c0 = Clock::now();
        const std::vector<float> clearances = tracer.end_clearances(points.data(), m);
        const lucent::ChordTracer::HullSides hull = tracer.hull_sides(points.data(), m);
        const double t_clearances = seconds_since(c0);
        {
            // columns() runs on the calling thread: one thread, as Embree's
            // device. Its results are copied out, as fan() writes them.
            const lucent::ChordTracer::ColumnSink add = [&](uint32_t, uint32_t i0, uint32_t count, const double* values) {
                std::copy(values, values + size_t(count) * media, out.begin() + ptrdiff_t(size_t(i0) * media));
            };
            for (int run = 0; run < runs; ++run) {
                auto t0 = Clock::now();
                for (const auto& [j0, j1] : blocks) tracer.columns(points.data(), clearances.data(), j0, j1, false, add, &hull);
                t_fast.push_back(seconds_since(t0));
                std::vector<Hit> h;
                t0 = Clock::now();
                for (uint32_t j : columns) embree.fan(points[j], points.data(), j, top, out.data(), h);
                t_embree.push_back(seconds_since(t0));
            }
        }
        // The reference (it is slow) on about 3000 of the same chords, every
        // k-th in the columns' order, so spread over the whole table as the
        // chords above are (the first 3000 are the shortest columns' chords,
        // among the first cells); median of the runs.
        const lucent::ReferenceChordTracer reference(r.solid_ptrs, tracer.surface_tolerance());
        const uint64_t every = std::max<uint64_t>(1, chords / 3000);
        size_t ref_chords = 0;
        std::vector<double> t_refs;
        std::vector<double> one(media);
        for (int run = 0; run < runs; ++run) {
            ref_chords = 0;
            uint64_t at = 0;
            auto t0 = Clock::now();
            for (uint32_t j : columns) {
                // The chords (i, j) of this column with (at + i) % every == 0.
                for (uint64_t i = (every - at % every) % every; i < j; i += every, ++ref_chords)
                    reference.thickness(points[j], points[i], false, one.data());
                at += j;
            }
            t_refs.push_back(seconds_since(t0));
        }
        const double t_ref = median(t_refs);
        const double fast = double(chords) / median(t_fast), emb = double(chords) / median(t_embree),
                     cg = double(ref_chords) / t_ref;
        std::printf("%-12s %4u %6u %9llu | %9.3g %9.3g %9.3g | %7.2f %7.1f   (end clearances and hull sides of the %u cells: %.1f ms)\n",
                    sc.name, sc.resolution, m, static_cast<unsigned long long>(chords), fast, emb, cg, fast / emb,
                    fast / cg, m, 1e3 * t_clearances);
        std::fflush(stdout);
        }

        // The bake end to end, all threads.
        std::vector<double> t_bake, t_chords;
        for (int run = 0; run < runs; ++run) {
            auto b0 = Clock::now();
            const lucent::CellsResult rb = lucent::run_to_cells(scene, job);
            auto c0 = Clock::now();
            lucent::ChordsJob cj;
            lucent::ChordTable table = lucent::exact_chords(rb.solid_ptrs, rb.cells, cj);
            t_chords.push_back(seconds_since(c0));
            std::vector<std::string> names;
            for (const lucent::Solid& s : rb.solids) names.push_back(s.name);
            const lucent::LutContent lut =
                lucent::make_lut(rb.cells, lucent::Endpoints::surface, std::move(table), 8, names);
            const std::vector<uint8_t> bytes = lucent::encode_lut(lut);
            t_bake.push_back(seconds_since(b0));
            if (run == 0) {
                char line[256];
                std::snprintf(line, sizeof line, "%-12s N=%u M=%u: %llu pairs x %zu media, %zu bytes", sc.name,
                              sc.resolution, m, static_cast<unsigned long long>(lucent::packed_count(m)), media,
                              bytes.size());
                bake_lines.push_back(line);
            }
        }
        char line[320];
        std::snprintf(line, sizeof line,
                      "; chords %.2f s (%.3g pairs/s), bake %.2f s, float table %.0f MiB, peak RSS %.0f MiB so far",
                      median(t_chords), double(lucent::packed_count(m)) / median(t_chords), median(t_bake),
                      4.0 * double(lucent::packed_count(m)) * double(media) / 1048576.0, peak_rss_mib());
        bake_lines.back() += line;
        if (std::string(sc.name) == "bottle")
            bake_lines.back() += median(t_bake) < 3.0 ? "  [goal < 3 s: met]" : "  [goal < 3 s: NOT met]";

    }
    for (const Scene& sc : scenes) {
        const lucent::Scene scene = lucent::load_scene(dir + "/" + sc.name + ".glb");
        lucent::CellsJob job;
        job.resolution = sc.resolution;
        const lucent::CellsResult r = lucent::run_to_cells(scene, job);
        const uint32_t m = uint32_t(r.cells.cells.size());
        std::vector<Vec3> points(m);
        for (uint32_t i = 0; i < m; ++i) points[i] = r.cells.cells[i].point;
        // The voxel engine (--thickness voxel) against the plain DDA on the
        // same table, both on all threads, alternating; after every bake,
        // whose peak RSS the two tables held here would hide.
        const std::vector<uint8_t> bits = lucent::voxel_medium_bits(r.voxels, false);
        std::vector<double> t_voxel, t_plain;
        float largest_difference = 0.0f;
        for (int run = 0; run < runs; ++run) {
            auto v0 = Clock::now();
            const lucent::ChordTable voxel = lucent::voxel_chords(r.voxels, r.cells, lucent::ChordsJob{});
            t_voxel.push_back(seconds_since(v0));
            std::vector<std::vector<float>> plain(r.voxels.media, std::vector<float>(lucent::packed_count(m)));
            v0 = Clock::now();
            tbb::parallel_for(tbb::blocked_range<uint32_t>(0, m, 1), [&](const tbb::blocked_range<uint32_t>& range) {
                for (uint32_t j = range.begin(); j != range.end(); ++j)
                    for (uint32_t i = 0; i < j; ++i) {
                        double sums[8] = {};
                        plain_dda(r.voxels.grid, bits, points[i], points[j], r.voxels.media, sums);
                        for (size_t c = 0; c < r.voxels.media; ++c)
                            plain[c][lucent::packed_index(i, j)] = float(sums[c]);
                    }
            });
            t_plain.push_back(seconds_since(v0));
            if (run == 0)
                for (size_t c = 0; c < r.voxels.media; ++c)
                    for (uint64_t k = 0; k < lucent::packed_count(m); ++k)
                        largest_difference = std::max(largest_difference, std::fabs(plain[c][k] - voxel.thickness[c][k]));
        }
        char voxel_line[256];
        std::snprintf(voxel_line, sizeof voxel_line,
                      "%-12s N=%u: voxel chords %.2f s, plain DDA %.2f s: x plain DDA %.2f (largest difference %.2g)",
                      sc.name, sc.resolution, median(t_voxel), median(t_plain), median(t_plain) / median(t_voxel),
                      double(largest_difference));
        voxel_lines.push_back(voxel_line);
    }
    std::printf("\nbakes end to end (%u threads):\n", unsigned(tbb::this_task_arena::max_concurrency()));
    for (const std::string& l : bake_lines) std::printf("  %s\n", l.c_str());
    std::printf("goals: x embree >= 1.5, x cgal >= 40\n");
    std::printf("\nvoxel engine, whole tables (%u threads; median of %d runs):\n",
                unsigned(tbb::this_task_arena::max_concurrency()), runs);
    for (const std::string& l : voxel_lines) std::printf("  %s\n", l.c_str());
    return 0;
}

int main(int argc, char** argv) {
    return lucent::bench::bench_main(argc, argv, "bench_chords", "[SAMPLES_DIR=samples] [RUNS=3]",
                                     [&] { return run_bench(argc, argv); });
}
