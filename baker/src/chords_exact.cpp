// The exact chords engine (see chords.hpp for the method).
#include "lucent/baker/chords.hpp"

#include "chords_table.hpp"

#include "lucent/baker/error.hpp"
#include "lucent/baker/vec3.hpp"
#include "lucent/packed.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

// x86-64 with GCC: an AVX2 build of the traversal, chosen at run time (the
// rest of the library stays at the baseline instruction set). Clang does not
// take `#pragma GCC target`; it builds the baseline only.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define LUCENT_CHORDS_AVX2 1
#include <immintrin.h>
#else
#define LUCENT_CHORDS_AVX2 0
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#endif

namespace lucent {
namespace {

using i128 = __int128;

// Lattice coordinates lie in [-2^29, 2^29], so differences fit 31 bits, cross
// products of two differences 62 bits, and triple products 94 bits.
constexpr double lattice_half = double(1 << 29);
// Four lattice steps: a point computed on a face, then snapped, lies within
// two steps of the snapped face's plane.
constexpr double surface_steps = 4.0;

struct Lattice {
    Vec3 centre{};
    double scale = 1.0;  // a power of two, so snapping is one rounding

    Lattice() = default;
    explicit Lattice(const Grid& grid) {
        double half = 0.0;
        for (size_t a = 0; a < 3; ++a) {
            const double side = double(grid.dims[a]) * grid.voxel_size;
            centre[a] = grid.origin[a] + 0.5 * side;
            half = std::max(half, 0.5 * side);
        }
        if (!(half > 0.0) || !std::isfinite(half)) throw Error(Status::invalid_input, "the grid has no extent");
        // The largest power of two with half * scale <= 2^29 (a little room
        // is left for points on the box's faces rounded outwards).
        int e = 0;
        std::frexp((lattice_half * 0.99) / half, &e);
        scale = std::ldexp(1.0, e - 1);
    }
    std::array<int64_t, 3> snap(const Vec3& p) const {
        std::array<int64_t, 3> r{};
        for (size_t a = 0; a < 3; ++a) {
            const double v = std::nearbyint((p[a] - centre[a]) * scale);
            r[a] = int64_t(std::clamp(v, -lattice_half, lattice_half));
        }
        return r;
    }
};

struct Triangle {
    int32_t v[3][3];    // vertices, lattice
    int64_t n[3];       // (b - a) x (c - a), exact
    double nf[3];       // n rounded, for the tolerance test of chords in the plane
    double offset;      // nf . a
    double n_length;    // |n|
    uint16_t medium;
};

struct Node {
    float lo[3], hi[3];
    uint32_t first;  // inner: left child (right = first + 1); leaf: first triangle
    uint32_t count;  // 0 for inner nodes
};

// The binary hierarchy collapsed to four children a node, for traversal:
// half the levels, and the four boxes side by side in memory.
struct WideNode {
    float lo[3][4], hi[3][4];  // the children's boxes, by axis
    uint32_t child[4];         // inner: a WideNode; leaf: its first triangle
    uint32_t count[4];         // 0 for inner children, else the leaf's triangles
    uint32_t children;
};

constexpr uint32_t leaf_size = 4;
// Boxes grow by this many lattice steps on every side. Traversal runs in
// float, whose rounding of a slab distance is below 2^-22 of the lattice's
// size (256 steps); a generous margin keeps it conservative.
constexpr float box_margin = 8192.0f;

// Half the surface area of a box: the cost the SAH build and the collapse
// to wide nodes weigh boxes by.
double half_area(const float lo[3], const float hi[3]) {
    const double x = double(hi[0]) - lo[0], y = double(hi[1]) - lo[1], z = double(hi[2]) - lo[2];
    return x * y + y * z + z * x;
}

int sign_of(i128 v) { return (v > 0) - (v < 0); }
int sign_of(int64_t v) { return (v > 0) - (v < 0); }

// Sign of the Pluecker product of the line (p, d) and the edge a -> b, with
// A = a - p and B = b - p, for the line shifted by (e, e^2, e^3): the shift
// adds e w.x + e^2 w.y + e^3 w.z with w = d x (b - a). 0 only when the line
// is parallel to the edge (then it cannot cross the triangle's inside).
int edge_side(const int64_t d[3], const int64_t A[3], const int64_t B[3]) {
    const int64_t c0 = A[1] * B[2] - A[2] * B[1];
    const int64_t c1 = A[2] * B[0] - A[0] * B[2];
    const int64_t c2 = A[0] * B[1] - A[1] * B[0];
    const i128 s = i128(d[0]) * c0 + i128(d[1]) * c1 + i128(d[2]) * c2;
    if (s != 0) return sign_of(s);
    const int64_t e[3] = {B[0] - A[0], B[1] - A[1], B[2] - A[2]};
    const int64_t w0 = d[1] * e[2] - d[2] * e[1];
    if (w0 != 0) return sign_of(w0);
    const int64_t w1 = d[2] * e[0] - d[0] * e[2];
    if (w1 != 0) return sign_of(w1);
    return sign_of(d[0] * e[1] - d[1] * e[0]);
}

// A symbolic shift of every chord by delta = (e, e^2, e^3), e -> 0 (the
// same shift as edge_side's), also moves the chord's start off every plane:
// a crossing of the plane exactly at the start (num == 0) lies before or
// after it by the sign of n . delta, the sign of n's first non-zero part.
int shift_side(const int64_t n[3]) {
    return n[0] != 0 ? sign_of(n[0]) : n[1] != 0 ? sign_of(n[1]) : sign_of(n[2]);
}

struct LineCrossing {
    double t;
    int16_t delta;  // change of the winding number, going with t
    uint16_t medium;
};

struct Interval {
    double lo, hi;
    uint16_t medium;
};

// One chord of a fan: its direction and what its traversal found.
struct Ray {
    int64_t d[3];
    double df[3];  // d, and |d|, as doubles (exact: below 2^31)
    double dabs[3];
    std::vector<LineCrossing> crossings;
    std::vector<Interval> on_face;  // pieces of the chord lying in a face

    // Ready for a traversal along d, with nothing found yet.
    void aim(int64_t x, int64_t y, int64_t z) {
        d[0] = x;
        d[1] = y;
        d[2] = z;
        for (size_t a = 0; a < 3; ++a) {
            df[a] = double(d[a]);
            dabs[a] = std::fabs(df[a]);
        }
        crossings.clear();
        on_face.clear();
    }
};

// The part of the line p + t d, t in [0, 1], over the triangle, when the line
// lies in its plane: clipped against the three edges in the projection that
// drops the normal's largest axis. Appended to ray.on_face when not empty.
void add_face_overlap(const Triangle& tri, const int64_t P[3], const int64_t d[3], Ray& s) {
    size_t k = 0;
    for (size_t a = 1; a < 3; ++a)
        if (std::llabs(tri.n[a]) > std::llabs(tri.n[k])) k = a;
    const size_t u = (k + 1) % 3, w = (k + 2) % 3;
    const double f = tri.n[k] > 0 ? 1.0 : -1.0;
    double t0 = 0.0, t1 = 1.0;
    for (size_t e = 0; e < 3 && t0 < t1; ++e) {
        const int32_t* a = tri.v[e];
        const int32_t* b = tri.v[(e + 1) % 3];
        const double eu = double(b[u]) - a[u], ew = double(b[w]) - a[w];
        // f * orient2d(a, b, p + t d) >= 0 on the triangle's side.
        const double c0 = f * (eu * (double(P[w]) - a[w]) - ew * (double(P[u]) - a[u]));
        const double c1 = f * (eu * double(d[w]) - ew * double(d[u]));
        if (c1 == 0.0) {
            if (c0 < 0.0) return;
        } else if (c1 > 0.0) {
            t0 = std::max(t0, -c0 / c1);
        } else {
            t1 = std::min(t1, -c0 / c1);
        }
    }
    if (t1 > t0) s.on_face.push_back(Interval{t0, t1, tri.medium});
}


// Whether the shifted line from the origin along d crosses the triangle
// (V: its vertices relative to the origin; X[e] = V[e] x V[e + 1]), and the
// sign its three edge products then share. Exact.
bool exact_sides(const int64_t d[3], const int64_t V[3][3], const int64_t X[3][3], int& side0) {
    int first = 0;
    for (size_t e = 0; e < 3; ++e) {
        const i128 x = i128(d[0]) * X[e][0] + i128(d[1]) * X[e][1] + i128(d[2]) * X[e][2];
        const int side = x != 0 ? sign_of(x) : edge_side(d, V[e], V[(e + 1) % 3]);
        if (side == 0 || (e > 0 && side != first)) return false;
        first = side;
    }
    side0 = first;
    return true;
}

// Where a chord that crosses the triangle meets its plane: t = num / nd,
// num = n . (a - origin), nd = n . d. Whether that is after the (shifted)
// start is decided exactly: num and nd of one sign, or num == 0 and the
// shift's side. In double when both are clear of their rounding bounds
// (each product rounds below 2^-52 of itself), else in 128-bit integers.
struct CrossingPlane {
    double num_f, num_bound;
    CrossingPlane(const Triangle& tri, const int64_t V[3][3]) {
        num_f = tri.nf[0] * double(V[0][0]) + tri.nf[1] * double(V[0][1]) + tri.nf[2] * double(V[0][2]);
        num_bound = 1e-15 * (std::fabs(tri.nf[0] * double(V[0][0])) + std::fabs(tri.nf[1] * double(V[0][1])) +
                             std::fabs(tri.nf[2] * double(V[0][2])));
    }
    bool after_start(const Triangle& tri, const int64_t V[3][3], const Ray& ray, double& t) const {
        const double nd_f = tri.nf[0] * ray.df[0] + tri.nf[1] * ray.df[1] + tri.nf[2] * ray.df[2];
        const double nd_bound = 1e-15 * (std::fabs(tri.nf[0]) * ray.dabs[0] + std::fabs(tri.nf[1]) * ray.dabs[1] +
                                         std::fabs(tri.nf[2]) * ray.dabs[2]);
        if (std::fabs(num_f) > num_bound && std::fabs(nd_f) > nd_bound) {
            if ((num_f > 0) != (nd_f > 0)) return false;
            t = num_f / nd_f;
            return true;
        }
        const int64_t* d = ray.d;
        const i128 num = i128(tri.n[0]) * V[0][0] + i128(tri.n[1]) * V[0][1] + i128(tri.n[2]) * V[0][2];
        const i128 nd = i128(tri.n[0]) * d[0] + i128(tri.n[1]) * d[1] + i128(tri.n[2]) * d[2];
        const int after = num != 0 ? sign_of(num) * sign_of(nd) : -shift_side(tri.n) * sign_of(nd);
        if (after <= 0) return false;
        t = std::max(0.0, double(num) / double(nd));
        return true;
    }
};

// Chords traversed together (a mask bit each). 32 measured fastest on the
// bottle (4: 6.5 s, 8: 5.7, 16: 5.0, 32: 4.8 at N = 36 on one thread).
constexpr size_t packet = 32;
static_assert(packet <= 32 && packet % 8 == 0, "one 32-bit mask per packet, whole vectors");

struct StackEntry {
    uint32_t node;
    uint32_t mask;  // the rays that reach the node
};

struct FanScratch {
    std::vector<StackEntry> stack;
    Ray rays[packet];
    std::vector<Interval> inside;
    std::vector<int> winding;
    std::vector<int> start_winding;
};

}  // namespace

struct ChordTracer::Impl {
    Lattice lattice;
    size_t media = 0;
    std::vector<Triangle> triangles;  // in leaf order
    std::vector<Node> nodes;
    std::vector<WideNode> wide;  // nodes collapsed; wide[0] holds nodes[0]'s children
    uint32_t max_depth = 0;  // the traversal stack needs at most 3 max_depth + 1 entries

    void build(const std::vector<const Solid*>& solids, const Grid& grid);
    uint32_t collapse(uint32_t binary);
    uint32_t build_node(uint32_t self, std::vector<uint32_t>& ids, std::vector<std::array<float, 3>>& centroids,
                        const std::vector<Triangle>& tris, uint32_t begin, uint32_t end, std::vector<Triangle>& out,
                        uint32_t depth);
    bool use_avx2 = false;  // the CPU has AVX2: traverse_avx2()
    void traverse(const int64_t P[3], FanScratch& s, size_t count) const;
    void traverse_baseline(const int64_t P[3], FanScratch& s, size_t count) const;
#if LUCENT_CHORDS_AVX2
    void traverse_avx2(const int64_t P[3], FanScratch& s, size_t count) const;
#endif
    void start_winding(const int64_t P[3], FanScratch& s) const;
    void fan(const Vec3& origin, const Vec3* targets, size_t count, bool merged, double* out, FanScratch& s) const;
    void sweep(Ray& ray, bool merged, double chord_length, double* result, FanScratch& s) const;
};

void ChordTracer::Impl::build(const std::vector<const Solid*>& solids, const Grid& grid) {
    lattice = Lattice(grid);
    media = solids.size();
    if (media > 0xFFFF) throw Error(Status::unsupported, "too many media");
    std::vector<Triangle> tris;
    for (size_t m = 0; m < solids.size(); ++m) {
        const Solid& s = *solids[m];
        for (const auto& t : s.triangles) {
            Triangle tri{};
            for (size_t k = 0; k < 3; ++k) {
                const auto v = lattice.snap(s.points[t[k]]);
                for (size_t a = 0; a < 3; ++a) tri.v[k][a] = int32_t(v[a]);
            }
            int64_t e1[3], e2[3];
            for (size_t a = 0; a < 3; ++a) {
                e1[a] = int64_t(tri.v[1][a]) - tri.v[0][a];
                e2[a] = int64_t(tri.v[2][a]) - tri.v[0][a];
            }
            tri.n[0] = e1[1] * e2[2] - e1[2] * e2[1];
            tri.n[1] = e1[2] * e2[0] - e1[0] * e2[2];
            tri.n[2] = e1[0] * e2[1] - e1[1] * e2[0];
            // A triangle degenerate after snapping is crossed by no shifted
            // line and lies in no plane: it cannot change the result.
            if (tri.n[0] == 0 && tri.n[1] == 0 && tri.n[2] == 0) continue;
            for (size_t a = 0; a < 3; ++a) tri.nf[a] = double(tri.n[a]);
            tri.offset = tri.nf[0] * tri.v[0][0] + tri.nf[1] * tri.v[0][1] + tri.nf[2] * tri.v[0][2];
            tri.n_length = std::sqrt(tri.nf[0] * tri.nf[0] + tri.nf[1] * tri.nf[1] + tri.nf[2] * tri.nf[2]);
            tri.medium = uint16_t(m);
            tris.push_back(tri);
        }
    }
    if (tris.size() >= (uint64_t(1) << 31)) throw Error(Status::unsupported, "too many triangles");
    std::vector<uint32_t> ids(tris.size());
    std::vector<std::array<float, 3>> centroids(tris.size());
    for (uint32_t i = 0; i < tris.size(); ++i) {
        ids[i] = i;
        for (size_t a = 0; a < 3; ++a)
            centroids[i][a] = float((double(tris[i].v[0][a]) + tris[i].v[1][a] + tris[i].v[2][a]) / 3.0);
    }
    triangles.reserve(tris.size());
    nodes.reserve(2 * tris.size() / leaf_size + 2);
    if (tris.empty()) return;
    nodes.emplace_back();
    build_node(0, ids, centroids, tris, 0, uint32_t(tris.size()), triangles, 0);
    if (nodes[0].count == 0) collapse(0);
}

// The wide node of binary inner node `binary`: its children, and while there
// are fewer than four, the inner child with the largest box replaced by its
// two (a fixed rule, so the tree is deterministic).
uint32_t ChordTracer::Impl::collapse(uint32_t binary) {
    const uint32_t self = uint32_t(wide.size());
    wide.emplace_back();
    uint32_t kids[4] = {nodes[binary].first, nodes[binary].first + 1, 0, 0};
    uint32_t n = 2;
    auto area = [&](uint32_t b) { return half_area(nodes[b].lo, nodes[b].hi); };
    while (n < 4) {
        int pick = -1;
        for (uint32_t k = 0; k < n; ++k)
            if (nodes[kids[k]].count == 0 && (pick < 0 || area(kids[k]) > area(kids[size_t(pick)]))) pick = int(k);
        if (pick < 0) break;
        const uint32_t b = kids[size_t(pick)];
        kids[size_t(pick)] = nodes[b].first;
        kids[n++] = nodes[b].first + 1;
    }
    for (uint32_t k = 0; k < n; ++k) {
        const Node& x = nodes[kids[k]];
        for (size_t a = 0; a < 3; ++a) {
            wide[self].lo[a][k] = x.lo[a];
            wide[self].hi[a][k] = x.hi[a];
        }
        if (x.count == 0) {
            const uint32_t c = collapse(kids[k]);  // may move wide: index again below
            wide[self].child[k] = c;
            wide[self].count[k] = 0;
        } else {
            wide[self].child[k] = x.first;
            wide[self].count[k] = x.count;
        }
    }
    wide[self].children = n;
    return self;
}

// Builds the subtree of ids[begin, end) into nodes[self] (already
// allocated), splitting by the surface area heuristic over 16 bins of
// centroids on each axis. Deterministic (no threads, stable ties).
uint32_t ChordTracer::Impl::build_node(uint32_t self, std::vector<uint32_t>& ids,
                                       std::vector<std::array<float, 3>>& centroids, const std::vector<Triangle>& tris,
                                       uint32_t begin, uint32_t end, std::vector<Triangle>& out, uint32_t depth) {
    max_depth = std::max(max_depth, depth);
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    float clo[3] = {INFINITY, INFINITY, INFINITY}, chi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (uint32_t k = begin; k < end; ++k) {
        const Triangle& t = tris[ids[k]];
        for (size_t a = 0; a < 3; ++a) {
            for (size_t v = 0; v < 3; ++v) {
                lo[a] = std::min(lo[a], float(t.v[v][a]));
                hi[a] = std::max(hi[a], float(t.v[v][a]));
            }
            clo[a] = std::min(clo[a], centroids[ids[k]][a]);
            chi[a] = std::max(chi[a], centroids[ids[k]][a]);
        }
    }
    for (size_t a = 0; a < 3; ++a) {
        nodes[self].lo[a] = lo[a] - box_margin;
        nodes[self].hi[a] = hi[a] + box_margin;
    }
    const uint32_t n = end - begin;
    if (n <= leaf_size) {
        nodes[self].first = uint32_t(out.size());
        nodes[self].count = n;
        for (uint32_t k = begin; k < end; ++k) out.push_back(tris[ids[k]]);
        return self;
    }
    constexpr int bins = 16;
    auto bin_of = [&](uint32_t id, int axis) {
        const float extent = chi[axis] - clo[axis];
        const int b = int(float(bins) * (centroids[id][axis] - clo[axis]) / extent);
        return std::clamp(b, 0, bins - 1);
    };
    double best = INFINITY;
    int best_axis = -1, best_split = -1;
    for (int axis = 0; axis < 3; ++axis) {
        if (!(chi[axis] - clo[axis] > 0.0f)) continue;
        uint32_t count[bins] = {};
        float blo[bins][3], bhi[bins][3];
        for (int b = 0; b < bins; ++b)
            for (size_t a = 0; a < 3; ++a) {
                blo[b][a] = INFINITY;
                bhi[b][a] = -INFINITY;
            }
        for (uint32_t k = begin; k < end; ++k) {
            const int b = bin_of(ids[k], axis);
            ++count[b];
            const Triangle& t = tris[ids[k]];
            for (size_t a = 0; a < 3; ++a)
                for (size_t v = 0; v < 3; ++v) {
                    blo[b][a] = std::min(blo[b][a], float(t.v[v][a]));
                    bhi[b][a] = std::max(bhi[b][a], float(t.v[v][a]));
                }
        }
        double left_cost[bins] = {};
        float l[3] = {INFINITY, INFINITY, INFINITY}, h[3] = {-INFINITY, -INFINITY, -INFINITY};
        uint32_t c = 0;
        for (int b = 0; b < bins - 1; ++b) {
            c += count[b];
            for (size_t a = 0; a < 3; ++a) {
                l[a] = std::min(l[a], blo[b][a]);
                h[a] = std::max(h[a], bhi[b][a]);
            }
            left_cost[b] = c ? half_area(l, h) * c : 0.0;
        }
        for (size_t a = 0; a < 3; ++a) {
            l[a] = INFINITY;
            h[a] = -INFINITY;
        }
        c = 0;
        for (int b = bins - 1; b > 0; --b) {
            c += count[b];
            for (size_t a = 0; a < 3; ++a) {
                l[a] = std::min(l[a], blo[b][a]);
                h[a] = std::max(h[a], bhi[b][a]);
            }
            const double cost = left_cost[b - 1] + (c ? half_area(l, h) * c : 0.0);
            if (c < n && c > 0 && cost < best) {
                best = cost;
                best_axis = axis;
                best_split = b;
            }
        }
    }
    uint32_t mid = begin + n / 2;  // all centroids in one bin: split the list
    if (best_axis >= 0) {
        auto it = std::stable_partition(ids.begin() + begin, ids.begin() + end,
                                        [&](uint32_t id) { return bin_of(id, best_axis) < best_split; });
        mid = uint32_t(it - ids.begin());
        if (mid == begin || mid == end) mid = begin + n / 2;
    }
    // Children are allocated as a pair, so the right one is always left + 1.
    const uint32_t left = uint32_t(nodes.size());
    nodes.emplace_back();
    nodes.emplace_back();
    nodes[self].first = left;
    nodes[self].count = 0;
    build_node(left, ids, centroids, tris, begin, mid, out, depth + 1);
    build_node(left + 1, ids, centroids, tris, mid, end, out, depth + 1);
    return self;
}

// The traversal in two builds of one source (chords_traverse.inc): the
// baseline (SSE2 on x86-64, one float elsewhere) and, on x86-64, AVX2, chosen
// at run time where the CPU has it (about 1.2x on the bottle). The AVX2
// build enables no FMA, so the double arithmetic it inlines from the exact
// path rounds exactly as the baseline's: a table is the same on every machine.
#if defined(__SSE2__)
#define LV __m128
#define LW 4
#define LW_MASK 15u
#define L_SET1 _mm_set1_ps
#define L_LOAD _mm_load_ps
#define L_ADD _mm_add_ps
#define L_SUB _mm_sub_ps
#define L_MUL _mm_mul_ps
#define L_MIN _mm_min_ps
#define L_MAX _mm_max_ps
#define L_AND _mm_and_ps
#define L_OR _mm_or_ps
#define L_CMPLE _mm_cmple_ps
#define L_CMPLT _mm_cmplt_ps
#define L_CMPGT _mm_cmpgt_ps
#define L_MOVEMASK _mm_movemask_ps
#define L_ZERO _mm_setzero_ps
#define L_ONES() _mm_castsi128_ps(_mm_set1_epi32(-1))
#else
#define LV float
#define LW 1
#define LW_MASK 1u
#define L_SET1(x) (x)
#define L_LOAD(p) (*(p))
#define L_ADD(a, b) ((a) + (b))
#define L_SUB(a, b) ((a) - (b))
#define L_MUL(a, b) ((a) * (b))
#define L_MIN(a, b) std::min(a, b)
#define L_MAX(a, b) std::max(a, b)
#define L_AND(a, b) ((a) * (b))
#define L_OR(a, b) std::max(a, b)
#define L_CMPLE(a, b) ((a) <= (b) ? 1.0f : 0.0f)
#define L_CMPLT(a, b) ((a) < (b) ? 1.0f : 0.0f)
#define L_CMPGT(a, b) ((a) > (b) ? 1.0f : 0.0f)
#define L_MOVEMASK(m) ((m) != 0.0f ? 1 : 0)
#define L_ZERO() 0.0f
#define L_ONES() 1.0f
#endif
#define LUCENT_TRAVERSE traverse_baseline
#include "chords_traverse.inc"

#if LUCENT_CHORDS_AVX2
#pragma GCC push_options
#pragma GCC target("avx2")
#define LV __m256
#define LW 8
#define LW_MASK 255u
#define L_SET1 _mm256_set1_ps
#define L_LOAD _mm256_load_ps
#define L_ADD _mm256_add_ps
#define L_SUB _mm256_sub_ps
#define L_MUL _mm256_mul_ps
#define L_MIN _mm256_min_ps
#define L_MAX _mm256_max_ps
#define L_AND _mm256_and_ps
#define L_OR _mm256_or_ps
#define L_CMPLE(a, b) _mm256_cmp_ps(a, b, _CMP_LE_OQ)
#define L_CMPLT(a, b) _mm256_cmp_ps(a, b, _CMP_LT_OQ)
#define L_CMPGT(a, b) _mm256_cmp_ps(a, b, _CMP_GT_OQ)
#define L_MOVEMASK _mm256_movemask_ps
#define L_ZERO _mm256_setzero_ps
#define L_ONES() _mm256_castsi256_ps(_mm256_set1_epi32(-1))
#define LUCENT_TRAVERSE traverse_avx2
#include "chords_traverse.inc"
#pragma GCC pop_options
#endif

void ChordTracer::Impl::traverse(const int64_t P[3], FanScratch& s, size_t count) const {
#if LUCENT_CHORDS_AVX2
    if (use_avx2) {
        traverse_avx2(P, s, count);
        return;
    }
#endif
    traverse_baseline(P, s, count);
}

// The winding number of each medium at the (shifted) origin P: minus the
// sum of the crossings of a ray from P to past every triangle.
void ChordTracer::Impl::start_winding(const int64_t P[3], FanScratch& s) const {
    Ray& ray = s.rays[0];
    // Straight up to the lattice's top face, past every triangle.
    ray.aim(0, 0, int64_t(lattice_half) - P[2]);
    s.start_winding.assign(media, 0);
    if (ray.d[2] <= 0 || triangles.empty()) return;
    traverse(P, s, 1);
    for (const LineCrossing& c : ray.crossings) s.start_winding[c.medium] -= c.delta;
}

void ChordTracer::Impl::fan(const Vec3& origin, const Vec3* targets, size_t count, bool merged, double* out,
                            FanScratch& s) const {
    const size_t outputs = merged ? 1 : media;
    std::fill(out, out + count * outputs, 0.0);
    if (triangles.empty() || count == 0) return;
    const auto Po = lattice.snap(origin);
    const int64_t P[3] = {Po[0], Po[1], Po[2]};
    start_winding(P, s);
    for (size_t first = 0; first < count; first += packet) {
        const size_t n = std::min(packet, count - first);
        for (size_t r = 0; r < n; ++r) {
            const auto Q = lattice.snap(targets[first + r]);
            s.rays[r].aim(Q[0] - P[0], Q[1] - P[1], Q[2] - P[2]);
        }
        traverse(P, s, n);
        for (size_t r = 0; r < n; ++r) {
            Ray& ray = s.rays[r];
            if (ray.d[0] == 0 && ray.d[1] == 0 && ray.d[2] == 0) continue;
            const size_t target = first + r;
            sweep(ray, merged, length(sub(targets[target], origin)), out + target * outputs, s);
        }
    }
}

// The thickness of one chord from its crossings (any order) and its pieces
// in faces: the crossings sorted (by t, then medium and sign, a total order,
// so the sums do not depend on the order they were found in), then swept
// from the start's winding numbers.
void ChordTracer::Impl::sweep(Ray& ray, bool merged, double chord_length, double* result, FanScratch& s) const {
    const size_t outputs = merged ? 1 : media;
    std::vector<LineCrossing>& crossings = ray.crossings;
    const std::vector<Interval>& on_face = ray.on_face;
    std::sort(crossings.begin(), crossings.end(), [](const LineCrossing& a, const LineCrossing& b) {
        if (a.t != b.t) return a.t < b.t;
        if (a.medium != b.medium) return a.medium < b.medium;
        return a.delta < b.delta;
    });
    s.winding = s.start_winding;
    size_t nonzero = 0;
    for (int w : s.winding) nonzero += w != 0;
    s.inside.clear();
    auto emit = [&](double a, double b) {
        b = std::min(b, 1.0);
        if (!(b > a) || nonzero == 0) return;
        if (merged) {
            s.inside.push_back(Interval{a, b, 0});
        } else {
            for (size_t m = 0; m < media; ++m)
                if (s.winding[m] != 0) s.inside.push_back(Interval{a, b, uint16_t(m)});
        }
    };
    double prev = 0.0;
    for (const LineCrossing& c : crossings) {
        emit(prev, c.t);
        int& w = s.winding[c.medium];
        const bool was = w != 0;
        w += c.delta;
        nonzero = nonzero - size_t(was) + size_t(w != 0);
        prev = c.t;
    }
    emit(prev, 1.0);
    if (on_face.empty()) {
        for (const Interval& i : s.inside) result[i.medium] += i.hi - i.lo;
    } else {
        // Pieces in a face are inside too: the union, per output.
        for (Interval i : on_face) {
            if (merged) i.medium = 0;
            s.inside.push_back(i);
        }
        std::sort(s.inside.begin(), s.inside.end(), [](const Interval& a, const Interval& b) {
            if (a.medium != b.medium) return a.medium < b.medium;
            return a.lo != b.lo ? a.lo < b.lo : a.hi < b.hi;
        });
        for (size_t k = 0; k < s.inside.size();) {
            const uint16_t m = s.inside[k].medium;
            const double a = s.inside[k].lo;
            double b = s.inside[k].hi;
            for (++k; k < s.inside.size() && s.inside[k].medium == m && s.inside[k].lo <= b; ++k)
                b = std::max(b, s.inside[k].hi);
            result[m] += b - a;
        }
    }
    for (size_t m = 0; m < outputs; ++m) result[m] = std::min(1.0, result[m]) * chord_length;
}


ChordTracer::ChordTracer(const std::vector<const Solid*>& solids, const Grid& grid) : impl_(new Impl) {
    impl_->build(solids, grid);
#if LUCENT_CHORDS_AVX2
    // LUCENT_NO_AVX2 set (to anything) keeps the baseline build, for the test
    // that compares the two and for timing them.
    impl_->use_avx2 = __builtin_cpu_supports("avx2") && std::getenv("LUCENT_NO_AVX2") == nullptr;
#endif
}
ChordTracer::~ChordTracer() = default;
size_t ChordTracer::media() const { return impl_->media; }
double ChordTracer::surface_tolerance() const { return surface_steps / impl_->lattice.scale; }
double chord_surface_tolerance(const Grid& grid) { return surface_steps / Lattice(grid).scale; }

void ChordTracer::thickness(const Vec3& p, const Vec3& q, bool merged, double* out) const {
    fan(p, &q, 1, merged, out);
}

void ChordTracer::fan(const Vec3& origin, const Vec3* targets, size_t count, bool merged, double* out) const {
    thread_local FanScratch scratch;
    impl_->fan(origin, targets, count, merged, out, scratch);
}

ChordTable exact_chords(const std::vector<const Solid*>& solids, const Cells& cells, const ChordsJob& job,
                        uint64_t max_bytes) {
    const uint32_t m = uint32_t(cells.cells.size());
    const size_t channels = job.merge_media ? 1 : solids.size();
    ChordTable table = chords_detail::new_table(m, channels, max_bytes);
    const ChordTracer tracer(solids, cells.grid);
    std::vector<Vec3> points(m);
    for (uint32_t i = 0; i < m; ++i) points[i] = cells.cells[i].endpoint(job.endpoints);
    // Column j: one fan from point j.
    chords_detail::for_each_column(m, job, [&](uint32_t j) {
        thread_local std::vector<double> out;
        out.resize(std::max<size_t>(size_t(j) * channels, 1));
        tracer.fan(points[j], points.data(), j, job.merge_media, out.data());
        const uint64_t base = packed_count(j);
        for (uint32_t i = 0; i < j; ++i)
            for (size_t c = 0; c < channels; ++c) table.thickness[c][base + i] = float(out[size_t(i) * channels + c]);
    });
    return table;
}

}  // namespace lucent
