#include "lucent/baker/accuracy.hpp"

#include "lucent/baker/chords.hpp"
#include "lucent/baker/vec3.hpp"

#include "first_hit.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace lucent {
namespace {

ErrorStats stats_of(std::vector<double> e) {
    ErrorStats s;
    if (e.empty()) return s;
    double sum = 0.0;
    for (double v : e) sum += v;
    s.mean = sum / double(e.size());
    const size_t k = std::min(e.size() - 1, size_t(std::ceil(0.95 * double(e.size()))) - 1);
    std::nth_element(e.begin(), e.begin() + long(k), e.end());
    s.p95 = e[k];
    s.max = *std::max_element(e.begin(), e.end());
    return s;
}

struct Samples {
    std::vector<double> lut_d, tsm_d, lut_t, tsm_t;
};

}  // namespace

AccuracyReport measure_accuracy(const CellsResult& r, const Lut& lut, const AccuracyJob& job) {
    AccuracyReport report;
    const uint32_t directions = job.directions.empty() ? job.light_directions : uint32_t(job.directions.size());
    report.light_directions = directions;
    const uint32_t channels = lut.channel_count();
    if (channels == 0 || lut.cell_count() == 0 || directions == 0) return report;
    std::vector<std::array<double, 3>> sigma = job.sigma;
    if (sigma.empty()) sigma.assign(channels, {1.0, 1.0, 1.0});
    sigma.resize(channels, {1.0, 1.0, 1.0});
    const bool merged = channels == 1 && r.solids.size() > 1;

    double diagonal = 0.0;
    const detail::FirstHit surface = detail::first_hit_of(r.solids, diagonal);
    if (surface.empty()) return report;
    std::vector<std::vector<Vec3>> normals(r.solids.size());
    for (size_t s = 0; s < r.solids.size(); ++s) {
        const Solid& solid = r.solids[s];
        normals[s].assign(solid.points.size(), Vec3{0, 0, 0});
        for (const auto& t : solid.triangles) {
            const Vec3 &a = solid.points[t[0]], &b = solid.points[t[1]], &c = solid.points[t[2]];
            const Vec3 n = cross(sub(b, a), sub(c, a));  // area-weighted
            for (uint32_t v : t) normals[s][v] = add(normals[s][v], n);
        }
    }
    // Only vertices the bake gave a cell: surfaces no light reaches from
    // outside (a cavity's walls, the inner wall of a bottle's glass, media
    // hidden inside others) are never shaded through the table.
    std::vector<std::vector<char>> shaded(r.solids.size());
    for (size_t s = 0; s < r.solids.size(); ++s) {
        shaded[s].assign(r.solids[s].points.size(), 0);
        for (size_t k = 0; k < r.solids[s].sources.size(); ++k) {
            const std::vector<uint32_t>& welded = r.solids[s].sources[k].welded;
            const std::vector<uint32_t>& cell = r.cells.vertex_cell[s][k];
            for (size_t v = 0; v < welded.size() && v < cell.size(); ++v)
                if (cell[v] != no_cell) shaded[s][welded[v]] = 1;
        }
    }
    const ChordTracer tracer(r.solid_ptrs, r.cells.grid);
    const double voxel = r.cells.grid.voxel_size;

    std::vector<Samples> per(directions);
    tbb::parallel_for(uint32_t(0), directions, [&](uint32_t d) {
        Vec3 L;
        if (!job.directions.empty()) {
            const auto& given = job.directions[d];
            L = mul(Vec3{given[0], given[1], given[2]}, 1.0 / length(Vec3{given[0], given[1], given[2]}));
        } else {
            // A Fibonacci sphere: evenly spread, the same for every run.
            const double z = 1.0 - 2.0 * (d + 0.5) / directions, rho = std::sqrt(std::max(0.0, 1.0 - z * z));
            const double phi = d * 2.399963229728653;  // the golden angle
            L = {rho * std::cos(phi), rho * std::sin(phi), z};
        }
        Samples& out = per[d];
        std::vector<double> exact(std::max<size_t>(channels, r.solids.size()));
        for (size_t s = 0; s < r.solids.size(); ++s)
            for (size_t p = 0; p < r.solids[s].points.size(); ++p) {
                if (!shaded[s][p] || !(dot(normals[s][p], L) < 0.0)) continue;  // no cell, or lit from the front
                const Vec3& v = r.solids[s].points[p];
                const Vec3 far = add(v, mul(L, 2.0 * diagonal + 1.0));
                Vec3 e;
                if (!surface.cast(far, v, e)) continue;
                const uint32_t i = lut.cell_of(e), j = lut.cell_of(v);
                if (i == no_cell || j == no_cell) continue;  // surfaces no light reaches from outside
                std::fill(exact.begin(), exact.end(), 0.0);
                tracer.thickness(e, v, merged, exact.data());
                double d_exact = 0.0, d_lut = 0.0;
                std::array<double, 3> tau_exact{}, tau_lut{};
                for (uint32_t c = 0; c < channels; ++c) {
                    const double dl = lut.thickness(i, j, c);
                    d_exact += exact[c];
                    d_lut += dl;
                    for (size_t k = 0; k < 3; ++k) {
                        tau_exact[k] += sigma[c][k] * exact[c];
                        tau_lut[k] += sigma[c][k] * dl;
                    }
                }
                const double d_tsm = length(sub(v, e));
                double t_lut = 0.0, t_tsm = 0.0;
                for (size_t k = 0; k < 3; ++k) {
                    const double te = std::exp(-tau_exact[k]);
                    t_lut = std::max(t_lut, std::fabs(std::exp(-tau_lut[k]) - te));
                    t_tsm = std::max(t_tsm, std::fabs(std::exp(-sigma[0][k] * d_tsm) - te));
                }
                out.lut_d.push_back(std::fabs(d_lut - d_exact));
                out.tsm_d.push_back(std::fabs(d_tsm - d_exact));
                out.lut_t.push_back(t_lut);
                out.tsm_t.push_back(t_tsm);
            }
    });
    Samples all;
    for (const Samples& s : per) {
        all.lut_d.insert(all.lut_d.end(), s.lut_d.begin(), s.lut_d.end());
        all.tsm_d.insert(all.tsm_d.end(), s.tsm_d.begin(), s.tsm_d.end());
        all.lut_t.insert(all.lut_t.end(), s.lut_t.begin(), s.lut_t.end());
        all.tsm_t.insert(all.tsm_t.end(), s.tsm_t.begin(), s.tsm_t.end());
    }
    report.samples = all.lut_d.size();
    auto scaled = [](std::vector<double> v, double by) {
        for (double& x : v) x /= by;
        return v;
    };
    report.lut.voxels = stats_of(scaled(all.lut_d, voxel));
    report.lut.diagonal = stats_of(scaled(all.lut_d, diagonal));
    report.lut.transmittance = stats_of(all.lut_t);
    report.tsm.voxels = stats_of(scaled(all.tsm_d, voxel));
    report.tsm.diagonal = stats_of(scaled(all.tsm_d, diagonal));
    report.tsm.transmittance = stats_of(all.tsm_t);
    return report;
}

}  // namespace lucent
