// The voxel engine (`--thickness voxel`, the paper's method): each chord is
// walked through the grid by a 3D DDA (Amanatides & Woo) and the length of
// the pieces in voxels whose centre is inside a medium is summed.
//
// The walk sums whole runs: consecutive voxels with the same medium bits
// add one piece, (t_end - t_start) * length, when the run ends. A bake walks
// a column's chords eight at a time in AVX-512 lanes, or four in AVX2 lanes,
// where the CPU has them; the lanes compute what the scalar walk computes,
// operation for operation, so all give the same bits (tests compare them;
// LUCENT_NO_AVX512=1 keeps the bake to AVX2, LUCENT_NO_AVX2=1 to the scalar
// walk). A DDA step depends on the step before (which face comes next), a
// chain of about 22 cycles measured (docs/chords.md); the chords in one
// vector step together.
#include "lucent/baker/chords.hpp"

#include "chords_table.hpp"

#include "lucent/baker/error.hpp"
#include "lucent/baker/vec3.hpp"
#include "lucent/packed.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

// x86-64 with GCC: an AVX2 build of the column walk, chosen at run time, as
// in chords_exact.cpp. Other compilers and targets build the scalar walk only.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define LUCENT_VOXEL_AVX2 1
#include <immintrin.h>
#else
#define LUCENT_VOXEL_AVX2 0
#endif

namespace lucent {
namespace {

// What a walk needs of the grid: the medium bits per voxel (bit m: the centre
// is inside medium m; grid.voxel_count() bytes) and the strides of the
// linear index.
struct VoxelBits {
    const Grid* grid = nullptr;
    const uint8_t* bits = nullptr;
    int64_t strides[3] = {1, 1, 1};
    int64_t last[3] = {0, 0, 0};  // dims - 1
};

VoxelBits make_voxel_bits(const Grid& grid, const std::vector<uint8_t>& voxel_bits) {
    VoxelBits v;
    v.grid = &grid;
    v.bits = voxel_bits.data();
    v.strides[1] = int64_t(grid.dims[0]);
    v.strides[2] = int64_t(grid.dims[0]) * grid.dims[1];
    for (size_t a = 0; a < 3; ++a) v.last[a] = int64_t(grid.dims[a]) - 1;
    return v;
}

// A point in voxel units and the voxel it starts in (clamped into the grid).
struct GridPoint {
    double at[3];
    int64_t cell[3];
};

GridPoint grid_point(const VoxelBits& v, const Vec3& p) {
    GridPoint g;
    for (size_t a = 0; a < 3; ++a) {
        g.at[a] = (p[a] - v.grid->origin[a]) / v.grid->voxel_size;
        g.cell[a] = std::clamp<int64_t>(int64_t(std::floor(g.at[a])), 0, v.last[a]);
    }
    return g;
}

// The DDA's state for the chord from p to q. t runs from 0 at p to 1 at q;
// t_max[a] is where the walk next crosses a face across axis a, left[a] how
// many such faces remain inside the grid.
struct Walk {
    double t_max[3], t_delta[3];
    int64_t stride[3], left[3];
    int64_t index;
    double length;  // |q - p|, mesh units
};

// False when the chord has no length (nothing to walk).
bool start_walk(const VoxelBits& v, const GridPoint& p, const GridPoint& q, double length, Walk& w) {
    w.length = length;
    if (!(length > 0.0)) return false;
    w.index = 0;
    for (size_t a = 0; a < 3; ++a) {
        const double dir = q.at[a] - p.at[a];
        const int64_t cell = p.cell[a];
        w.index += cell * v.strides[a];
        if (dir > 0.0) {
            w.stride[a] = v.strides[a];
            w.left[a] = v.last[a] - cell;
            w.t_delta[a] = 1.0 / dir;
            w.t_max[a] = (double(cell + 1) - p.at[a]) / dir;
        } else if (dir < 0.0) {
            w.stride[a] = -v.strides[a];
            w.left[a] = cell;
            w.t_delta[a] = 1.0 / -dir;
            w.t_max[a] = (double(cell) - p.at[a]) / dir;
        } else {
            w.stride[a] = 0;
            w.left[a] = 0;
            w.t_delta[a] = INFINITY;
            w.t_max[a] = INFINITY;
        }
    }
    return true;
}

// How a walk sums its runs: per medium (sums[m] for bit m of the run's bits,
// m < media), or one sum of every run with any bit (union).
enum class RunSum { per_medium, union_of_bits };

// Adds the run [from, to) of voxels with bits `run` to sums. A run that does
// not go forward adds nothing (a start outside the grid, whose clamped cell
// has a face behind it).
inline void add_run(uint8_t run, double from, double to, double length, RunSum how, size_t media, double* sums) {
    if (run == 0 || !(to > from)) return;
    const double piece = (to - from) * length;
    if (how == RunSum::union_of_bits) {
        sums[0] += piece;
        return;
    }
    for (size_t m = 0; m < media; ++m)
        if (run & (1u << m)) sums[m] += piece;
}

// The scalar walk: adds the chord's length in voxels to sums, by the voxels'
// bits under `mask`. The next face is the nearest, x before y before z on a
// tie; the walk ends at t = 1, or where it would leave the grid (a table's
// chords end inside the grid and leave it only by rounding; a segment given
// to voxel_segment_length() may end outside).
void walk_runs(const VoxelBits& v, Walk& w, uint8_t mask, RunSum how, size_t media, double* sums) {
    const uint8_t* bits = v.bits;
    uint8_t run = bits[w.index] & mask;
    double run_start = 0.0;
    for (;;) {
        const size_t a = (w.t_max[0] <= w.t_max[1]) ? (w.t_max[0] <= w.t_max[2] ? 0 : 2) : (w.t_max[1] <= w.t_max[2] ? 1 : 2);
        const double t = w.t_max[a];
        if (!(t < 1.0)) break;
        if (w.left[a] == 0) {
            add_run(run, run_start, t, w.length, how, media, sums);
            return;
        }
        --w.left[a];
        w.index += w.stride[a];
        w.t_max[a] = t + w.t_delta[a];
        const uint8_t next = bits[w.index] & mask;
        if (next != run) {
            add_run(run, run_start, t, w.length, how, media, sums);
            run = next;
            run_start = t;
        }
    }
    add_run(run, run_start, 1.0, w.length, how, media, sums);
}

// A table's chords need each cell's point in voxel units once, and the
// chord's length the way length(sub(q, p)) computes it. channels: the
// table's (1 when merged, whose bits are then 1 for inside).
struct ColumnInput {
    const VoxelBits* voxels;
    const std::vector<GridPoint>* points;
    const std::vector<Vec3>* mesh_points;
    size_t channels;
};

// What a thread keeps from column to column.
struct ColumnScratch {
    std::vector<double> sums;
    std::vector<uint32_t> order, count;
};

void column_scalar(const ColumnInput& in, uint32_t j, double* sums_out) {
    const GridPoint& q = (*in.points)[j];
    for (uint32_t i = 0; i < j; ++i) {
        double* sums = sums_out + size_t(i) * in.channels;
        std::fill(sums, sums + in.channels, 0.0);
        Walk w;
        if (start_walk(*in.voxels, (*in.points)[i], q, length(sub((*in.mesh_points)[j], (*in.mesh_points)[i])), w))
            walk_runs(*in.voxels, w, 0xFF, RunSum::per_medium, in.channels, sums);
    }
}

// The column's chords in the order of their number of steps (the sum over
// the axes of the cells' distance), so that the lanes of a vector finish
// together: scratch.order. A counting sort, stable, so deterministic.
void order_by_steps(const ColumnInput& in, uint32_t j, ColumnScratch& scratch) {
    const VoxelBits& v = *in.voxels;
    const GridPoint& q = (*in.points)[j];
    const int64_t most = v.last[0] + v.last[1] + v.last[2];
    std::vector<uint32_t>& count = scratch.count;
    std::vector<uint32_t>& order = scratch.order;
    count.assign(size_t(most) + 2, 0);
    auto steps_of = [&](uint32_t i) {
        const GridPoint& p = (*in.points)[i];
        return std::llabs(p.cell[0] - q.cell[0]) + std::llabs(p.cell[1] - q.cell[1]) + std::llabs(p.cell[2] - q.cell[2]);
    };
    for (uint32_t i = 0; i < j; ++i) ++count[size_t(steps_of(i)) + 1];
    for (size_t s = 1; s < count.size(); ++s) count[s] += count[s - 1];
    order.resize(j);
    for (uint32_t i = 0; i < j; ++i) order[count[size_t(steps_of(i))]++] = i;
}

// A lane that holds no chord, or one without length: never steps or adds;
// its values only keep its arithmetic finite, and voxel 0 is its (unused)
// read.
const Walk finished_lane = Walk{{0.5, 0.5, 0.5}, {0.0, 0.0, 0.0}, {0, 0, 0}, {1, 1, 1}, 0, 0.0};

// The starting state of L lanes, lane by lane, for a vector group to load:
// chords order[first, first + L) of column j (those below j); lanes without
// a chord, or whose chord has no length, start finished (live bit clear).
template <size_t L>
struct LaneStart {
    alignas(64) double t_max[3][L], t_delta[3][L], length[L];
    alignas(64) int64_t stride[3][L], left[3][L], index[L];
    unsigned live = 0;  // bit k: lane k walks
    uint32_t chord[L];
    size_t lanes = 0;  // how many of the L hold a chord

    LaneStart(const ColumnInput& in, uint32_t j, const std::vector<uint32_t>& order, uint32_t first) {
        for (size_t k = 0; k < L; ++k) {
            Walk w;
            const bool has_chord = first + k < j;
            const uint32_t i = has_chord ? order[first + k] : 0;
            if (has_chord) chord[lanes++] = i;
            const bool walks = has_chord && start_walk(*in.voxels, (*in.points)[i], (*in.points)[j],
                                                       lucent::length(sub((*in.mesh_points)[j], (*in.mesh_points)[i])), w);
            if (!walks) w = finished_lane;
            for (size_t a = 0; a < 3; ++a) {
                t_max[a][k] = w.t_max[a];
                t_delta[a][k] = w.t_delta[a];
                stride[a][k] = w.stride[a];
                left[a][k] = w.left[a];
            }
            index[k] = w.index;
            length[k] = w.length;
            if (walks) live |= 1u << k;
        }
    }
};

// Writes lane k's sums (lane_sums[m][k], medium m) to its chord's place.
template <size_t L>
void scatter_sums(const double (*lane_sums)[L], const uint32_t* chord, size_t lanes, size_t media, double* sums_out) {
    for (size_t k = 0; k < lanes; ++k)
        for (size_t m = 0; m < media; ++m) sums_out[size_t(chord[k]) * media + m] = lane_sums[m][k];
}

#if LUCENT_VOXEL_AVX2
#pragma GCC push_options
#pragma GCC target("avx2")

// The bits of each lane's voxel. Four loads, not a gather: no slower here
// (docs/chords.md), and they read no byte past the lane's voxel.
inline __m256i lane_bits(const uint8_t* bits, __m256i idx) {
    alignas(32) int64_t at[4];
    _mm256_store_si256(reinterpret_cast<__m256i*>(at), idx);
    return _mm256_set_epi64x(bits[at[3]], bits[at[2]], bits[at[1]], bits[at[0]]);
}

inline __m256i load_i(const int64_t* p) { return _mm256_load_si256(reinterpret_cast<const __m256i*>(p)); }

// Four chords of a column walked in the lanes of AVX2 vectors. Every lane
// runs walk_runs()'s operations: the same comparisons, the same additions
// (a lane that does not close a run adds +0, which changes no sum: sums are
// never -0), the same products, so the sums are walk_runs()'s to the bit. It
// relies on no fused multiply-add in either (CMake builds this file with
// -ffp-contract=off).

struct LaneGroup {
    __m256d tx, ty, tz, dx, dy, dz, chord_length, run_start;
    __m256i sx, sy, sz, lx, ly, lz, idx, active, run;
    __m256d sums[8];
    uint32_t chord[4];
    size_t lanes = 0;  // how many of the four hold a chord

    // Chords order[first, first + 4) of column j (those below j); lanes
    // without a chord, or whose chord has no length, start finished.
    void start(const ColumnInput& in, uint32_t j, const std::vector<uint32_t>& order, uint32_t first) {
        const LaneStart<4> at(in, j, order, first);
        lanes = at.lanes;
        std::copy(at.chord, at.chord + at.lanes, chord);
        alignas(32) int64_t live[4];
        for (size_t k = 0; k < 4; ++k) live[k] = (at.live >> k) & 1 ? -1 : 0;
        tx = _mm256_load_pd(at.t_max[0]);
        ty = _mm256_load_pd(at.t_max[1]);
        tz = _mm256_load_pd(at.t_max[2]);
        dx = _mm256_load_pd(at.t_delta[0]);
        dy = _mm256_load_pd(at.t_delta[1]);
        dz = _mm256_load_pd(at.t_delta[2]);
        sx = load_i(at.stride[0]);
        sy = load_i(at.stride[1]);
        sz = load_i(at.stride[2]);
        lx = load_i(at.left[0]);
        ly = load_i(at.left[1]);
        lz = load_i(at.left[2]);
        idx = load_i(at.index);
        active = load_i(live);
        chord_length = _mm256_load_pd(at.length);
        run = lane_bits(in.voxels->bits, idx);
        run_start = _mm256_setzero_pd();
        for (size_t m = 0; m < in.channels; ++m) sums[m] = _mm256_setzero_pd();
    }

    bool live() const { return !_mm256_testz_si256(active, active); }

    // One step of every live lane: the next face, or the end.
    void step(const uint8_t* bits, size_t media) {
        const __m256d one = _mm256_set1_pd(1.0);
        const __m256i zero = _mm256_setzero_si256();
        const __m256d x_le_y = _mm256_cmp_pd(tx, ty, _CMP_LE_OQ), x_le_z = _mm256_cmp_pd(tx, tz, _CMP_LE_OQ);
        const __m256d y_le_z = _mm256_cmp_pd(ty, tz, _CMP_LE_OQ);
        const __m256d on_x = _mm256_and_pd(x_le_y, x_le_z), on_y = _mm256_andnot_pd(x_le_y, y_le_z);
        const __m256d on_z = _mm256_andnot_pd(_mm256_or_pd(on_x, on_y), _mm256_castsi256_pd(_mm256_set1_epi64x(-1)));
        const __m256d t = _mm256_blendv_pd(_mm256_blendv_pd(tz, ty, on_y), tx, on_x);
        const __m256i ix = _mm256_castpd_si256(on_x), iy = _mm256_castpd_si256(on_y), iz = _mm256_castpd_si256(on_z);
        const __m256i left_here =
            _mm256_or_si256(_mm256_or_si256(_mm256_and_si256(ix, lx), _mm256_and_si256(iy, ly)), _mm256_and_si256(iz, lz));
        const __m256d live_d = _mm256_castsi256_pd(active);
        // Lanes that end now: at t = 1 (t not below 1), or at the grid's
        // side (no face left on that axis).
        const __m256d at_end = _mm256_and_pd(live_d, _mm256_cmp_pd(t, one, _CMP_NLT_UQ));
        const __m256d at_side =
            _mm256_andnot_pd(at_end, _mm256_and_pd(live_d, _mm256_castsi256_pd(_mm256_cmpeq_epi64(left_here, zero))));
        const __m256d ending = _mm256_or_pd(at_end, at_side);
        active = _mm256_andnot_si256(_mm256_castpd_si256(ending), active);
        // The others step across the face.
        const __m256i mx = _mm256_and_si256(ix, active), my = _mm256_and_si256(iy, active), mz = _mm256_and_si256(iz, active);
        lx = _mm256_add_epi64(lx, mx);  // a set mask is -1
        ly = _mm256_add_epi64(ly, my);
        lz = _mm256_add_epi64(lz, mz);
        idx = _mm256_add_epi64(idx, _mm256_or_si256(_mm256_or_si256(_mm256_and_si256(mx, sx), _mm256_and_si256(my, sy)),
                                                    _mm256_and_si256(mz, sz)));
        tx = _mm256_blendv_pd(tx, _mm256_add_pd(t, dx), _mm256_castsi256_pd(mx));
        ty = _mm256_blendv_pd(ty, _mm256_add_pd(t, dy), _mm256_castsi256_pd(my));
        tz = _mm256_blendv_pd(tz, _mm256_add_pd(t, dz), _mm256_castsi256_pd(mz));
        const __m256i next = lane_bits(bits, idx);
        const __m256d changed = _mm256_castsi256_pd(_mm256_andnot_si256(_mm256_cmpeq_epi64(next, run), active));
        // One piece a lane at most: the run that ends here (at t = 1 for a
        // lane at the chord's end, else at t); as add_run(), none backwards
        // (max with +0: the +0 then added changes nothing).
        const __m256d forward = _mm256_max_pd(_mm256_sub_pd(_mm256_blendv_pd(t, one, at_end), run_start), _mm256_setzero_pd());
        const __m256d piece = _mm256_mul_pd(forward, chord_length);
        const __m256d closing = _mm256_or_pd(ending, changed);
        for (size_t m = 0; m < media; ++m) {
            const __m256i bit = _mm256_set1_epi64x(int64_t(1) << m);
            const __m256d has = _mm256_castsi256_pd(_mm256_cmpeq_epi64(_mm256_and_si256(run, bit), bit));
            sums[m] = _mm256_add_pd(sums[m], _mm256_and_pd(_mm256_and_pd(closing, has), piece));
        }
        run_start = _mm256_blendv_pd(run_start, t, changed);
        run = _mm256_castpd_si256(_mm256_blendv_pd(_mm256_castsi256_pd(run), _mm256_castsi256_pd(next), changed));
    }

    void finish(size_t media, double* sums_out) const {
        alignas(32) double lane_sums[8][4];
        for (size_t m = 0; m < media; ++m) _mm256_store_pd(lane_sums[m], sums[m]);
        scatter_sums<4>(lane_sums, chord, lanes, media, sums_out);
    }
};

void column_avx2(const ColumnInput& in, uint32_t j, double* sums_out, ColumnScratch& scratch) {
    order_by_steps(in, j, scratch);
    LaneGroup group;
    for (uint32_t first = 0; first < j; first += 4) {
        group.start(in, j, scratch.order, first);
        while (group.live()) group.step(in.voxels->bits, in.channels);
        group.finish(in.channels, sums_out);
    }
}

#pragma GCC pop_options

// The same walk in eight lanes of AVX-512 (F) registers, with mask
// registers: a lane that does not close a run keeps its sum (a masked add),
// which is walk_runs()'s too. 1.6x the four lanes' speed on the bottle at 40
// (one thread, 0.49 against 0.80 s).
#pragma GCC push_options
#pragma GCC target("avx512f")

struct LaneGroup8 {
    __m512d tx, ty, tz, dx, dy, dz, chord_length, run_start;
    __m512i sx, sy, sz, lx, ly, lz, idx, run;
    __mmask8 active;
    __m512d sums[8];
    uint32_t chord[8];
    size_t lanes = 0;

    static __m512i voxel_bits(const uint8_t* bits, __m512i idx) {
        alignas(64) int64_t at[8];
        _mm512_store_si512(at, idx);
        return _mm512_set_epi64(bits[at[7]], bits[at[6]], bits[at[5]], bits[at[4]], bits[at[3]], bits[at[2]],
                                bits[at[1]], bits[at[0]]);
    }

    void start(const ColumnInput& in, uint32_t j, const std::vector<uint32_t>& order, uint32_t first) {
        const LaneStart<8> at(in, j, order, first);
        lanes = at.lanes;
        std::copy(at.chord, at.chord + at.lanes, chord);
        tx = _mm512_load_pd(at.t_max[0]);
        ty = _mm512_load_pd(at.t_max[1]);
        tz = _mm512_load_pd(at.t_max[2]);
        dx = _mm512_load_pd(at.t_delta[0]);
        dy = _mm512_load_pd(at.t_delta[1]);
        dz = _mm512_load_pd(at.t_delta[2]);
        sx = _mm512_load_si512(at.stride[0]);
        sy = _mm512_load_si512(at.stride[1]);
        sz = _mm512_load_si512(at.stride[2]);
        lx = _mm512_load_si512(at.left[0]);
        ly = _mm512_load_si512(at.left[1]);
        lz = _mm512_load_si512(at.left[2]);
        idx = _mm512_load_si512(at.index);
        active = __mmask8(at.live);
        chord_length = _mm512_load_pd(at.length);
        run = voxel_bits(in.voxels->bits, idx);
        run_start = _mm512_setzero_pd();
        for (size_t m = 0; m < in.channels; ++m) sums[m] = _mm512_setzero_pd();
    }

    bool live() const { return active != 0; }

    // One step of every live lane, as LaneGroup::step().
    void step(const uint8_t* bits, size_t media) {
        const __m512d one = _mm512_set1_pd(1.0);
        const __mmask8 x_le_y = _mm512_cmp_pd_mask(tx, ty, _CMP_LE_OQ), x_le_z = _mm512_cmp_pd_mask(tx, tz, _CMP_LE_OQ);
        const __mmask8 y_le_z = _mm512_cmp_pd_mask(ty, tz, _CMP_LE_OQ);
        const __mmask8 on_x = x_le_y & x_le_z, on_y = __mmask8(~x_le_y & y_le_z), on_z = __mmask8(~(on_x | on_y));
        const __m512d t = _mm512_mask_blend_pd(on_x, _mm512_mask_blend_pd(on_y, tz, ty), tx);
        const __m512i left_here = _mm512_mask_blend_epi64(on_x, _mm512_mask_blend_epi64(on_y, lz, ly), lx);
        const __mmask8 at_end = active & _mm512_cmp_pd_mask(t, one, _CMP_NLT_UQ);
        const __mmask8 at_side =
            active & __mmask8(~at_end) & _mm512_cmpeq_epi64_mask(left_here, _mm512_setzero_si512());
        const __mmask8 ending = at_end | at_side;
        active = active & __mmask8(~ending);
        const __mmask8 mx = on_x & active, my = on_y & active, mz = on_z & active;
        const __m512i one_step = _mm512_set1_epi64(1);
        lx = _mm512_mask_sub_epi64(lx, mx, lx, one_step);
        ly = _mm512_mask_sub_epi64(ly, my, ly, one_step);
        lz = _mm512_mask_sub_epi64(lz, mz, lz, one_step);
        idx = _mm512_mask_add_epi64(idx, mx, idx, sx);
        idx = _mm512_mask_add_epi64(idx, my, idx, sy);
        idx = _mm512_mask_add_epi64(idx, mz, idx, sz);
        tx = _mm512_mask_add_pd(tx, mx, t, dx);
        ty = _mm512_mask_add_pd(ty, my, t, dy);
        tz = _mm512_mask_add_pd(tz, mz, t, dz);
        const __m512i next = voxel_bits(bits, idx);
        const __mmask8 changed = active & __mmask8(~_mm512_cmpeq_epi64_mask(next, run));
        // (maskz with every lane: _mm512_max_pd's undefined pass-through
        // draws a false -Wmaybe-uninitialized from GCC 12.)
        const __m512d forward = _mm512_maskz_max_pd(
            __mmask8(0xFF), _mm512_sub_pd(_mm512_mask_blend_pd(at_end, t, one), run_start), _mm512_setzero_pd());
        const __m512d piece = _mm512_mul_pd(forward, chord_length);
        const __mmask8 closing = ending | changed;
        for (size_t m = 0; m < media; ++m) {
            const __mmask8 has = _mm512_test_epi64_mask(run, _mm512_set1_epi64(int64_t(1) << m));
            sums[m] = _mm512_mask_add_pd(sums[m], closing & has, sums[m], piece);
        }
        run_start = _mm512_mask_blend_pd(changed, run_start, t);
        run = _mm512_mask_blend_epi64(changed, run, next);
    }

    void finish(size_t media, double* sums_out) const {
        alignas(64) double lane_sums[8][8];
        for (size_t m = 0; m < media; ++m) _mm512_store_pd(lane_sums[m], sums[m]);
        scatter_sums<8>(lane_sums, chord, lanes, media, sums_out);
    }
};

void column_avx512(const ColumnInput& in, uint32_t j, double* sums_out, ColumnScratch& scratch) {
    order_by_steps(in, j, scratch);
    LaneGroup8 group;
    for (uint32_t first = 0; first < j; first += 8) {
        group.start(in, j, scratch.order, first);
        while (group.live()) group.step(in.voxels->bits, in.channels);
        group.finish(in.channels, sums_out);
    }
}

#pragma GCC pop_options
#endif

// A table's walk: the media's bits per voxel (merged, a voxel is inside or
// not, so that glass next to liquid is one run, as one medium would be), each
// cell's endpoint, and which walk a column takes.
struct VoxelTableWalk {
    std::vector<uint8_t> bits;
    VoxelBits voxels;
    std::vector<Vec3> mesh_points;
    std::vector<GridPoint> points;
    size_t channels = 0;

    VoxelTableWalk(const Voxelization& vox, const Cells& cells, const ChordsJob& job) {
        channels = job.merge_media ? 1 : vox.media;
        bits = voxel_medium_bits(vox, job.merge_media);
        voxels = make_voxel_bits(vox.grid, bits);
        const uint32_t m = uint32_t(cells.cells.size());
        mesh_points.resize(m);
        points.resize(m);
        for (uint32_t i = 0; i < m; ++i) {
            mesh_points[i] = cells.cells[i].endpoint(job.endpoints);
            points[i] = grid_point(voxels, mesh_points[i]);
        }
    }
    ColumnInput input() const { return ColumnInput{&voxels, &points, &mesh_points, channels}; }
};

// Whether this build and CPU have the walk of `lanes` lanes: 1 (scalar), 4
// (AVX2) or 8 (AVX-512 F).
bool has_walk(uint32_t lanes) {
#if LUCENT_VOXEL_AVX2
    if (lanes == 4) return __builtin_cpu_supports("avx2");
    if (lanes == 8) return __builtin_cpu_supports("avx512f");
#endif
    return lanes == 1;
}

// The widest walk, unless LUCENT_NO_AVX2 (scalar) or LUCENT_NO_AVX512 (at
// most four lanes) says otherwise.
uint32_t default_lanes() {
    if (std::getenv("LUCENT_NO_AVX2") != nullptr) return 1;
    if (std::getenv("LUCENT_NO_AVX512") == nullptr && has_walk(8)) return 8;
    return has_walk(4) ? 4 : 1;
}

// Column j's sums (chord i's channel c at i * channels + c) by the walk of
// `lanes` lanes, which has_walk() has.
void walk_column(const VoxelTableWalk& walk, uint32_t j, uint32_t lanes, ColumnScratch& scratch) {
    scratch.sums.resize(size_t(j) * walk.channels);
#if LUCENT_VOXEL_AVX2
    if (lanes == 8) {
        column_avx512(walk.input(), j, scratch.sums.data(), scratch);
        return;
    }
    if (lanes == 4) {
        column_avx2(walk.input(), j, scratch.sums.data(), scratch);
        return;
    }
#else
    (void)lanes;
#endif
    column_scalar(walk.input(), j, scratch.sums.data());
}

}  // namespace

std::vector<uint8_t> voxel_medium_bits(const Voxelization& vox, bool merged) {
    if (vox.media > 8) throw Error(Status::unsupported, "the voxel engine takes at most 8 media");
    std::vector<uint8_t> bits(vox.grid.voxel_count(), 0);
    for (size_t s = 0; s < vox.media; ++s)
        for (size_t v = 0; v < bits.size(); ++v)
            if (vox.inside[s][v]) bits[v] |= uint8_t(merged ? 1u : 1u << s);
    return bits;
}

double voxel_segment_length(const Grid& grid, const std::vector<uint8_t>& voxel_bits, uint8_t mask, const Vec3& p,
                            const Vec3& q) {
    if (voxel_bits.size() != grid.voxel_count())
        throw Error(Status::usage, "voxel_segment_length: one byte per voxel of the grid expected");
    const VoxelBits v = make_voxel_bits(grid, voxel_bits);
    double sum = 0.0;
    Walk w;
    if (start_walk(v, grid_point(v, p), grid_point(v, q), length(sub(q, p)), w))
        walk_runs(v, w, mask, RunSum::union_of_bits, 1, &sum);
    return sum;
}

bool voxel_column_sums(const Voxelization& vox, const Cells& cells, const ChordsJob& job, uint32_t j, uint32_t lanes,
                       std::vector<double>& sums) {
    if (j >= cells.cells.size()) throw Error(Status::usage, "voxel_column_sums: no such column");
    if (lanes != 1 && lanes != 4 && lanes != 8) throw Error(Status::usage, "voxel_column_sums: lanes are 1, 4 or 8");
    if (!has_walk(lanes)) return false;
    const VoxelTableWalk walk(vox, cells, job);
    ColumnScratch scratch;
    walk_column(walk, j, lanes, scratch);
    sums = std::move(scratch.sums);
    return true;
}

ChordTable voxel_chords(const Voxelization& vox, const Cells& cells, const ChordsJob& job, uint64_t max_bytes) {
    const VoxelTableWalk walk(vox, cells, job);
    const uint32_t m = uint32_t(cells.cells.size());
    const size_t channels = walk.channels;
    ChordTable table = chords_detail::new_table(m, channels, max_bytes);
    const uint32_t lanes = default_lanes();
    chords_detail::for_each_column(m, job, [&](uint32_t j) {
        thread_local ColumnScratch scratch;
        walk_column(walk, j, lanes, scratch);
        const uint64_t base = packed_count(j);
        for (uint32_t i = 0; i < j; ++i)
            for (size_t c = 0; c < channels; ++c)
                table.thickness[c][base + i] = float(scratch.sums[size_t(i) * channels + c]);
    });
    return table;
}

}  // namespace lucent
