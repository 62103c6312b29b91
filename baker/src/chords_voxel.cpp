#include "lucent/baker/chords.hpp"

#include "chords_table.hpp"

#include "lucent/baker/error.hpp"
#include "lucent/baker/vec3.hpp"
#include "lucent/packed.hpp"

#include <algorithm>
#include <cmath>

namespace lucent {
namespace {

// Walks [p, q] through the grid and calls add(bits, length) for every piece
// inside one voxel, bits being that voxel's byte.
template <class Add>
void walk(const Grid& grid, const std::vector<uint8_t>& voxel_bits, const Vec3& p, const Vec3& q, Add&& add) {
    const double total = length(sub(q, p));
    if (!(total > 0.0)) return;
    double start[3], dir[3];
    int64_t cell[3], step[3];
    double t_max[3], t_delta[3];
    for (int a = 0; a < 3; ++a) {
        start[a] = (p[a] - grid.origin[a]) / grid.voxel_size;
        dir[a] = (q[a] - grid.origin[a]) / grid.voxel_size - start[a];
        const int64_t hi = int64_t(grid.dims[a]) - 1;
        cell[a] = std::clamp<int64_t>(int64_t(std::floor(start[a])), 0, hi);
        if (dir[a] > 0.0) {
            step[a] = 1;
            t_delta[a] = 1.0 / dir[a];
            t_max[a] = (double(cell[a] + 1) - start[a]) / dir[a];
        } else if (dir[a] < 0.0) {
            step[a] = -1;
            t_delta[a] = -1.0 / dir[a];
            t_max[a] = (double(cell[a]) - start[a]) / dir[a];
        } else {
            step[a] = 0;
            t_delta[a] = INFINITY;
            t_max[a] = INFINITY;
        }
    }
    double t = 0.0;
    // Every step crosses one voxel face; a chord crosses at most the sum of
    // the dims of faces (plus one per axis for the start), which bounds the
    // loop even if rounding keeps t_max from reaching 1.
    const int64_t max_steps = int64_t(grid.dims[0]) + grid.dims[1] + grid.dims[2] + 3;
    for (int64_t s = 0; s < max_steps && t < 1.0; ++s) {
        const int a = (t_max[0] <= t_max[1]) ? (t_max[0] <= t_max[2] ? 0 : 2) : (t_max[1] <= t_max[2] ? 1 : 2);
        const double t_next = std::min(t_max[a], 1.0);
        if (t_next > t) {
            const uint8_t bits = voxel_bits[grid.index(uint32_t(cell[0]), uint32_t(cell[1]), uint32_t(cell[2]))];
            if (bits) add(bits, (t_next - t) * total);
            t = t_next;
        }
        if (t >= 1.0) break;
        cell[a] += step[a];
        if (cell[a] < 0 || cell[a] >= int64_t(grid.dims[a])) break;  // left the grid (only by rounding)
        t_max[a] += t_delta[a];
    }
}

}  // namespace

double voxel_segment_length(const Grid& grid, const std::vector<uint8_t>& voxel_bits, uint8_t mask, const Vec3& p,
                            const Vec3& q) {
    double sum = 0.0;
    walk(grid, voxel_bits, p, q, [&](uint8_t bits, double len) {
        if (bits & mask) sum += len;
    });
    return sum;
}

ChordTable voxel_chords(const Voxelization& vox, const Cells& cells, const ChordsJob& job, uint64_t max_bytes) {
    if (vox.media > 8) throw Error(Status::unsupported, "the voxel engine takes at most 8 media");
    const uint32_t m = uint32_t(cells.cells.size());
    const size_t channels = job.merge_media ? 1 : vox.media;
    ChordTable table = chords_detail::new_table(m, channels, max_bytes);
    std::vector<uint8_t> bits(vox.grid.voxel_count(), 0);
    for (size_t s = 0; s < vox.media; ++s)
        for (size_t v = 0; v < bits.size(); ++v)
            if (vox.inside[s][v]) bits[v] |= uint8_t(1u << s);
    chords_detail::for_each_column(m, job, [&](uint32_t j) {
        double sums[8];
        const Vec3& q = cells.cells[j].endpoint(job.endpoints);
        const uint64_t base = packed_count(j);
        for (uint32_t i = 0; i < j; ++i) {
            std::fill(sums, sums + 8, 0.0);
            walk(vox.grid, bits, cells.cells[i].endpoint(job.endpoints), q, [&](uint8_t b, double len) {
                if (job.merge_media) {
                    sums[0] += len;
                } else {
                    for (size_t s = 0; s < channels; ++s)
                        if (b & (1u << s)) sums[s] += len;
                }
            });
            for (size_t c = 0; c < channels; ++c) table.thickness[c][base + i] = float(sums[c]);
        }
    });
    return table;
}

}  // namespace lucent
