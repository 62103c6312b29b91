// The exact chords engine (see chords.hpp for the method).
#include "lucent/baker/chords.hpp"

#include "chords_table.hpp"
#include "hull_faces.hpp"
#include "lattice_plane.hpp"

#include "lucent/baker/error.hpp"
#include "lucent/baker/vec3.hpp"
#include "lucent/packed.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <numeric>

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
// The in-plane test of a flat face (FaceRegion), made on one of its
// triangles' planes, a thousandth of a step inside the tolerance: every
// triangle of the face computes a point's distance to their common plane
// within 1e-5 steps of the others (the products' rounding at 2^-53 of
// |n| 2^30), so each of them would find the point in the plane too.
constexpr double face_steps = surface_steps - 1e-3;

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

// A triangle as the build makes it.
struct Triangle {
    int32_t v[3][3];    // vertices, lattice
    int64_t n[3];       // (b - a) x (c - a), exact
    double nf[3];       // n rounded, for the tolerance test of chords in the plane
    double offset;      // nf . a
    double n_length;    // |n|
    uint16_t medium;
    int8_t hull;        // hull_face_triangles()' sign
    uint32_t hull_plane;  // and plane
};

// What the exact tests read of a triangle, one cache line: a traversal
// reads it only for the chords its leaf's filter could not rule out.
struct alignas(64) ExactTriangle {
    int32_t v[3][3];  // vertices, lattice
    uint16_t medium;
    int64_t n[3];     // (b - a) x (c - a), exact; as doubles, exact below 2^53 or rounded once
};
static_assert(sizeof(ExactTriangle) == 64, "one cache line");

// What the test of a chord's start against a triangle's plane reads, for
// the triangles whose plane passes near the origin in float.
struct TrianglePlane {
    double nf[3];    // n rounded
    double offset;   // nf . a
    double n_length; // |n|
};

// What the float filter of a leaf needs of its triangles, independent of
// the fan's origin, so a visit reads 336 bytes for four triangles (lanes;
// lanes past the leaf's count are zero). Edge e runs from vertex e to e + 1;
// for a line through P along d, the edge's Pluecker product
// d . ((a - P) x (b - P)) equals d . m + e . (P x d) with m = a x b and
// e = b - a. Edge 2's m and e follow from the others' (m0 + m1 + m2 = n,
// e0 + e1 + e2 = 0), computed in float at each visit. In float the product's
// error stays below 1.5e-6 (|d| max|m| + |P x d| max|e|): inputs and
// products rounded once, six terms summed, edge 2's m and e two roundings
// more, under 12 ulps of the terms' magnitudes, which Cauchy-Schwarz bounds
// by those norms. The plane's normal n lets the filter rule out crossings
// before the start or past the end: n . d in float is within 1e-6 |n| |d|,
// and dp = n . P - n . a within plane_error.
struct LeafFilter {
    alignas(16) float m[2][3][4];    // [edge][axis][lane]: a x b, edges 0 and 1
    alignas(16) float e[2][3][4];    // b - a, edges 0 and 1
    alignas(16) float n[3][4];       // the normal
    alignas(16) float m_bound[4];    // 1.5e-6 max |m|
    alignas(16) float e_bound[4];    // 1.5e-6 max |e|
    alignas(16) float n_bound[4];    // 1e-6 |n|
    alignas(16) float offset[4];     // n . a
    alignas(16) float plane_error[4];  // float dp's error: 1e-6 (|n|_1 2^29 + |n . a|)
    alignas(16) float plane_near[4];   // plane_error + the on-plane tolerance, 4 |n|, with room
};

struct Node {
    float lo[3], hi[3];
    uint32_t first;  // inner: left child (right = first + 1); leaf: first triangle
    uint32_t count;  // 0 for inner nodes
    uint32_t leaf;   // leaves: the leaf's number (its LeafFilter)
};

// The binary hierarchy collapsed to four children a node, for traversal:
// half the levels, and the four boxes side by side in memory (128 bytes).
// A node with fewer children has empty slots no chord meets (collapse()).
struct WideNode {
    float lo[3][4], hi[3][4];  // the children's boxes, by axis
    uint32_t child[4];         // inner: a WideNode; leaf: its first triangle
    uint32_t count[4];         // 0 for inner children, else the leaf's triangles | its number << 3
};
static_assert(sizeof(WideNode) == 128, "two cache lines a node");

constexpr uint32_t leaf_size = 4;
// Where a WideNode's empty slots put their box (collapse()).
constexpr float empty_slot_at = 3e37f;
// Boxes grow by this many lattice steps on every side. Traversal runs in
// float, whose rounding of a slab distance is below 2^-22 of the lattice's
// size (256 steps); a generous margin keeps it conservative.
constexpr float box_margin = 8192.0f;
// The box tests' t range, [-box_t_margin, 1 + box_t_margin] unless a ray's
// start says more (Ray::t_start).
constexpr float box_t_margin = 1e-3f;

// Half the surface area of a box: the cost the SAH build and the collapse
// to wide nodes weigh boxes by.
double half_area(const float lo[3], const float hi[3]) {
    const double x = double(hi[0]) - lo[0], y = double(hi[1]) - lo[1], z = double(hi[2]) - lo[2];
    return x * y + y * z + z * x;
}

// Asks for the cache lines of an object (or array) of `bytes` ahead of its
// use: one prefetch every 64 bytes from p, and one for its last byte (an
// object that starts inside a line can reach one line more than bytes / 64).
inline void prefetch_bytes(const void* p, size_t bytes) {
    const char* c = static_cast<const char*>(p);
    for (size_t b = 0; b < bytes; b += 64) __builtin_prefetch(c + b);
    if (bytes > 0) __builtin_prefetch(c + bytes - 1);
}

int sign_of(i128 v) { return (v > 0) - (v < 0); }
int sign_of(int64_t v) { return (v > 0) - (v < 0); }

// The sign the shifted line gives an edge a -> b that the line (p, d)
// meets (a zero Pluecker product): the shift by (e, e^2, e^3) adds
// e w.x + e^2 w.y + e^3 w.z with w = d x (b - a), so the sign is w's first
// non-zero part's. 0 only when the line is parallel to the edge (then it
// cannot cross the triangle's inside). |d|, |b - a| <= 2^30: exact in 64 bits.
int shifted_edge_side(const int64_t d[3], const int64_t ba[3]) {
    const int64_t w0 = d[1] * ba[2] - d[2] * ba[1];
    if (w0 != 0) return sign_of(w0);
    const int64_t w1 = d[2] * ba[0] - d[0] * ba[2];
    if (w1 != 0) return sign_of(w1);
    return sign_of(d[0] * ba[1] - d[1] * ba[0]);
}

// A symbolic shift of every chord by delta = (e, e^2, e^3), e -> 0 (the
// same shift as edge_side's), also moves the chord's start off every plane:
// a crossing of the plane exactly at the start (num == 0) lies before or
// after it by the sign of n . delta, the sign of n's first non-zero part.
int shift_side(const int64_t n[3]) {
    return n[0] != 0 ? sign_of(n[0]) : n[1] != 0 ? sign_of(n[1]) : sign_of(n[2]);
}

// Which vertex of the triangle is P (0, 1 or 2), or 3 when none is.
size_t vertex_index(const ExactTriangle& tri, const int64_t P[3]) {
    size_t v = 0;
    while (v < 3 && (tri.v[v][0] != P[0] || tri.v[v][1] != P[1] || tri.v[v][2] != P[2])) ++v;
    return v;
}
bool has_vertex(const ExactTriangle& tri, const int64_t P[3]) { return vertex_index(tri, P) < 3; }

struct LineCrossing {
    double t;
    int16_t delta;  // change of the winding number, going with t
    uint16_t medium;
};

struct Interval {
    double lo, hi;
    uint16_t medium;
};

// Appends to a crossing or interval list, its fields stored in place: a
// record built on the stack and copied in is read back by one wide load
// from narrower stores, which cannot be forwarded (perf: the copy was 3.7%
// of a bottle bake's samples, three quarters of them on that load).
inline void add_crossing(std::vector<LineCrossing>& list, double t, int delta, uint16_t medium) {
    LineCrossing& c = list.emplace_back();
    c.t = t;
    c.delta = int16_t(delta);
    c.medium = medium;
}
inline void add_interval(std::vector<Interval>& list, double lo, double hi, uint16_t medium) {
    Interval& i = list.emplace_back();
    i.lo = lo;
    i.hi = hi;
    i.medium = medium;
}

// One chord of a fan: its direction and what its traversal found.
struct Ray {
    int64_t d[3];
    double df[3];  // d, and |d|, as doubles (exact: below 2^31)
    double dabs[3];
    std::vector<LineCrossing> crossings;
    std::vector<Interval> on_face;  // pieces of the chord lying in a face
    // 1 - eta: crossings past t = 1 - eta can only be at the end (t = 1), as
    // every triangle without the end as a vertex lies farther from it than
    // 2 eta |d| (ChordTracer::end_clearances()). 1 when that is not known.
    float end_scale = 1.0f;
    // Where the box tests start. The triangles with the origin as a vertex
    // are decided before the traversal, for every chord (ring_crossings());
    // every other one lies farther from the origin than twice its clearance
    // (end_clearances(), start_clearance here), so the chord crosses none
    // before t = 2 start_clearance / |d|, and half that absorbs t_start's
    // rounding to float. A piece of the chord in a face can begin nearer
    // (the on-plane tolerance puts it up to 7 steps off its triangle, 17
    // from the triangle at t_start when it ends before t_start), which the
    // boxes' widening by 8192 steps covers, as it covers the slab test's
    // rounding (below 300 steps). -box_t_margin when the clearance is below
    // a step.
    float t_start = -box_t_margin;
    // Where they end: end_scale, where the chord's end has a clearance of a
    // step or more, else 1 + box_t_margin. The triangles with the end as a
    // vertex change no part of the chord (see traverse()) unless it lies in
    // the plane of one and runs over it, and then it does so from that
    // triangle's far edge on, at least twice the clearance from the end
    // (clearance()), or from its start when that is over the triangle too:
    // either way the box test still meets it before end_scale. Every other
    // triangle lies beyond that too. So the leaves at the end, which every
    // chord of a fan entered, are left out as the origin's are.
    float t_end = 1.0f + box_t_margin;
    double length = 0.0;  // |d|
    // The media (of the first 64) whose flat face holds the chord all the
    // way (Impl::media_in_faces()), where it lies in such a face of some
    // media but not all: inside along all of its length in those, so their
    // pieces in faces are not collected and sweep() gives them the chord's
    // length; the traversal is for the others.
    uint64_t full_media = 0;

    // Ready for a traversal along d, with nothing found yet.
    void aim(int64_t x, int64_t y, int64_t z, float end_clearance, float start_clearance) {
        d[0] = x;
        d[1] = y;
        d[2] = z;
        for (size_t a = 0; a < 3; ++a) {
            df[a] = double(d[a]);
            dabs[a] = std::fabs(df[a]);
        }
        crossings.clear();
        on_face.clear();
        full_media = 0;
        length = std::sqrt(df[0] * df[0] + df[1] * df[1] + df[2] * df[2]);
        end_scale = length > 0.0 ? float(1.0 - std::min(0.5, double(end_clearance) / length)) : 1.0f;
        t_end = end_clearance >= 1.0f && length > 0.0 ? end_scale : 1.0f + box_t_margin;
        // Both ends' clearances can exceed a short chord (t_start past
        // t_end): no triangle is then crossed, but a chord under about 14
        // steps can still lie in a plane within the tolerance, over a
        // triangle clear of both ends; every widened box holding that
        // triangle holds all of the chord, so one t of it is enough.
        t_start = start_clearance >= 1.0f && length > 0.0 ? float(std::min(1.0, double(start_clearance) / length))
                                                          : -box_t_margin;
        t_end = std::max(t_end, t_start);
    }
};

// The axis a face's projection drops: its normal's largest (the first of
// equals), which the in-plane tests (InPlane) and the flat faces
// (build_regions()) share.
size_t dropped_axis(const int64_t n[3]) {
    size_t k = 0;
    for (size_t a = 1; a < 3; ++a)
        if (std::llabs(n[a]) > std::llabs(n[k])) k = a;
    return k;
}

// A triangle's edges in the projection that drops its normal's largest
// axis, oriented so that its inside is on their left: what
// add_face_overlap() and in_plane_point_on() test points of its plane
// against, exactly in 64 bits (every factor is a lattice difference,
// below 2^31, so each product is below 2^62 and each difference fits 63
// bits).
struct InPlane {
    size_t u, w;
    int64_t sign;  // the normal's sign along the dropped axis
    explicit InPlane(const ExactTriangle& tri) {
        const size_t k = dropped_axis(tri.n);
        u = (k + 1) % 3;
        w = (k + 2) % 3;
        sign = tri.n[k] > 0 ? 1 : -1;
    }
    // sign * orient2d(a, b, q) for edge a -> b: >= 0 on the inside.
    int64_t side(const int32_t* a, const int32_t* b, const int64_t q[3]) const {
        return sign * ((int64_t(b[u]) - a[u]) * (q[w] - a[w]) - (int64_t(b[w]) - a[w]) * (q[u] - a[u]));
    }
    // How side() of q + t d grows with t.
    int64_t slope(const int32_t* a, const int32_t* b, const int64_t d[3]) const {
        return sign * ((int64_t(b[u]) - a[u]) * d[w] - (int64_t(b[w]) - a[w]) * d[u]);
    }
};

// A point's n . x - n . a against a triangle's plane in double, as every
// in-plane test computes it (the traversal's, the ring's, the flat faces').
inline double plane_dp(const TrianglePlane& plane, const double x[3]) {
    return plane.nf[0] * x[0] + plane.nf[1] * x[1] + plane.nf[2] * x[2] - plane.offset;
}

// The chord's end's, from its start's dp and d (nf: the plane's n rounded).
inline double plane_dq(const double nf[3], double dp, const double df[3]) {
    return dp + nf[0] * df[0] + nf[1] * df[1] + nf[2] * df[2];
}

// The part of the line p + t d, t in [0, 1], over the triangle, when the line
// lies in its plane: clipped against the three edges in the projection that
// drops the normal's largest axis. Appended to ray.on_face when not empty.
void add_face_overlap(const ExactTriangle& tri, const int64_t P[3], const int64_t d[3], Ray& s) {
    if (tri.medium < 64 && ((s.full_media >> tri.medium) & 1) != 0) return;  // the whole chord already
    const InPlane edges(tri);
    double t0 = 0.0, t1 = 1.0;
    for (size_t e = 0; e < 3 && t0 < t1; ++e) {
        const int32_t* a = tri.v[e];
        const int32_t* b = tri.v[(e + 1) % 3];
        // The side of p + t d, c0 + t c1 >= 0 on the triangle's, exactly
        // (InPlane): two triangles sharing an edge get the same t for it
        // (their c0 and c1 are negated), so their pieces meet without a
        // gap, and an edge ending at the chord's end gives t = 1 exactly,
        // so a chord that only touches a triangle at its end vertex gets no
        // piece of it. (In double, the products' rounding had left gaps
        // along a face's diagonal and slivers at the end.)
        const int64_t c0 = edges.side(a, b, P);
        const int64_t c1 = edges.slope(a, b, d);
        if (c1 == 0) {
            if (c0 < 0) return;
        } else if (c1 > 0) {
            t0 = std::max(t0, double(-c0) / double(c1));
        } else {
            t1 = std::min(t1, double(-c0) / double(c1));
        }
    }
    if (t1 > t0) add_interval(s.on_face, t0, t1, tri.medium);
}

// Whether the lattice point q, which lies in the triangle's plane exactly,
// lies in the closed triangle: on the inside of (or on) each edge (InPlane).
bool in_plane_point_on(const ExactTriangle& tri, const int64_t q[3]) {
    const InPlane edges(tri);
    for (size_t e = 0; e < 3; ++e)
        if (edges.side(tri.v[e], tri.v[(e + 1) % 3], q) < 0) return false;
    return true;
}

// The chord's piece in the triangle when it lies in the plane within the
// tolerance: dp is the origin's n . P - n . a in double (TrianglePlane),
// dq the end's.
void add_if_in_plane(const ExactTriangle& tri, const TrianglePlane& plane, double dp, const int64_t P[3], Ray& ray) {
    if (std::fabs(plane_dq(plane.nf, dp, ray.df)) <= surface_steps * plane.n_length) add_face_overlap(tri, P, ray.d, ray);
}


// X[e] = V[e] x V[e + 1], what exact_sides() takes of a triangle's
// vertices relative to the origin (lattice differences: 62 bits each).
inline void edge_products(const int64_t V[3][3], int64_t X[3][3]) {
    for (size_t e = 0; e < 3; ++e) {
        const int64_t* A = V[e];
        const int64_t* B = V[(e + 1) % 3];
        X[e][0] = A[1] * B[2] - A[2] * B[1];
        X[e][1] = A[2] * B[0] - A[0] * B[2];
        X[e][2] = A[0] * B[1] - A[1] * B[0];
    }
}

// Whether the chord's end (d, from the origin) is a vertex of the triangle
// (V: relative to the origin). One branch: the comparisons' bits combined.
inline bool ends_at_vertex(const int64_t V[3][3], const int64_t d[3]) {
    return ((V[0][0] ^ d[0]) | (V[0][1] ^ d[1]) | (V[0][2] ^ d[2])) == 0 ||
           ((V[1][0] ^ d[0]) | (V[1][1] ^ d[1]) | (V[1][2] ^ d[2])) == 0 ||
           ((V[2][0] ^ d[0]) | (V[2][1] ^ d[1]) | (V[2][2] ^ d[2])) == 0;
}

// Whether the shifted line from the origin along d crosses the triangle
// (V: its vertices relative to the origin; X[e] = V[e] x V[e + 1]), and the
// sign its three edge products then share. Exact.
bool exact_sides(const int64_t d[3], const int64_t V[3][3], const int64_t X[3][3], int& side0) {
    int first = 0;
    for (size_t e = 0; e < 3; ++e) {
        const i128 x = i128(d[0]) * X[e][0] + i128(d[1]) * X[e][1] + i128(d[2]) * X[e][2];
        int side = sign_of(x);
        if (side == 0) {
            const int64_t* A = V[e];
            const int64_t* B = V[(e + 1) % 3];
            const int64_t ba[3] = {B[0] - A[0], B[1] - A[1], B[2] - A[2]};
            side = shifted_edge_side(d, ba);
        }
        if (side == 0 || (e > 0 && side != first)) return false;
        first = side;
    }
    side0 = first;
    return true;
}

// Whether the shifted line from the origin along d crosses a triangle one
// of whose vertices is the origin itself (B, C: the next two vertices,
// relative to the origin), and then the side of its edge products, as
// exact_sides() would find them. The origin lies in the plane (num == 0),
// so the crossing is at t = 0, after the shifted start only where n . d has
// the sign sigma = -shift_side(n); the two edges through the origin have
// zero products, decided by the shift (d x B and d x -C), and the third's
// product is n . d. Exact: n . d in double when clear of its rounding bound.
bool origin_vertex_side(const ExactTriangle& tri, const double nf[3], const int64_t d[3], const double df[3],
                        const double dabs[3], const int64_t B[3], const int64_t C[3], int& side) {
    const int sigma = -shift_side(tri.n);
    const double nd_f = nf[0] * df[0] + nf[1] * df[1] + nf[2] * df[2];
    const double nd_bound =
        1e-15 * (std::fabs(nf[0]) * dabs[0] + std::fabs(nf[1]) * dabs[1] + std::fabs(nf[2]) * dabs[2]);
    const int nd_sign = std::fabs(nd_f) > nd_bound
                            ? (nd_f > 0.0 ? 1 : -1)
                            : sign_of(i128(tri.n[0]) * d[0] + i128(tri.n[1]) * d[1] + i128(tri.n[2]) * d[2]);
    if (nd_sign != sigma || shifted_edge_side(d, B) != sigma) return false;
    const int64_t minus_C[3] = {-C[0], -C[1], -C[2]};
    if (shifted_edge_side(d, minus_C) != sigma) return false;
    side = sigma;
    return true;
}

// How far num and nd must exceed their rounding bounds for t = num / nd in
// double (CrossingPlane::after_start()).
constexpr double accurate_t = 1e12;

// Where a chord that crosses the triangle meets its plane: t = num / nd,
// num = n . (a - origin), nd = n . d. Whether that is after the (shifted)
// start is decided exactly: num and nd of one sign, or num == 0 and the
// shift's side. In double when both exceed their rounding bounds
// (each product rounds below 2^-52 of itself) by accurate_t (so t is
// within 2e-12 of itself, 0.002 steps along the longest chord), else in
// 128-bit integers, t then rounded from the exact num and nd; num is the
// triangle's, so its exact value, when needed, is found once, for every
// chord of the packet (the origin on the plane: num == 0). Signs alone
// need only the bounds: until the twelfth session t was taken in double
// whenever the signs were certain, and num and nd that had cancelled to
// within a few thousand times their bounds gave a t off by parts in 1e8
// (an origin 1.5 steps off a plane, a chord meeting the plane only at its
// end, t = 0.99999998: a crossing 2.8 steps before the end, and that much
// thickness the reversed chord did not have; fuzz_chords found it).
// Set by init() (no default member values: the traversal keeps one per leaf
// lane and initializes only those a chord reaches).
struct CrossingPlane {
    double nf[3];  // n rounded, as TrianglePlane's
    double num_f, num_bound;
    bool num_clear;
    int num_sign;       // exact, once have_exact
    double num_exact;   // double(num), once have_exact
    i128 num;           // once have_exact
    bool have_exact;    // num_sign, num_exact and num are set
    void init(const ExactTriangle& tri, const int64_t V[3][3]) {
        have_exact = false;
        for (size_t a = 0; a < 3; ++a) nf[a] = double(tri.n[a]);
        num_f = nf[0] * double(V[0][0]) + nf[1] * double(V[0][1]) + nf[2] * double(V[0][2]);
        num_bound = 1e-15 * (std::fabs(nf[0] * double(V[0][0])) + std::fabs(nf[1] * double(V[0][1])) +
                             std::fabs(nf[2] * double(V[0][2])));
        num_clear = std::fabs(num_f) > num_bound;
        if (!num_clear) exact_num(tri, V);
    }
    void exact_num(const ExactTriangle& tri, const int64_t V[3][3]) {
        num = i128(tri.n[0]) * V[0][0] + i128(tri.n[1]) * V[0][1] + i128(tri.n[2]) * V[0][2];
        num_sign = sign_of(num);
        have_exact = true;
        num_exact = num_sign == 0 ? 0.0 : double(num);
    }
    bool after_start(const ExactTriangle& tri, const int64_t V[3][3], const Ray& ray, double& t) {
        const double nd_f = nf[0] * ray.df[0] + nf[1] * ray.df[1] + nf[2] * ray.df[2];
        const double nd_bound =
            1e-15 * (std::fabs(nf[0]) * ray.dabs[0] + std::fabs(nf[1]) * ray.dabs[1] + std::fabs(nf[2]) * ray.dabs[2]);
        if (num_clear && std::fabs(nd_f) > nd_bound) {
            if ((num_f > 0) != (nd_f > 0)) return false;
            if (std::fabs(num_f) > accurate_t * num_bound && std::fabs(nd_f) > accurate_t * nd_bound) {
                t = num_f / nd_f;
                // Near the end, whether t < 1 is decided exactly (below).
                if (std::fabs(t - 1.0) > 1e-10) return true;
            }
        }
        // The origin near the plane, or the chord nearly parallel to it (5.5%
        // of the calls on the bottle at 40).
        if (!have_exact) exact_num(tri, V);
        const int64_t* d = ray.d;
        const i128 nd = i128(tri.n[0]) * d[0] + i128(tri.n[1]) * d[1] + i128(tri.n[2]) * d[2];
        const int after = num_sign != 0 ? num_sign * sign_of(nd) : -shift_side(tri.n) * sign_of(nd);
        if (after <= 0) return false;
        // At the end or past it (|num| >= |nd|, of one sign: the end on the
        // plane or beyond it) t is 1 or more, exactly: such a crossing
        // changes nothing (the chord ends there), and one whose rounded t
        // fell below 1 would add a sliver of the rounding's length
        // (HullSides relies on it: an end on a plane meets it at t = 1).
        if (num_sign == 0) t = 0.0;
        else if ((num_sign > 0 ? num : -num) >= (nd > 0 ? nd : -nd)) t = 1.0;
        else t = std::min(std::max(0.0, num_exact / double(nd)), 1.0);
        return true;
    }
};

// Chords traversed together (a mask bit each). 32 measured fastest on the
// bottle (4: 6.5 s, 8: 5.7, 16: 5.0, 32: 4.8 at N = 36 on one thread).
constexpr size_t packet = 32;
// A subtree reached by at most this many of a packet's rays is traversed
// by each ray alone (ray_node_mask()): 3-4% fewer instructions a chord
// on the bottle and the torus at 2, fewer at 4, more at 8 (cachegrind).
constexpr uint32_t single_ray_rays = 2;
static_assert(packet <= 32 && packet % 8 == 0, "one 32-bit mask per packet, whole vectors");

struct StackEntry {
    uint32_t node;
    uint32_t mask;  // the rays that reach the node
};

// A triangle with the fan's origin P as a vertex, and what deciding it
// for a chord needs (Impl::origin_ring(), once a fan).
struct RingTriangle {
    uint32_t k;        // triangles[k]
    int64_t B[3], C[3];  // its next two vertices, relative to P
    double dp;         // P's n . P - n . a, as the traversal computes it (0 up to rounding)
};

// A flat convex face: the triangles of one medium in one plane (exactly,
// in the lattice) that share edges and together form a convex polygon, a
// cube's side tiled in squares for one. A chord whose endpoints both lie in
// the plane (within the tolerance) and over the polygon lies over it all
// the way, so it is inside the closed solid along all of its length: the
// union of its pieces in the face's triangles (add_face_overlap()) is the
// whole chord, whatever else it crosses. fan() answers such chords without
// a traversal (Impl::full_in_face()), where they cost the most: every
// triangle along them is in their plane.
struct FaceRegion {
    uint32_t plane;      // planes[plane], one of its triangles': the in-plane test
    uint32_t first;      // its corners: region_corners[first, first + count)
    uint32_t count;
    uint16_t medium;
    uint8_t u, w;        // the projection add_face_overlap() uses: the normal's largest axis dropped
};

// A corner of a FaceRegion in its projection (lattice units), counter-
// clockwise: a point is over the polygon when it is left of or on every
// side (orient2d >= 0).
struct Corner {
    int64_t u, w;
};

// A face region whose plane the fan's origin lies in, over it, and the
// origin's dp against that plane (as add_if_in_plane() takes it).
struct OriginFace {
    double nf[3];      // the plane's n, rounded (TrianglePlane's)
    double dp;
    double tolerance;  // face_steps |n|
    uint32_t region;
};

// What every chord of a fan shares, from its origin alone
// (Impl::prepare_origin()). ChordTracer::columns() keeps one for each
// origin of a block of fans while it traces them a block of targets at a
// time.
struct FanOrigin {
    std::vector<OriginFace> faces;   // Impl::origin_ring()'s
    std::vector<RingTriangle> ring;  // the triangles with the origin as a vertex (Impl::origin_ring())
    std::vector<int> start_winding;  // each medium's winding number at the (shifted) origin
    // The hull planes the origin lies near (ChordTracer::HullSides'
    // entries: plane << 2 | side + 1), and hull_active, the triangles of
    // those it lies on that a chord from it may cross wherever the chord
    // ends: those it lies on but has not as a vertex (ring's). hull_all: no
    // list, or the origin beyond a plane: every chord searches the hull
    // triangles' subtree.
    std::vector<uint32_t> hull_near, hull_active;
    bool hull_all = true;
};

struct FanScratch {
    FanOrigin origin;                  // the fan being traced
    std::vector<uint32_t> seen_faces;  // the regions origin_ring() has tested
    size_t ray_target[packet];         // the target of each ray of a packet
    std::vector<StackEntry> stack;
    std::vector<uint32_t> ray_stack;  // a single ray's traversal of a subtree
    Ray rays[packet];
    std::vector<Interval> inside;
    std::vector<int> winding;
};

}  // namespace

struct ChordTracer::Impl {
    Lattice lattice;
    size_t media = 0;
    std::vector<ExactTriangle> triangles;  // in leaf order
    std::vector<TrianglePlane> planes;     // triangles[k]'s in planes[k]
    std::vector<LeafFilter> filters;       // leaf k's in filters[k]
    uint32_t leaves = 0;
    std::vector<Node> nodes;
    std::vector<WideNode> wide;  // nodes collapsed; wide[0] holds nodes[0]'s children
    std::vector<FaceRegion> regions;
    std::vector<Corner> region_corners;
    std::vector<uint32_t> triangle_region;  // triangles[k]'s region, or no_region
    static constexpr uint32_t no_region = ~0u;
    static constexpr double min_region_voxels = 2.0;  // build_regions()
    bool use_regions = true;  // LUCENT_NO_FACE_REGIONS unset: regions built and used
    uint32_t max_depth = 0;  // the traversal stack needs at most 3 max_depth + 1 entries
    // The hull triangles (those in a face of the convex hull of every
    // vertex, hull_face_triangles()): triangles[hull_first, size()), in a
    // subtree of their own, wide[0]'s child 1 (the others' is child 0).
    // Every vertex lies on the inner side of their planes, or on them, and
    // so do the cells' surface points, up to the rounding; a chord meets
    // such a triangle only if an end lies within the tolerance of its plane
    // or beyond it (HullSides). Without hull triangles, or without others,
    // the tree is not split and hull_first is triangles.size().
    bool use_hull_split = true;  // LUCENT_NO_HULL_SPLIT unset
    bool hull_split = false;
    uint32_t hull_first = 0;
    // The planes of the hull triangles (a cylinder's side tiled in strips
    // has one a strip), each with its triangles, hull_members[first, first
    // + count): n and a those of its first triangle, n turned outward.
    struct HullPlane {
        int64_t n[3];
        int32_t a[3];
        double nf[3], offset, n_length;  // as TrianglePlane's
        uint32_t first, count;
    };
    std::vector<HullPlane> hull_planes;
    std::vector<uint32_t> hull_members;

    void build(const std::vector<const Solid*>& solids, const Grid& grid);
    uint32_t collapse(uint32_t binary, bool expand = true);
    uint32_t build_node(uint32_t self, std::vector<uint32_t>& ids, std::vector<std::array<float, 3>>& centroids,
                        const std::vector<Triangle>& tris, uint32_t begin, uint32_t end, std::vector<Triangle>& out,
                        uint32_t depth);
    bool use_avx2 = false;  // the CPU has AVX2: traverse_avx2()
    // hull_rays: the rays (bits) traversed through the hull triangles' subtree too;
    // the others are given those triangles' crossings by hull_crossings().
    void traverse(const int64_t P[3], FanScratch& s, size_t count, uint32_t hull_rays = ~0u) const;
    void traverse_baseline(const int64_t P[3], FanScratch& s, size_t count, uint32_t hull_rays) const;
#if LUCENT_CHORDS_AVX2
    void traverse_avx2(const int64_t P[3], FanScratch& s, size_t count, uint32_t hull_rays) const;
#endif
    void build_regions(double voxel_steps);
    bool over_region(const FaceRegion& region, const int64_t Q[3]) const;
    void origin_ring(const int64_t P[3], FanScratch& s) const;
    uint64_t media_in_faces(const FanScratch& s, const int64_t P[3], const Ray& ray, bool merged) const;
    void ring_crossings(const int64_t P[3], FanScratch& s, size_t count) const;
    void start_winding(const int64_t P[3], FanScratch& s, float start_clearance) const;
    void prepare_origin(const int64_t P[3], float origin_clearance, FanScratch& s,
                        const ChordTracer::HullSides* hull = nullptr, size_t point = 0) const;
    void hull_crossings(const int64_t P[3], const FanOrigin& origin, Ray& ray) const;
    void hull_crossing(uint32_t k, const int64_t P[3], const double Pf[3], Ray& ray) const;
    void hull_list(const int64_t X[3], std::vector<uint32_t>& entries, size_t limit) const;
    size_t fan(const Vec3& origin, const Vec3* targets, size_t count, bool merged, double* out, const float* clearances,
               float origin_clearance, FanScratch& s) const;
    size_t trace_fan(const Vec3& origin, const int64_t P[3], const Vec3* targets, size_t count, bool merged,
                     double* out, const float* clearances, float origin_clearance, FanScratch& s,
                     const ChordTracer::HullSides* hull = nullptr, size_t first_target = 0) const;
    // Targets a block in columns(): 64 to 1024 each gave 11-17% over fan by
    // fan on the bottle at 56, 256 and 1024 15-18% at 96 (docs/chords.md).
    static constexpr uint32_t column_target_block = 256;
    void columns(const Vec3* points, const float* clearances, uint32_t j0, uint32_t j1, bool merged,
                 const ColumnSink& sink, FanScratch& s, const ChordTracer::HullSides* hull) const;
    double clearance(const int64_t Q[3]) const;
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
    size_t hull_count = 0;
    {
        std::vector<std::array<std::array<int32_t, 3>, 3>> corners(tris.size());
        std::vector<std::array<int64_t, 3>> normals(tris.size());
        for (size_t k = 0; k < tris.size(); ++k) {
            for (size_t v = 0; v < 3; ++v)
                for (size_t a = 0; a < 3; ++a) corners[k][v][a] = tris[k].v[v][a];
            for (size_t a = 0; a < 3; ++a) normals[k][a] = tris[k].n[a];
        }
        const HullFaces marks = hull_face_triangles(corners, normals);
        for (size_t k = 0; k < tris.size(); ++k) {
            tris[k].hull = marks.sign[k];
            tris[k].hull_plane = marks.plane[k];
            hull_count += marks.sign[k] != 0;
        }
        hull_planes.assign(marks.planes, HullPlane{});
    }
    // HullSides' entries hold a plane's number in 30 bits.
    hull_split = use_hull_split && hull_count > 0 && hull_count < tris.size() && tris.size() < (size_t(1) << 30);
    std::vector<uint32_t> ids(tris.size());
    std::vector<std::array<float, 3>> centroids(tris.size());
    for (uint32_t i = 0; i < tris.size(); ++i) {
        ids[i] = i;
        for (size_t a = 0; a < 3; ++a)
            centroids[i][a] = float((double(tris[i].v[0][a]) + tris[i].v[1][a] + tris[i].v[2][a]) / 3.0);
    }
    nodes.reserve(2 * tris.size() / leaf_size + 2);
    if (tris.empty()) return;
    std::vector<Triangle> ordered;  // in leaf order
    ordered.reserve(tris.size());
    nodes.emplace_back();
    if (hull_split) {
        // The root's children: the other triangles, then the hull's, each
        // subtree built as a whole tree is; the root's wide node keeps the
        // two apart (no collapse), so a traversal can leave either out.
        const auto hull_begin = std::stable_partition(ids.begin(), ids.end(), [&](uint32_t id) { return tris[id].hull == 0; });
        const uint32_t split = uint32_t(hull_begin - ids.begin());
        nodes.emplace_back();
        nodes.emplace_back();
        nodes[0].first = 1;
        nodes[0].count = 0;
        build_node(1, ids, centroids, tris, 0, split, ordered, 1);
        build_node(2, ids, centroids, tris, split, uint32_t(tris.size()), ordered, 1);
        for (size_t a = 0; a < 3; ++a) {
            nodes[0].lo[a] = std::min(nodes[1].lo[a], nodes[2].lo[a]);
            nodes[0].hi[a] = std::max(nodes[1].hi[a], nodes[2].hi[a]);
        }
        collapse(0, false);
    } else {
        build_node(0, ids, centroids, tris, 0, uint32_t(tris.size()), ordered, 0);
        if (nodes[0].count == 0) collapse(0);
    }
    triangles.resize(ordered.size());
    planes.resize(ordered.size());
    for (size_t k = 0; k < ordered.size(); ++k) {
        const Triangle& tri = ordered[k];
        ExactTriangle& x = triangles[k];
        std::memcpy(x.v, tri.v, sizeof x.v);
        std::memcpy(x.n, tri.n, sizeof x.n);
        x.medium = tri.medium;
        planes[k] = TrianglePlane{{tri.nf[0], tri.nf[1], tri.nf[2]}, tri.offset, tri.n_length};
    }
    hull_first = uint32_t(ordered.size());
    hull_members.clear();
    if (hull_split) {
        hull_first = uint32_t(ordered.size() - hull_count);
        for (size_t k = hull_first; k < ordered.size(); ++k) ++hull_planes[ordered[k].hull_plane].count;
        uint32_t first = 0;
        for (HullPlane& h : hull_planes) {
            h.first = first;
            first += h.count;
            h.count = 0;
        }
        hull_members.resize(hull_count);
        for (uint32_t k = hull_first; k < ordered.size(); ++k) {
            const Triangle& tri = ordered[k];
            HullPlane& h = hull_planes[tri.hull_plane];
            if (h.count == 0) {
                for (size_t a = 0; a < 3; ++a) {
                    h.n[a] = tri.hull * tri.n[a];
                    h.a[a] = tri.v[0][a];
                    h.nf[a] = double(h.n[a]);
                }
                h.offset = h.nf[0] * h.a[0] + h.nf[1] * h.a[1] + h.nf[2] * h.a[2];
                h.n_length = tri.n_length;
            }
            hull_members[h.first + h.count++] = k;
        }
    } else {
        hull_planes.clear();
    }
    // WideNode::count holds a leaf's number above its three bits of count.
    if (leaves >= (uint32_t(1) << 29)) throw Error(Status::unsupported, "too many triangles");
    filters.assign(leaves, LeafFilter{});
    for (const Node& node : nodes) {
        if (node.count == 0) continue;
        for (uint32_t lane = 0; lane < node.count; ++lane) {
            const Triangle& tri = ordered[node.first + lane];
            LeafFilter& f = filters[node.leaf];
            double m_max = 0.0, e_max = 0.0;
            for (size_t e = 0; e < 3; ++e) {
                const int32_t* a = tri.v[e];
                const int32_t* b = tri.v[(e + 1) % 3];
                // Lattice coordinates fit 30 bits: a x b fits 60, exactly.
                const int64_t m[3] = {int64_t(a[1]) * b[2] - int64_t(a[2]) * b[1],
                                      int64_t(a[2]) * b[0] - int64_t(a[0]) * b[2],
                                      int64_t(a[0]) * b[1] - int64_t(a[1]) * b[0]};
                double m2 = 0.0, e2 = 0.0;
                for (size_t c = 0; c < 3; ++c) {
                    const double mc = double(m[c]), ec = double(int64_t(b[c]) - a[c]);
                    if (e < 2) {
                        f.m[e][c][lane] = float(mc);
                        f.e[e][c][lane] = float(ec);
                    }
                    m2 += mc * mc;
                    e2 += ec * ec;
                }
                m_max = std::max(m_max, std::sqrt(m2));
                e_max = std::max(e_max, std::sqrt(e2));
            }
            f.m_bound[lane] = float(1.5e-6 * m_max);
            f.e_bound[lane] = float(1.5e-6 * e_max);
            for (size_t c = 0; c < 3; ++c) f.n[c][lane] = float(tri.nf[c]);
            f.n_bound[lane] = float(1e-6 * tri.n_length);
            f.offset[lane] = float(tri.offset);
            const double n1 = std::fabs(tri.nf[0]) + std::fabs(tri.nf[1]) + std::fabs(tri.nf[2]);
            const double error = 1e-6 * (n1 * lattice_half + std::fabs(tri.offset));
            f.plane_error[lane] = float(error);
            f.plane_near[lane] = float(error + 1.01 * surface_steps * tri.n_length);
        }
        // Lanes without a triangle: never near (|dp| >= 0 > -1), and out
        // of reach (|dp| + infinity), so begin_visit() and filter_leaf()
        // need no count.
        for (uint32_t lane = node.count; lane < leaf_size; ++lane) {
            filters[node.leaf].plane_error[lane] = -INFINITY;
            filters[node.leaf].plane_near[lane] = -1.0f;
        }
    }
    if (use_regions) build_regions(grid.voxel_size * lattice.scale);
}

namespace {

// orient2d(a, b, c) in the projection: > 0 when c is left of a -> b. The
// lattice's differences fit 31 bits, their products 62: exact in 128.
i128 orient2d(const Corner& a, const Corner& b, const Corner& c) {
    return i128(b.u - a.u) * (c.w - a.w) - i128(b.w - a.w) * (c.u - a.u);
}

}  // namespace

// The flat convex faces (FaceRegion). Triangles are grouped by medium and
// oriented plane (the normal divided by the gcd of its parts, and its
// offset), then by shared edges; a group becomes a region when every edge
// in it is shared by two of its triangles in opposite directions or is on
// its boundary, the boundary is one loop, and the loop (collinear corners
// dropped) turns left at every corner and winds once: then the loop is the
// whole boundary of the triangles, all oriented alike, so they cover each
// point of the polygon once and nothing outside it. The triangles' areas
// summing to the polygon's follows; it is checked too, as a backstop.
// Deterministic: every step sorts.
void ChordTracer::Impl::build_regions(double voxel_steps) {
    triangle_region.assign(triangles.size(), no_region);
    struct Key {
        uint16_t medium;
        LatticePlane plane;
        uint32_t k;
    };
    std::vector<Key> keys(triangles.size());
    for (uint32_t k = 0; k < triangles.size(); ++k) {
        const ExactTriangle& tri = triangles[k];
        const int64_t a[3] = {tri.v[0][0], tri.v[0][1], tri.v[0][2]};
        keys[k] = Key{tri.medium, lattice_plane(tri.n, a), k};  // n != 0: no degenerate triangles
    }
    const auto same_plane = [](const Key& a, const Key& b) { return a.medium == b.medium && a.plane == b.plane; };
    std::sort(keys.begin(), keys.end(), [](const Key& a, const Key& b) {
        if (a.medium != b.medium) return a.medium < b.medium;
        if (!(a.plane == b.plane)) return a.plane < b.plane;
        return a.k < b.k;
    });
    // The longest side of the box around triangles triangle_at(0, count).
    const auto widest = [&](size_t count, auto triangle_at) {
        int32_t lo[3], hi[3];
        for (size_t a = 0; a < 3; ++a) lo[a] = hi[a] = triangles[triangle_at(0)].v[0][a];
        for (size_t i = 0; i < count; ++i)
            for (size_t v = 0; v < 3; ++v)
                for (size_t a = 0; a < 3; ++a) {
                    lo[a] = std::min(lo[a], triangles[triangle_at(i)].v[v][a]);
                    hi[a] = std::max(hi[a], triangles[triangle_at(i)].v[v][a]);
                }
        return std::max({double(hi[0]) - lo[0], double(hi[1]) - lo[1], double(hi[2]) - lo[2]});
    };
    const double min_width = min_region_voxels * voxel_steps;
    using Point = std::array<int32_t, 3>;
    std::vector<Point> points;
    struct Edge {
        uint32_t lo, hi;  // its ends' numbers in points, lo < hi
        uint32_t t;       // the triangle (its place in the group)
        bool forward;     // the triangle runs lo -> hi
    };
    std::vector<Edge> edges;
    std::vector<uint32_t> parent;
    std::vector<uint8_t> bad;
    for (size_t g0 = 0; g0 < keys.size();) {
        size_t g1 = g0 + 1;
        while (g1 < keys.size() && same_plane(keys[g0], keys[g1])) ++g1;
        const uint32_t group = uint32_t(g1 - g0);
        const size_t group_begin = g0;
        g0 = g1;
        // No face in a group narrower than the least width (most are single
        // triangles of a curved surface): its box bounds every polygon's.
        if (widest(group, [&](size_t i) { return keys[group_begin + i].k; }) < min_width) continue;
        // The group's corners numbered, its edges listed.
        points.clear();
        for (size_t i = group_begin; i < g1; ++i)
            for (size_t v = 0; v < 3; ++v) {
                const int32_t* x = triangles[keys[i].k].v[v];
                points.push_back({x[0], x[1], x[2]});
            }
        std::sort(points.begin(), points.end());
        points.erase(std::unique(points.begin(), points.end()), points.end());
        const auto number = [&](const int32_t* x) {
            return uint32_t(std::lower_bound(points.begin(), points.end(), Point{x[0], x[1], x[2]}) - points.begin());
        };
        edges.clear();
        for (uint32_t t = 0; t < group; ++t) {
            const ExactTriangle& tri = triangles[keys[group_begin + t].k];
            for (size_t e = 0; e < 3; ++e) {
                const uint32_t a = number(tri.v[e]), b = number(tri.v[(e + 1) % 3]);
                edges.push_back(Edge{std::min(a, b), std::max(a, b), t, a < b});
            }
        }
        std::sort(edges.begin(), edges.end(), [](const Edge& a, const Edge& b) {
            return a.lo != b.lo ? a.lo < b.lo : a.hi != b.hi ? a.hi < b.hi : a.t < b.t;
        });
        // Triangles joined across their shared edges (union-find).
        parent.resize(group);
        std::iota(parent.begin(), parent.end(), 0u);
        bad.assign(group, 0);
        const auto root = [&](uint32_t t) {
            while (parent[t] != t) t = parent[t] = parent[parent[t]];
            return t;
        };
        for (size_t i = 0; i < edges.size();) {
            size_t j = i + 1;
            while (j < edges.size() && edges[j].lo == edges[i].lo && edges[j].hi == edges[i].hi) ++j;
            if (j - i == 2 && edges[i].forward != edges[i + 1].forward) {
                parent[root(edges[i].t)] = root(edges[i + 1].t);
            } else if (j - i > 1) {
                for (size_t k = i; k < j; ++k) bad[edges[k].t] = 1;  // not a manifold, oriented sheet here
            }
            i = j;
        }
        for (uint32_t t = 0; t < group; ++t)
            if (bad[t]) bad[root(t)] = 1;
        // Each component: its boundary (the edges used once), as a loop.
        const ExactTriangle& first_tri = triangles[keys[group_begin].k];
        const size_t k = dropped_axis(first_tri.n);
        const uint8_t u = uint8_t((k + 1) % 3), w = uint8_t((k + 2) % 3);
        const bool flip = first_tri.n[k] < 0;  // the projection mirrors the triangles
        std::vector<uint32_t> order(group);
        std::iota(order.begin(), order.end(), 0u);
        std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
            const uint32_t ra = root(a), rb = root(b);
            return ra != rb ? ra < rb : a < b;
        });
        // The boundary edges (used once), directed as their triangles run
        // them, by component.
        struct Side {
            uint32_t comp, from, to;
        };
        std::vector<Side> sides;
        for (size_t i = 0; i < edges.size();) {
            size_t j = i + 1;
            while (j < edges.size() && edges[j].lo == edges[i].lo && edges[j].hi == edges[i].hi) ++j;
            if (j - i == 1)
                sides.push_back(edges[i].forward ? Side{root(edges[i].t), edges[i].lo, edges[i].hi}
                                                 : Side{root(edges[i].t), edges[i].hi, edges[i].lo});
            i = j;
        }
        std::sort(sides.begin(), sides.end(), [](const Side& a, const Side& b) {
            return a.comp != b.comp ? a.comp < b.comp : a.from != b.from ? a.from < b.from : a.to < b.to;
        });
        for (size_t c0 = 0; c0 < order.size();) {
            const uint32_t comp = root(order[c0]);
            size_t c1 = c0 + 1;
            while (c1 < order.size() && root(order[c1]) == comp) ++c1;
            const size_t begin = c0;
            c0 = c1;
            if (bad[comp]) continue;
            // Nor in a narrower piece (a voxel-style mesh's small squares in
            // one wide plane): no loop to build.
            if (widest(c1 - begin, [&](size_t i) { return keys[group_begin + order[begin + i]].k; }) < min_width) continue;
            const auto by_comp = [](const Side& a, uint32_t c) { return a.comp < c; };
            const auto first_side = std::lower_bound(sides.begin(), sides.end(), comp, by_comp);
            const auto last_side = std::lower_bound(first_side, sides.end(), comp + 1, by_comp);
            std::vector<std::pair<uint32_t, uint32_t>> next;  // (from, to), sorted
            for (auto it = first_side; it != last_side; ++it) next.emplace_back(it->from, it->to);
            bool ok = next.size() >= 3;
            for (size_t i = 1; i < next.size() && ok; ++i) ok = next[i].first != next[i - 1].first;
            if (!ok) continue;  // a corner with two ways on: not one simple loop
            // One loop through every boundary edge, back at its start only
            // at the end (else a hole, or two patches meeting at a corner).
            std::vector<Corner> loop;
            const uint32_t start = next[0].first;
            uint32_t at = start;
            for (size_t steps = 0; steps < next.size() && ok; ++steps) {
                const Point& x = points[at];
                loop.push_back(Corner{x[u], x[w]});
                const auto it = std::lower_bound(next.begin(), next.end(), std::make_pair(at, 0u));
                ok = it != next.end() && it->first == at;
                if (ok) at = it->second;
                ok = ok && (at != start) == (steps + 1 < next.size());
            }
            if (!ok) continue;
            if (flip) std::reverse(loop.begin(), loop.end());
            // Collinear corners dropped (one pass, then the wrap-around);
            // every other turn must be left.
            std::vector<Corner> kept;
            for (const Corner& c : loop) {
                while (kept.size() >= 2 && orient2d(kept[kept.size() - 2], kept.back(), c) == 0) kept.pop_back();
                kept.push_back(c);
            }
            size_t head = 0;
            for (bool dropped = true; dropped && kept.size() - head >= 3;) {
                dropped = false;
                if (orient2d(kept[kept.size() - 2], kept.back(), kept[head]) == 0) {
                    kept.pop_back();
                    dropped = true;
                } else if (orient2d(kept.back(), kept[head], kept[head + 1]) == 0) {
                    ++head;
                    dropped = true;
                }
            }
            loop.assign(kept.begin() + std::ptrdiff_t(head), kept.end());
            if (loop.size() < 3) continue;
            i128 area = 0;
            size_t turns = 0;  // sign changes of the sides' u steps: two when the loop winds once
            int last = 0;
            for (size_t i = 0; i < loop.size() && ok; ++i) {
                const Corner& a = loop[i];
                const Corner& b = loop[(i + 1) % loop.size()];
                ok = orient2d(a, b, loop[(i + 2) % loop.size()]) > 0;
                area += orient2d(loop[0], a, b);
                const int du = (b.u > a.u) - (b.u < a.u);
                if (du != 0) {
                    turns += last != 0 && du != last;
                    last = du;
                }
            }
            // The first side's sign against the last's closes the count.
            for (size_t i = 0; i < loop.size() && ok; ++i) {
                const int du = (loop[(i + 1) % loop.size()].u > loop[i].u) - (loop[(i + 1) % loop.size()].u < loop[i].u);
                if (du != 0) {
                    turns += du != last;
                    break;
                }
            }
            if (!ok || turns != 2) continue;
            i128 covered = 0;
            for (size_t i = begin; i < c1 && ok; ++i) {
                const ExactTriangle& tri = triangles[keys[group_begin + order[i]].k];
                Corner c[3];
                for (size_t v = 0; v < 3; ++v) c[v] = Corner{tri.v[v][u], tri.v[v][w]};
                const i128 a = flip ? -orient2d(c[0], c[1], c[2]) : orient2d(c[0], c[1], c[2]);
                ok = a > 0;
                covered += a;
            }
            if (!ok || covered != area) continue;
            // Only faces wider than two voxels: a chord in a smaller one is
            // short and cheap to trace, while every fan whose origin lies
            // in a face tests each of its targets against it.
            int64_t lo_u = loop[0].u, hi_u = lo_u, lo_w = loop[0].w, hi_w = lo_w;
            for (const Corner& c : loop) {
                lo_u = std::min(lo_u, c.u);
                hi_u = std::max(hi_u, c.u);
                lo_w = std::min(lo_w, c.w);
                hi_w = std::max(hi_w, c.w);
            }
            if (double(std::max(hi_u - lo_u, hi_w - lo_w)) < min_width) continue;
            if (regions.size() >= no_region - 1 || region_corners.size() + loop.size() >= (uint64_t(1) << 32)) return;
            FaceRegion region;
            region.plane = keys[group_begin + order[begin]].k;
            region.first = uint32_t(region_corners.size());
            region.count = uint32_t(loop.size());
            region.medium = keys[group_begin].medium;
            region.u = u;
            region.w = w;
            for (size_t i = begin; i < c1; ++i) triangle_region[keys[group_begin + order[i]].k] = uint32_t(regions.size());
            regions.push_back(region);
            region_corners.insert(region_corners.end(), loop.begin(), loop.end());
        }
    }
}

// Whether the lattice point Q projects over the region's polygon (closed),
// in O(log corners): the polygon is convex, its corners counter-clockwise
// with no three in a line (build_regions()), so the rays from corner 0
// to the others turn left in order, less than half a turn in all. Q is
// over it when it lies in the closed wedge of corner 0's two sides, and
// then in the fan triangle (c0, c[i], c[i + 1]) whose wedge holds it,
// found by bisection: on the left of (or on) c[i] -> c[i + 1]. Exactly the
// closed test against every side (each step is one of those signs or a
// diagonal's, in the same exact integers), which a test compares.
bool ChordTracer::Impl::over_region(const FaceRegion& region, const int64_t Q[3]) const {
    const Corner q{Q[region.u], Q[region.w]};
    const Corner* c = region_corners.data() + region.first;
    const uint32_t n = region.count;
    if (orient2d(c[0], c[1], q) < 0 || orient2d(c[n - 1], c[0], q) < 0) return false;
    uint32_t lo = 1, hi = n - 1;  // orient2d(c0, c[lo], q) >= 0; orient2d(c0, c[hi], q) <= 0
    while (hi - lo > 1) {
        const uint32_t mid = lo + (hi - lo) / 2;
        if (orient2d(c[0], c[mid], q) >= 0) lo = mid;
        else hi = mid;
    }
    return orient2d(c[lo], c[hi], q) >= 0;
}

// The wide node of binary inner node `binary`: its children, and while there
// are fewer than four, the inner child with the largest box replaced by its
// two (a fixed rule, so the tree is deterministic).
uint32_t ChordTracer::Impl::collapse(uint32_t binary, bool expand) {
    const uint32_t self = uint32_t(wide.size());
    wide.emplace_back();
    uint32_t kids[4] = {nodes[binary].first, nodes[binary].first + 1, 0, 0};
    uint32_t n = 2;
    auto area = [&](uint32_t b) { return half_area(nodes[b].lo, nodes[b].hi); };
    while (expand && n < 4) {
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
            wide[self].count[k] = x.count | (x.leaf << 3);
        }
    }
    // The empty slots: a point box far outside the lattice (|coordinates|
    // <= 2^30), which no chord's box test meets (its slab distances
    // overflow or exceed any t range), so the box tests, a packet's and a
    // single ray's, take all four slots without a count.
    for (uint32_t k = n; k < 4; ++k) {
        for (size_t a = 0; a < 3; ++a) wide[self].lo[a][k] = wide[self].hi[a][k] = empty_slot_at;
        wide[self].child[k] = 0;
        wide[self].count[k] = 0;
    }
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
        nodes[self].leaf = leaves++;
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

// The float filter of one chord against the lanes of a leaf (LeafFilter,
// LeafVisit): d, w = P x d and their norms are the chord's, end_scale its
// Ray::end_scale. Bit k of `keep` is set unless lane k is ruled out for
// certain: two edge products of certain, different signs, or an upper
// bound of sign(num) n . d, times end_scale, below reach (the plane crossed
// before the start, past the end, or at the end, which no triangle but the
// end's own is near enough to be). Bit k of `pos` / `neg`: all three
// products certain and of that sign.
struct LaneMasks {
    uint32_t keep, pos, neg;
};

// A leaf's lanes as a visit sees them: edge 2's m and e, and the plane
// against the origin (filter_leaf()).
struct LeafVisit {
    alignas(16) float m2[3][4], e2[3][4];
    alignas(16) float toward_n[3][4];  // n times the sign of num
    alignas(16) float reach[4];        // -inf: no plane test; +inf: no triangle (or one decided elsewhere)
};

// A visit's set-up of a leaf's lanes against the origin o (in float): edge
// 2's m and e, and each plane's dp = n . o - n . a, the origin's signed
// distance to it times |n| (-num). Off the plane (|num| > 4 |n|), reach is
// a lower bound of |num| less 3e-4 of it: a chord whose bound of
// sign(num) n . d falls below it meets the plane before the start or past
// the end (t > 1). Returns the lanes whose plane may pass near o (|dp| <=
// plane_near), to be decided in double; lanes without a triangle are never
// near and get reach = +inf (their filter block's plane_error is -inf).
inline uint32_t begin_visit(const LeafFilter& f, const float o[3], LeafVisit& visit) {
    uint32_t near = 0;
    for (uint32_t k = 0; k < leaf_size; ++k) {
        for (size_t a = 0; a < 3; ++a) {
            visit.m2[a][k] = f.n[a][k] - f.m[0][a][k] - f.m[1][a][k];
            visit.e2[a][k] = -(f.e[0][a][k] + f.e[1][a][k]);
        }
        const float dp = f.n[0][k] * o[0] + f.n[1][k] * o[1] + f.n[2][k] * o[2] - f.offset[k];
        const float toward = dp < 0.0f ? 1.0f : -1.0f;  // the sign of num
        for (size_t a = 0; a < 3; ++a) visit.toward_n[a][k] = toward * f.n[a][k];
        visit.reach[k] = (std::fabs(dp) - f.plane_error[k]) * 0.9997f;
        near |= uint32_t(std::fabs(dp) <= f.plane_near[k]) << k;
    }
    return near;
}

inline LaneMasks filter_leaf(const LeafFilter& f, const LeafVisit& visit, const float d[3], const float w[3],
                             float dn, float wn, float end_scale) {
#if defined(__SSE2__)
    const __m128 dx = _mm_set1_ps(d[0]), dy = _mm_set1_ps(d[1]), dz = _mm_set1_ps(d[2]);
    const __m128 wx = _mm_set1_ps(w[0]), wy = _mm_set1_ps(w[1]), wz = _mm_set1_ps(w[2]);
    const __m128 b = _mm_add_ps(_mm_mul_ps(_mm_set1_ps(dn), _mm_load_ps(f.m_bound)),
                                _mm_mul_ps(_mm_set1_ps(wn), _mm_load_ps(f.e_bound)));
    const __m128 minus_b = _mm_sub_ps(_mm_setzero_ps(), b);
    __m128 any_pos = _mm_setzero_ps(), any_neg = any_pos;
    __m128 all_pos = _mm_castsi128_ps(_mm_set1_epi32(-1)), all_neg = all_pos;
    for (size_t e = 0; e < 3; ++e) {
        const float(*m)[4] = e < 2 ? f.m[e] : visit.m2;
        const float(*ed)[4] = e < 2 ? f.e[e] : visit.e2;
        const __m128 dm = _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, _mm_load_ps(m[0])), _mm_mul_ps(dy, _mm_load_ps(m[1]))),
                                     _mm_mul_ps(dz, _mm_load_ps(m[2])));
        const __m128 we = _mm_add_ps(_mm_add_ps(_mm_mul_ps(wx, _mm_load_ps(ed[0])), _mm_mul_ps(wy, _mm_load_ps(ed[1]))),
                                     _mm_mul_ps(wz, _mm_load_ps(ed[2])));
        const __m128 v = _mm_add_ps(dm, we);
        const __m128 pos = _mm_cmpgt_ps(v, b), neg = _mm_cmplt_ps(v, minus_b);
        any_pos = _mm_or_ps(any_pos, pos);
        any_neg = _mm_or_ps(any_neg, neg);
        all_pos = _mm_and_ps(all_pos, pos);
        all_neg = _mm_and_ps(all_neg, neg);
    }
    const __m128 nd_high = _mm_add_ps(
        _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, _mm_load_ps(visit.toward_n[0])), _mm_mul_ps(dy, _mm_load_ps(visit.toward_n[1]))),
                   _mm_mul_ps(dz, _mm_load_ps(visit.toward_n[2]))),
        _mm_mul_ps(_mm_set1_ps(dn), _mm_load_ps(f.n_bound)));
    const __m128 within = _mm_cmple_ps(_mm_load_ps(visit.reach), _mm_mul_ps(nd_high, _mm_set1_ps(end_scale)));
    const __m128 keep = _mm_andnot_ps(_mm_and_ps(any_pos, any_neg), within);
    return LaneMasks{uint32_t(_mm_movemask_ps(keep)), uint32_t(_mm_movemask_ps(all_pos)),
                     uint32_t(_mm_movemask_ps(all_neg))};
#else
    LaneMasks r{0, 0, 0};
    for (size_t k = 0; k < 4; ++k) {
        const float b = dn * f.m_bound[k] + wn * f.e_bound[k];
        bool any_pos = false, any_neg = false, all_pos = true, all_neg = true;
        for (size_t e = 0; e < 3; ++e) {
            const float(*m)[4] = e < 2 ? f.m[e] : visit.m2;
            const float(*ed)[4] = e < 2 ? f.e[e] : visit.e2;
            const float v = (d[0] * m[0][k] + d[1] * m[1][k] + d[2] * m[2][k]) +
                            (w[0] * ed[0][k] + w[1] * ed[1][k] + w[2] * ed[2][k]);
            any_pos |= v > b;
            any_neg |= v < -b;
            all_pos &= v > b;
            all_neg &= v < -b;
        }
        const float nd_high =
            (d[0] * visit.toward_n[0][k] + d[1] * visit.toward_n[1][k] + d[2] * visit.toward_n[2][k]) + dn * f.n_bound[k];
        r.keep |= uint32_t(!(any_pos && any_neg) && visit.reach[k] <= nd_high * end_scale) << k;
        r.pos |= uint32_t(all_pos) << k;
        r.neg |= uint32_t(all_neg) << k;
    }
    return r;
#endif
}

// One ray against a wide node's children: bit c set when the chord meets
// child c's box, by the packet test's float operations (the box's side less
// the origin, times the ray's inverse direction, the slabs' overlap within
// [t_start, t_hi]), so its answers are the packet's lanes for this ray.
inline uint32_t ray_node_mask(const WideNode& node, const float o[3], const float inv[3], float t_start, float t_hi) {
#if defined(__SSE2__)
    __m128 t0 = _mm_set1_ps(t_start), t1 = _mm_set1_ps(t_hi);
    __m128 near[3], far[3];
    for (size_t a = 0; a < 3; ++a) {
        const __m128 oa = _mm_set1_ps(o[a]), ia = _mm_set1_ps(inv[a]);
        const __m128 l = _mm_mul_ps(_mm_sub_ps(_mm_loadu_ps(node.lo[a]), oa), ia);
        const __m128 h = _mm_mul_ps(_mm_sub_ps(_mm_loadu_ps(node.hi[a]), oa), ia);
        near[a] = _mm_min_ps(l, h);
        far[a] = _mm_max_ps(l, h);
    }
    t0 = _mm_max_ps(_mm_max_ps(near[0], near[1]), _mm_max_ps(near[2], t0));
    t1 = _mm_min_ps(_mm_min_ps(far[0], far[1]), _mm_min_ps(far[2], t1));
    return uint32_t(_mm_movemask_ps(_mm_cmple_ps(t0, t1)));
#else
    uint32_t mask = 0;
    for (uint32_t c = 0; c < 4; ++c) {
        float lo = t_start, hi = t_hi;
        float near[3], far[3];
        for (size_t a = 0; a < 3; ++a) {
            const float l = (node.lo[a][c] - o[a]) * inv[a], h = (node.hi[a][c] - o[a]) * inv[a];
            near[a] = std::min(l, h);
            far[a] = std::max(l, h);
        }
        lo = std::max(std::max(near[0], near[1]), std::max(near[2], lo));
        hi = std::min(std::min(far[0], far[1]), std::min(far[2], hi));
        mask |= uint32_t(lo <= hi) << c;
    }
    return mask;
#endif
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
#define L_MUL _mm_mul_ps
#define L_MIN _mm_min_ps
#define L_MAX _mm_max_ps
#define L_CMPLE _mm_cmple_ps
#define L_MOVEMASK _mm_movemask_ps
#else
#define LV float
#define LW 1
#define LW_MASK 1u
#define L_SET1(x) (x)
#define L_LOAD(p) (*(p))
#define L_MUL(a, b) ((a) * (b))
#define L_MIN(a, b) std::min(a, b)
#define L_MAX(a, b) std::max(a, b)
#define L_CMPLE(a, b) ((a) <= (b) ? 1.0f : 0.0f)
#define L_MOVEMASK(m) ((m) != 0.0f ? 1 : 0)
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
#define L_MUL _mm256_mul_ps
#define L_MIN _mm256_min_ps
#define L_MAX _mm256_max_ps
#define L_CMPLE(a, b) _mm256_cmp_ps(a, b, _CMP_LE_OQ)
#define L_MOVEMASK _mm256_movemask_ps
#define LUCENT_TRAVERSE traverse_avx2
#include "chords_traverse.inc"
#pragma GCC pop_options
#endif

// The rays' crossings of the triangles in s.origin.ring (those with P as a vertex),
// then the traversal for every other triangle.
void ChordTracer::Impl::traverse(const int64_t P[3], FanScratch& s, size_t count, uint32_t hull_rays) const {
    ring_crossings(P, s, count);
#if LUCENT_CHORDS_AVX2
    if (use_avx2) {
        traverse_avx2(P, s, count, hull_rays);
        return;
    }
#endif
    traverse_baseline(P, s, count, hull_rays);
}

// The triangles with P as a vertex (in the traversal's order, a fixed one):
// every chord from P meets their planes at t = 0. A point query: a node's
// float box holds its vertices' lattice points rounded to float, rounding
// being monotonic.
void ChordTracer::Impl::origin_ring(const int64_t P[3], FanScratch& s) const {
    std::vector<RingTriangle>& ring = s.origin.ring;
    ring.clear();
    s.origin.faces.clear();
    s.seen_faces.clear();
    if (nodes.empty()) return;
    const float p[3] = {float(P[0]), float(P[1]), float(P[2])};
    const double Pf[3] = {double(P[0]), double(P[1]), double(P[2])};
    thread_local std::vector<uint32_t> stack;  // depth-first
    stack.assign(1, 0u);
    while (!stack.empty()) {
        const Node& node = nodes[stack.back()];
        stack.pop_back();
        bool inside = true;
        for (size_t a = 0; a < 3; ++a) inside &= node.lo[a] <= p[a] && p[a] <= node.hi[a];
        if (!inside) continue;
        if (node.count == 0) {
            stack.push_back(node.first + 1);
            stack.push_back(node.first);
            continue;
        }
        for (uint32_t k = node.first; k < node.first + node.count; ++k) {
            const ExactTriangle& tri = triangles[k];
            // A flat face P lies in and over (any triangle of it near P
            // finds it: the boxes' widening exceeds the tolerance).
            const uint32_t region = use_regions ? triangle_region[k] : no_region;  // built when use_regions
            if (region != no_region && std::find(s.seen_faces.begin(), s.seen_faces.end(), region) == s.seen_faces.end()) {
                s.seen_faces.push_back(region);
                const TrianglePlane& plane = planes[regions[region].plane];
                const double dp = plane_dp(plane, Pf);
                if (std::fabs(dp) <= face_steps * plane.n_length && over_region(regions[region], P))
                    s.origin.faces.push_back(
                        OriginFace{{plane.nf[0], plane.nf[1], plane.nf[2]}, dp, face_steps * plane.n_length, region});
            }
            const size_t v = vertex_index(tri, P);
            if (v == 3) continue;
            RingTriangle& r = ring.emplace_back();
            r.k = k;
            for (size_t a = 0; a < 3; ++a) {
                r.B[a] = int64_t(tri.v[(v + 1) % 3][a]) - P[a];
                r.C[a] = int64_t(tri.v[(v + 2) % 3][a]) - P[a];
            }
            // The origin is a vertex, so dp is 0 up to the rounding of
            // n . (vertex - v0): the same expression as the traversal's.
            const TrianglePlane& plane = planes[k];
            r.dp = plane_dp(plane, Pf);
        }
    }
}

// The crossings of rays [0, count) with the triangles of s.origin.ring, at t = 0,
// and their pieces in those triangles where they lie in the plane: decided
// exactly by origin_vertex_side(), from the triangle's other two vertices,
// so the traversal skips these triangles (and, past the origin's
// clearance, the boxes around it).
void ChordTracer::Impl::ring_crossings(const int64_t P[3], FanScratch& s, size_t count) const {
    for (const RingTriangle& ring : s.origin.ring) {
        const ExactTriangle& tri = triangles[ring.k];
        const TrianglePlane& plane = planes[ring.k];
        for (size_t r = 0; r < count; ++r) {
            Ray& ray = s.rays[r];
            int side0;
            if (origin_vertex_side(tri, plane.nf, ray.d, ray.df, ray.dabs, ring.B, ring.C, side0))
                add_crossing(ray.crossings, 0.0, -side0, tri.medium);
            add_if_in_plane(tri, plane, ring.dp, P, ray);
        }
    }
}

// The winding number of each medium at the (shifted) origin P: minus the
// sum of the crossings of a ray from P to past every triangle. s.origin.ring is P's.
void ChordTracer::Impl::start_winding(const int64_t P[3], FanScratch& s, float start_clearance) const {
    Ray& ray = s.rays[0];
    // Straight up to the lattice's top face, past every triangle (the grid
    // maps within 0.99 of it, so no crossing lies at the ray's end, t = 1,
    // which the traversal leaves out).
    ray.aim(0, 0, int64_t(lattice_half) - P[2], 0.0f, start_clearance);
    s.origin.start_winding.assign(media, 0);
    if (ray.d[2] <= 0 || triangles.empty()) return;
    traverse(P, s, 1);
    for (const LineCrossing& c : ray.crossings) s.origin.start_winding[c.medium] -= c.delta;
}

// The outputs (bit m: medium m, of the first 64; bit 0 for any medium
// when merged) in whose flat face the ray's chord from the fan's origin
// lies all the way: its end in the face's plane, within the tolerance and
// as add_if_in_plane() decides it, and over the face. In those it is inside
// along all of its length.
uint64_t ChordTracer::Impl::media_in_faces(const FanScratch& s, const int64_t P[3], const Ray& ray, bool merged) const {
    const int64_t Q[3] = {P[0] + ray.d[0], P[1] + ray.d[1], P[2] + ray.d[2]};
    uint64_t media_in = 0;
    for (const OriginFace& face : s.origin.faces) {
        const FaceRegion& region = regions[face.region];
        if (!merged && (region.medium >= 64 || ((media_in >> region.medium) & 1) != 0)) continue;
        if (!(std::fabs(plane_dq(face.nf, face.dp, ray.df)) <= face.tolerance)) continue;
        if (!over_region(region, Q)) continue;
        if (merged) return 1;
        media_in |= uint64_t(1) << region.medium;
    }
    return media_in;
}

void ChordTracer::Impl::prepare_origin(const int64_t P[3], float origin_clearance, FanScratch& s,
                                       const ChordTracer::HullSides* hull, size_t point) const {
    origin_ring(P, s);
    start_winding(P, s, origin_clearance);
    FanOrigin& o = s.origin;
    o.hull_near.clear();
    o.hull_active.clear();
    o.hull_all = hull == nullptr || hull->beyond[point] != 0;
    if (o.hull_all) return;
    for (uint32_t e = hull->begin[point]; e < hull->begin[point + 1]; ++e) {
        const uint32_t entry = hull->entries[e];
        o.hull_near.push_back(entry);
        if ((entry & 3) != 1) continue;
        const HullPlane& h = hull_planes[entry >> 2];
        for (uint32_t m = h.first; m < h.first + h.count; ++m) {
            const ExactTriangle& tri = triangles[hull_members[m]];
            if (in_plane_point_on(tri, P) && !has_vertex(tri, P)) o.hull_active.push_back(hull_members[m]);
        }
    }
}

// The hull triangles' crossings of a chord from the origin whose end lies
// beyond none of the hull planes and near none that the origin lies near
// (else the chord searches their subtree, trace_fan()), as that search
// would find them (the leaf's tests, without its float filter, which only
// rules out what they rule out). Both ends are then on the inner side of
// every plane, or on it, and on the same plane only if one of them is
// beyond the tolerance: the chord can cross a plane only at an end that
// lies on it. At the end it gives t = 1, which changes nothing; at the
// origin, it crosses the triangles the origin lies on
// (FanOrigin::hull_active), unless it has them as a vertex
// (ring_crossings()'), and only those.
void ChordTracer::Impl::hull_crossings(const int64_t P[3], const FanOrigin& origin, Ray& ray) const {
    const double Pf[3] = {double(P[0]), double(P[1]), double(P[2])};
    for (uint32_t k : origin.hull_active) hull_crossing(k, P, Pf, ray);
}

// Whether two sorted lists of hull planes (HullSides' entries) share one.
bool shares_hull_plane(const uint32_t* a, size_t a_count, const uint32_t* b, size_t b_count) {
    size_t i = 0, j = 0;
    while (i < a_count && j < b_count) {
        const uint32_t pa = a[i] >> 2, pb = b[j] >> 2;
        if (pa == pb) return true;
        if (pa < pb) ++i;
        else ++j;
    }
    return false;
}

// Triangle k against one chord from P, as a leaf visit decides it.
void ChordTracer::Impl::hull_crossing(uint32_t k, const int64_t P[3], const double Pf[3], Ray& ray) const {
    const ExactTriangle& tri = triangles[k];
    const TrianglePlane& plane = planes[k];
    const double dp = plane_dp(plane, Pf);
    if (std::fabs(dp) <= surface_steps * plane.n_length) {
        if (has_vertex(tri, P)) return;
        add_if_in_plane(tri, plane, dp, P, ray);
    }
    int64_t V[3][3];
    for (size_t v = 0; v < 3; ++v)
        for (size_t x = 0; x < 3; ++x) V[v][x] = int64_t(tri.v[v][x]) - P[x];
    CrossingPlane crossing;
    crossing.init(tri, V);
    if (crossing.have_exact && crossing.num_sign == 0 && !in_plane_point_on(tri, P)) return;
    double t;
    if (!crossing.after_start(tri, V, ray, t) || t >= 1.0 || ends_at_vertex(V, ray.d)) return;
    int64_t X[3][3];
    edge_products(V, X);
    int side0 = 0;
    if (!exact_sides(ray.d, V, X, side0)) return;
    add_crossing(ray.crossings, t, -side0, tri.medium);
}

// The hull planes X (lattice) lies beyond or within the tolerance and two
// steps of (HullSides' entries: plane << 2 | side + 1), by plane; stops
// past limit.
void ChordTracer::Impl::hull_list(const int64_t X[3], std::vector<uint32_t>& entries, size_t limit) const {
    entries.clear();
    // dp in double is within 2^-19 |n| of n . X - n . a (|X| < 2^30, nf and
    // the offset rounded once each): two steps of margin cover it.
    constexpr double near_steps = surface_steps + 2.0;
    for (uint32_t g = 0; g < hull_planes.size(); ++g) {
        const HullPlane& h = hull_planes[g];
        const double dp = h.nf[0] * double(X[0]) + h.nf[1] * double(X[1]) + h.nf[2] * double(X[2]) - h.offset;
        if (dp < -near_steps * h.n_length) continue;
        const i128 side = i128(h.n[0]) * (X[0] - h.a[0]) + i128(h.n[1]) * (X[1] - h.a[1]) + i128(h.n[2]) * (X[2] - h.a[2]);
        entries.push_back(g << 2 | uint32_t(sign_of(side) + 1));
        if (entries.size() > limit) return;
    }
}

size_t ChordTracer::Impl::fan(const Vec3& origin, const Vec3* targets, size_t count, bool merged, double* out,
                              const float* clearances, float origin_clearance, FanScratch& s) const {
    const size_t outputs = merged ? 1 : media;
    std::fill(out, out + count * outputs, 0.0);
    if (triangles.empty() || count == 0) return 0;
    const auto Po = lattice.snap(origin);
    const int64_t P[3] = {Po[0], Po[1], Po[2]};
    prepare_origin(P, origin_clearance, s);
    return trace_fan(origin, P, targets, count, merged, out, clearances, origin_clearance, s);
}

// The chords from origin (P, snapped, with s.origin prepared for it) to
// targets[0, count) into out, which the caller has zeroed (chords of no
// length are left as they are).
size_t ChordTracer::Impl::trace_fan(const Vec3& origin, const int64_t P[3], const Vec3* targets, size_t count,
                                    bool merged, double* out, const float* clearances, float origin_clearance,
                                    FanScratch& s, const ChordTracer::HullSides* hull, size_t first_target) const {
    const size_t outputs = merged ? 1 : media;
    const uint64_t all_outputs = outputs >= 64 ? ~uint64_t(0) : (uint64_t(1) << outputs) - 1;
    size_t in_faces = 0;
    // Packets of the chords that need a traversal: not those of no length,
    // nor those that lie in a flat face all the way (their whole length).
    for (size_t next = 0; next < count;) {
        size_t n = 0;
        for (; next < count && n < packet; ++next) {
            const auto Q = lattice.snap(targets[next]);
            Ray& ray = s.rays[n];
            ray.aim(Q[0] - P[0], Q[1] - P[1], Q[2] - P[2], clearances ? clearances[next] : 0.0f, origin_clearance);
            if (ray.d[0] == 0 && ray.d[1] == 0 && ray.d[2] == 0) continue;
            if (!s.origin.faces.empty()) {
                const uint64_t in = media_in_faces(s, P, ray, merged);
                if (in == all_outputs && outputs <= 64) {
                    // What sweep() gives a chord inside from t = 0 to 1.
                    std::fill_n(out + next * outputs, outputs, length(sub(targets[next], origin)));
                    ++in_faces;
                    continue;
                }
                ray.full_media = in;
            }
            s.ray_target[n++] = next;
        }
        if (n == 0) break;
        // The rays whose ends lie beyond no hull plane, and near none
        // in common (HullSides), are given the hull triangles' crossings
        // directly (hull_crossings()); the others search their subtree.
        uint32_t hull_rays = ~0u;
        if (hull_split && hull != nullptr && !s.origin.hull_all) {
            hull_rays = 0;
            const uint32_t* near = s.origin.hull_near.data();
            const size_t near_count = s.origin.hull_near.size();
            for (size_t r = 0; r < n; ++r) {
                const size_t point = first_target + s.ray_target[r];
                const uint32_t b = hull->begin[point], e = hull->begin[point + 1];
                const bool search = hull->beyond[point] != 0 ||
                                    shares_hull_plane(near, near_count, hull->entries.data() + b, e - b);
                hull_rays |= uint32_t(search) << r;
            }
        }
        traverse(P, s, n, hull_rays);
        for (size_t r = 0; r < n; ++r) {
            const size_t target = s.ray_target[r];
            if (((hull_rays >> r) & 1) == 0) hull_crossings(P, s.origin, s.rays[r]);
            sweep(s.rays[r], merged, length(sub(targets[target], origin)), out + target * outputs, s);
        }
    }
    return in_faces;
}

// A block of fans a block of targets at a time: for each target block,
// every origin of [j0, j1) traces its chords to it. A fan sweeps the whole
// hierarchy, larger than L2 on the bottle; the chords from a block of
// nearby origins (cells are in Hilbert order) to a block of nearby targets
// cross one part of it, which then stays in cache for the block's other
// origins: 11-17% faster than fan by fan on the bottle at 56 (one thread,
// blocks of 8 to 256 origins and 64 to 1024 targets, each origin prepared
// again for every target block). The origins' FanOrigin are prepared once
// instead (preparing them per block of 256 targets cost 3-4% of the
// blocked time, per block of 64 9%) and swapped in turn into the scratch.
void ChordTracer::Impl::columns(const Vec3* points, const float* clearances, uint32_t j0, uint32_t j1, bool merged,
                                const ColumnSink& sink, FanScratch& s, const ChordTracer::HullSides* hull) const {
    const size_t outputs = merged ? 1 : media;
    thread_local std::vector<FanOrigin> origins;
    thread_local std::vector<std::array<int64_t, 3>> snapped;
    thread_local std::vector<double> out;
    const uint32_t n = j1 - j0;
    origins.resize(n);
    snapped.resize(n);
    out.resize(size_t(column_target_block) * outputs);
    const bool any = !triangles.empty();
    for (uint32_t j = j0; any && j < j1; ++j) {
        snapped[j - j0] = lattice.snap(points[j]);
        prepare_origin(snapped[j - j0].data(), clearances ? clearances[j] : 0.0f, s, hull, j);
        std::swap(s.origin, origins[j - j0]);
    }
    for (uint32_t i0 = 0; i0 + 1 < j1; i0 += column_target_block) {
        for (uint32_t j = std::max(j0, i0 + 1); j < j1; ++j) {
            const uint32_t count = std::min(column_target_block, j - i0);
            std::fill_n(out.begin(), size_t(count) * outputs, 0.0);
            if (any) {
                std::swap(s.origin, origins[j - j0]);
                trace_fan(points[j], snapped[j - j0].data(), points + i0, count, merged, out.data(),
                          clearances ? clearances + i0 : nullptr, clearances ? clearances[j] : 0.0f, s, hull, i0);
                std::swap(s.origin, origins[j - j0]);
            }
            sink(j, i0, count, out.data());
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
    s.winding = s.origin.start_winding;
    size_t nonzero = 0;
    for (int w : s.winding) nonzero += w != 0;
    s.inside.clear();
    // Without pieces in a face (most chords) each inside piece is added to
    // its output (zero before) as it is found: the sums of a list of them,
    // in the same order, with no list. A chord with media full in their
    // faces had pieces there, not collected (Ray::full_media): the other
    // media take the union as they would have with them, to the bit (the
    // union merges touching pieces, which the direct sums do not).
    const bool direct = on_face.empty() && ray.full_media == 0;
    auto emit = [&](double a, double b) {
        b = std::min(b, 1.0);
        if (!(b > a) || nonzero == 0) return;
        if (merged) {
            if (direct) result[0] += b - a;
            else add_interval(s.inside, a, b, 0);
        } else {
            for (size_t m = 0; m < media; ++m) {
                if (s.winding[m] == 0) continue;
                if (direct) result[m] += b - a;
                else add_interval(s.inside, a, b, uint16_t(m));
            }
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
    if (!direct) {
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
    for (uint64_t left = ray.full_media; left != 0; left &= left - 1) result[__builtin_ctzll(left)] = chord_length;
}


ChordTracer::ChordTracer(const std::vector<const Solid*>& solids, const Grid& grid) : impl_(new Impl) {
    // LUCENT_NO_FACE_REGIONS set traces the chords in flat faces too, for
    // the test that compares the two ways and for timing them.
    impl_->use_regions = std::getenv("LUCENT_NO_FACE_REGIONS") == nullptr;
    // LUCENT_NO_HULL_SPLIT set keeps the hull triangles in the one
    // hierarchy (the tree before hull_sides()), likewise.
    impl_->use_hull_split = std::getenv("LUCENT_NO_HULL_SPLIT") == nullptr;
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
size_t ChordTracer::flat_faces() const { return impl_->regions.size(); }
double chord_surface_tolerance(const Grid& grid) { return surface_steps / Lattice(grid).scale; }

// One scratch a thread, for fan() and columns() (its rays' lists keep
// their capacity from fan to fan).
static FanScratch& thread_scratch() {
    thread_local FanScratch scratch;
    return scratch;
}

void ChordTracer::thickness(const Vec3& p, const Vec3& q, bool merged, double* out) const {
    fan(p, &q, 1, merged, out);
}

size_t ChordTracer::fan(const Vec3& origin, const Vec3* targets, size_t count, bool merged, double* out,
                        const float* clearances, float origin_clearance) const {
    return impl_->fan(origin, targets, count, merged, out, clearances, origin_clearance, thread_scratch());
}

void ChordTracer::columns(const Vec3* points, const float* clearances, uint32_t j0, uint32_t j1, bool merged,
                          const ColumnSink& sink, const HullSides* hull) const {
    if (j0 >= j1) return;
    if (hull != nullptr && (hull->beyond.size() < j1 || hull->begin.size() < size_t(j1) + 1))
        throw Error(Status::runtime, "columns(): hull sides of fewer points than the columns");
    impl_->columns(points, clearances, j0, j1, merged, sink, thread_scratch(), hull);
}

// A list of more than this many hull planes near a point marks it beyond
// (HullSides): its chords search their subtree instead. A surface point
// lies near the planes of its own triangles (a vertex's ring, a face
// point's one or two); a voxel centre off a curved side can lie beyond
// many.
constexpr size_t hull_list_limit = 32;
// hull_sides() tests every point against every hull plane: past this many
// tests (a table's 65535 cells against 4096 planes) it marks every point
// beyond instead, so that its time stays a fraction of the chords'.
constexpr uint64_t hull_sides_max_tests = uint64_t(1) << 28;

ChordTracer::HullSides ChordTracer::hull_sides(const Vec3* points, size_t count) const {
    HullSides sides;
    sides.begin.assign(count + 1, 0);
    sides.beyond.assign(count, 0);
    if (!impl_->hull_split) return sides;
    if (uint64_t(count) * impl_->hull_planes.size() > hull_sides_max_tests) {
        std::fill(sides.beyond.begin(), sides.beyond.end(), uint8_t(1));
        return sides;
    }
    std::vector<std::vector<uint32_t>> lists(count);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, count), [&](const tbb::blocked_range<size_t>& range) {
        for (size_t i = range.begin(); i < range.end(); ++i) {
            const auto X = impl_->lattice.snap(points[i]);
            const int64_t P[3] = {X[0], X[1], X[2]};
            impl_->hull_list(P, lists[i], hull_list_limit);
        }
    });
    for (size_t i = 0; i < count; ++i) {
        bool beyond = lists[i].size() > hull_list_limit;
        for (uint32_t e : lists[i]) beyond |= (e & 3) == 2;
        if (beyond) {
            sides.beyond[i] = 1;
            lists[i].clear();
        }
        sides.begin[i + 1] = sides.begin[i] + uint32_t(lists[i].size());
        sides.entries.insert(sides.entries.end(), lists[i].begin(), lists[i].end());
    }
    return sides;
}

size_t ChordTracer::hull_triangles() const { return impl_->hull_split ? impl_->triangles.size() - impl_->hull_first : 0; }

// The squared distance from q to tri's edges, but those ending at vertex
// `skip` (0..2; 3 skips none). Lattice coordinates are exact in double; the
// nearest points round within 1e-6 lattice steps.
static double distance2_to_edges(const int64_t q[3], const ExactTriangle& tri, uint32_t skip) {
    const Vec3 p{double(q[0]), double(q[1]), double(q[2])};
    double best = INFINITY;
    for (uint32_t e = 0; e < 3; ++e) {
        if (e == skip || (e + 1) % 3 == skip) continue;
        const int32_t* a = tri.v[e];
        const int32_t* b = tri.v[(e + 1) % 3];
        const Vec3 va{double(a[0]), double(a[1]), double(a[2])}, vb{double(b[0]), double(b[1]), double(b[2])};
        best = std::min(best, distance_squared(p, nearest_on_segment(p, va, vb)));
    }
    return best;
}

// Squared distance from the lattice point q to the triangle: the plane's,
// when q projects inside the triangle (decided exactly: the three signs of
// n . (edge x (q - start)) in 128-bit integers, |n . (q - a)| too), else the
// nearest edge's. Robust for slivers, whose closest-point regions rounding
// would scramble in floating point.
static double distance2_to_triangle(const int64_t q[3], const ExactTriangle& tri) {
    bool inside = true;
    for (size_t e = 0; e < 3 && inside; ++e) {
        const int32_t* a = tri.v[e];
        const int32_t* b = tri.v[(e + 1) % 3];
        const int64_t ab[3] = {int64_t(b[0]) - a[0], int64_t(b[1]) - a[1], int64_t(b[2]) - a[2]};
        const int64_t aq[3] = {q[0] - a[0], q[1] - a[1], q[2] - a[2]};
        // |ab|, |aq| < 2^31: the cross product fits 63 bits, its dot with n 126.
        const int64_t c[3] = {ab[1] * aq[2] - ab[2] * aq[1], ab[2] * aq[0] - ab[0] * aq[2], ab[0] * aq[1] - ab[1] * aq[0]};
        inside = i128(tri.n[0]) * c[0] + i128(tri.n[1]) * c[1] + i128(tri.n[2]) * c[2] >= 0;
    }
    if (inside) {
        const i128 height = i128(tri.n[0]) * (q[0] - tri.v[0][0]) + i128(tri.n[1]) * (q[1] - tri.v[0][1]) +
                            i128(tri.n[2]) * (q[2] - tri.v[0][2]);
        const double n2 = double(tri.n[0]) * double(tri.n[0]) + double(tri.n[1]) * double(tri.n[1]) +
                          double(tri.n[2]) * double(tri.n[2]);
        const double h = double(height);
        return h * h / n2;
    }
    return distance2_to_edges(q, tri, 3);
}

// Half the distance, in lattice steps, from Q to the nearest triangle that
// does not have Q as a vertex, or to the far edge of one that does, less a
// step for the roundings (0 when one passes within two steps of Q). On a
// closed mesh a far edge is shared with a triangle without Q, so it changes
// nothing there; it bounds, on any mesh, how near Q a chord lying in the
// plane of a triangle at Q can begin to run over it (Ray::t_end).
double ChordTracer::Impl::clearance(const int64_t Q[3]) const {
    if (triangles.empty()) return 0.0;
    const double q[3] = {double(Q[0]), double(Q[1]), double(Q[2])};
    double best2 = INFINITY;
    // Squared distance to a node's (widened, float) box: a lower bound.
    auto box2 = [&](const Node& node) {
        double sum = 0.0;
        for (size_t a = 0; a < 3; ++a) {
            const double gap = std::max({double(node.lo[a]) - q[a], q[a] - double(node.hi[a]), 0.0});
            sum += gap * gap;
        }
        return sum;
    };
    // Depth-first, the nearer child first.
    thread_local std::vector<std::pair<double, uint32_t>> stack;
    stack.assign(1, {box2(nodes[0]), 0u});
    while (!stack.empty()) {
        const auto [near2, index] = stack.back();
        stack.pop_back();
        if (near2 >= best2) continue;
        const Node& node = nodes[index];
        if (node.count == 0) {
            const double l = box2(nodes[node.first]), r = box2(nodes[node.first + 1]);
            if (l < r) {
                stack.emplace_back(r, node.first + 1);
                stack.emplace_back(l, node.first);
            } else {
                stack.emplace_back(l, node.first);
                stack.emplace_back(r, node.first + 1);
            }
            continue;
        }
        for (uint32_t k = node.first; k < node.first + node.count; ++k) {
            const ExactTriangle& tri = triangles[k];
            // With Q as a vertex, its far edge: where a chord to Q lying in
            // the triangle's plane begins to run over it.
            const uint32_t at = uint32_t(vertex_index(tri, Q));
            best2 = std::min(best2, at < 3 ? distance2_to_edges(Q, tri, at) : distance2_to_triangle(Q, tri));
        }
    }
    if (!std::isfinite(best2)) return double(lattice_half);
    return std::max(0.0, 0.5 * std::sqrt(best2) - 1.0);
}

std::vector<float> ChordTracer::end_clearances(const Vec3* points, size_t count) const {
    std::vector<float> out(count);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, count, 64), [&](const tbb::blocked_range<size_t>& range) {
        for (size_t i = range.begin(); i != range.end(); ++i) {
            const auto Q = impl_->lattice.snap(points[i]);
            const int64_t q[3] = {Q[0], Q[1], Q[2]};
            // Rounded down, so the float never exceeds the double.
            const double c = impl_->clearance(q);
            float f = float(c);
            if (double(f) > c) f = std::nextafter(f, 0.0f);
            out[i] = f;
        }
    });
    return out;
}

// Columns a block in exact_chords (ChordTracer::columns()): 8 to 256 each
// gave 11-17% over fan by fan on the bottle at 56 (docs/chords.md); 32
// gives its default bake (9600 cells) 300 blocks to balance over the
// threads.
constexpr uint32_t column_block = 32;

ChordTable exact_chords(const std::vector<const Solid*>& solids, const Cells& cells, const ChordsJob& job,
                        uint64_t max_bytes) {
    const uint32_t m = uint32_t(cells.cells.size());
    const size_t channels = job.merge_media ? 1 : solids.size();
    ChordTable table = chords_detail::new_table(m, channels, max_bytes);
    const ChordTracer tracer(solids, cells.grid);
    std::vector<Vec3> points(m);
    for (uint32_t i = 0; i < m; ++i) points[i] = cells.cells[i].endpoint(job.endpoints);
    const std::vector<float> clearances = tracer.end_clearances(points.data(), m);
    const ChordTracer::HullSides hull = tracer.hull_sides(points.data(), m);
    // Column j: the fan from point j to the points before it, traced a
    // block of columns at a time (ChordTracer::columns()).
    const ChordTracer::ColumnSink store = [&](uint32_t j, uint32_t i0, uint32_t count, const double* values) {
        const uint64_t base = packed_count(j) + i0;
        for (uint32_t i = 0; i < count; ++i)
            for (size_t c = 0; c < channels; ++c) table.thickness[c][base + i] = float(values[size_t(i) * channels + c]);
    };
    chords_detail::for_each_column_block(m, column_block, job, [&](uint32_t j0, uint32_t j1) {
        tracer.columns(points.data(), clearances.data(), j0, j1, job.merge_media, store, &hull);
    });
    return table;
}

}  // namespace lucent
