// lucent baker, stage 5: Chords, the thickness of every cell pair.
//
// A chord is the segment between the representative points (cells.hpp) of two
// cells i <= j; its thickness in a medium is the length of the chord inside
// that medium. The table is symmetric, so only i <= j is computed, in the
// packed order of the runtime (lucent/packed.hpp): entry k = j(j+1)/2 + i.
//
// Two engines fill the table:
//
// - exact (`--thickness exact`, the default): the chord's line is intersected
//   with the triangles (ChordTracer), the crossings are sorted, and the
//   winding number of each medium along the line says which pieces are
//   inside. What counts as inside is the closed solid: a chord that runs
//   along a face (two cells on one flat side) is inside along that face.
// - voxel (`--thickness voxel`, the paper's method): the chord is walked
//   through the grid with a 3D DDA (Amanatides & Woo) and the length of each
//   piece inside a voxel whose centre is inside the medium is summed. Its
//   error is of the order of a voxel wherever the chord runs near a surface.
//
// Both results are deterministic and independent of the thread count: each
// entry is computed by one thread from its two endpoints alone.
#pragma once

#include "lucent/baker/cells.hpp"
#include "lucent/baker/grid.hpp"

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

namespace lucent {

struct ChordTable {
    uint32_t cell_count = 0;
    // thickness[channel][packed_index(i, j)] in mesh units.
    std::vector<std::vector<float>> thickness;
};

// What both engines are told.
struct ChordsJob {
    Endpoints endpoints = Endpoints::surface;
    // true: one channel, material wherever any medium is (the paper's single
    // medium); false: one channel per medium of the voxelization.
    bool merge_media = false;
    // Called now and then with the fraction done in [0, 1], from worker
    // threads (so it must be thread-safe); may be empty.
    std::function<void(double)> on_progress;
};

// Thickness of every chord by voxel counting. Memory: 4 bytes per entry and
// channel, M(M+1)/2 entries; throws Error(Status::usage) when that exceeds
// max_bytes.
ChordTable voxel_chords(const Voxelization& vox, const Cells& cells, const ChordsJob& job,
                        uint64_t max_bytes = uint64_t(8) << 30);

// The media's inside bits per voxel (Grid::index order), as voxel_chords
// walks them: bit m set where medium m's voxel centre is inside, or, merged,
// bit 0 where any medium's is. Throws Error(Status::unsupported) past 8
// media.
std::vector<uint8_t> voxel_medium_bits(const Voxelization& vox, bool merged);

// Length of the segment [p, q] inside the voxels with any bit of `mask` set
// in voxel_bits (one byte per voxel, Grid::index order), by voxel_chords'
// scalar walk. p and q are meant to lie in the grid: a point outside starts
// or ends the walk in the nearest voxel, and the result is never negative.
// With voxel_bits the media's inside bits (bit m: medium m) and
// one medium's bit as the mask, it is that medium's table entry in double
// wherever no voxel holds two media. Exposed for tests; throws
// Error(Status::usage) when voxel_bits is not one byte per voxel.
double voxel_segment_length(const Grid& grid, const std::vector<uint8_t>& voxel_bits, uint8_t mask,
                            const Vec3& p, const Vec3& q);

// voxel_chords' sums for column j (chord (i, j) for every i < j, channel c at
// sums[i * channels + c]) in double, by its walk of `lanes` chords at a time:
// 1 (scalar), 4 (AVX2) or 8 (AVX-512), for tests that compare them. Returns
// false, and leaves sums alone, when this build or CPU has no such walk.
// (voxel_chords takes the widest; LUCENT_NO_AVX512 keeps it to 4 lanes,
// LUCENT_NO_AVX2 to the scalar walk.)
bool voxel_column_sums(const Voxelization& vox, const Cells& cells, const ChordsJob& job, uint32_t j, uint32_t lanes,
                       std::vector<double>& sums);

// The exact engine's queries: the solids (all of one mesh, one medium each)
// prepared once, then the thickness of any segment, from any thread.
//
// Method. Coordinates are snapped to an integer lattice of 2^29 to 2^30 steps
// across the grid (a step is at most 2e-9 of it), so every predicate below is
// exact in 64- and 128-bit integers. The line through p and q is tested
// against each candidate triangle (from a bounding volume hierarchy) by the
// signs of its Pluecker products with the three edges; a zero sign (the line
// through an edge or a vertex) is decided by a symbolic shift of the whole
// line by (e, e^2, e^3), e -> 0, the same for every triangle, so a crossing
// at a shared edge or vertex is counted by exactly one triangle and a
// tangent touch by none or two of opposite sign. The crossings are sorted
// along the chord; the chord is inside where the medium's winding number is
// not zero. The shift also moves the chord's start off every plane, so the
// winding number at the start is well defined even for a start on the
// surface: it is computed once per origin (one ray to outside the mesh),
// and each chord is then traced from its start to its end only.
//
// The shifted line misses what it only touches, so pieces of the chord that
// lie in a face are added back: for every triangle whose plane holds both
// endpoints (within surface_tolerance(), four lattice steps, which absorbs
// the rounding of points computed on a face), the part of the chord over
// the triangle counts as inside. The thickness is then the length of the
// chord inside the closed solid.
class ChordTracer {
public:
    ChordTracer(const std::vector<const Solid*>& solids, const Grid& grid);
    ~ChordTracer();
    ChordTracer(const ChordTracer&) = delete;
    ChordTracer& operator=(const ChordTracer&) = delete;

    size_t media() const;
    // Writes the thickness of [p, q] in mesh units: out[m] for each medium
    // m < media(), or, when merged, the length inside any medium to out[0].
    // p and q must lie in the grid's box. Thread-safe.
    void thickness(const Vec3& p, const Vec3& q, bool merged, double* out) const;
    // The chords from one origin to each of targets[0, count): their
    // thickness to out[k * outputs + m], outputs = merged ? 1 : media().
    // Faster per chord than thickness(): the chords share the winding
    // number at the origin and are traversed 32 at a time. clearances, when
    // given, are end_clearances() of the targets, and origin_clearance, when
    // not 0, the origin's: the same result to the bit, sooner (the
    // triangles at each chord's end are ruled out early, and its box tests
    // start past the origin's clearance).
    // Returns how many of the chords lay in a flat face (flat_faces()) and
    // were answered without a traversal.
    size_t fan(const Vec3& origin, const Vec3* targets, size_t count, bool merged, double* out,
               const float* clearances = nullptr, float origin_clearance = 0.0f) const;
    // Receives columns()' results: the chords (i0 + k, j), k < count, their
    // thickness to values[k * outputs + m] (as fan()'s out).
    using ColumnSink = std::function<void(uint32_t j, uint32_t i0, uint32_t count, const double* values)>;
    // Columns [j0, j1) of a table (none when j0 >= j1; points holds at
    // least j1): for each j, the fan from points[j] to points[0, j) (as
    // fan(), with clearances the points' end_clearances() or null), handed
    // to sink a block of targets at a time (each (j, i) once, every i < j,
    // in no stated order). The same bits as fan() column
    // by column, sooner: every origin of the block traces its chords to a
    // block of targets before the next block, so the part of the hierarchy
    // they cross stays in cache. Thread-safe (one sink call at a time per
    // calling thread).
    // With hull, hull_sides() of the points (at least j1 of them, else it
    // throws): the same bits again, sooner (most chords skip the hull
    // triangles' part of the hierarchy).
    struct HullSides;
    void columns(const Vec3* points, const float* clearances, uint32_t j0, uint32_t j1, bool merged,
                 const ColumnSink& sink, const HullSides* hull = nullptr) const;
    // The triangles in a face of the convex hull of the mesh's vertices
    // (its outermost surface: a box's sides, a bottle's outer wall but its
    // concave parts, part of a torus's outer half) have every vertex, and
    // so every surface point up to the rounding, on the inner side of their
    // plane. A chord meets one only where an end lies beyond the plane or
    // within surface_tolerance() (and two lattice steps) of it. Each
    // point's hull planes within that distance, for columns(): a chord
    // whose ends lie beyond none and near none in common skips the
    // hierarchy's hull part (it can cross a hull triangle only at its
    // origin, where the origin lies on one). A point beyond a hull plane
    // (the rounding puts surface points up to a step off their triangle's
    // plane, on either side) or near too many is marked beyond, and its
    // chords search the hull part as fan()'s do.
    struct HullSides {
        std::vector<uint32_t> begin;    // point k's entries: entries[begin[k], begin[k + 1])
        std::vector<uint32_t> entries;  // a hull plane's number << 2 | the point's side of it + 1 (0 inside)
        std::vector<uint8_t> beyond;    // 1: the point is marked beyond (no entries)
    };
    HullSides hull_sides(const Vec3* points, size_t count) const;
    // How many triangles are hull triangles in the sense above (0 when all
    // or none are: the hierarchy is then not split). For tests and timing.
    size_t hull_triangles() const;
    // For each point, a lower bound of half its distance to the nearest
    // triangle that does not have it as a vertex (half the distance less a
    // lattice step; 0 for a point on a face; in the tracer's own units):
    // what fan() may know of targets it meets often.
    std::vector<float> end_clearances(const Vec3* points, size_t count) const;
    // The distance within which a chord counts as lying in a face's plane.
    double surface_tolerance() const;
    // The flat faces fan() answers its chords in without a traversal: the
    // convex polygons, wider than two voxels, of coplanar triangles of one
    // medium sharing edges (a box's side tiled in squares, a cylinder's
    // cap). A chord whose endpoints both lie in such a face (over it,
    // and within surface_tolerance() of its plane less a thousandth of a
    // step, so that each of its triangles' own tests agree) lies in it all
    // the way, inside for its whole length, so its thickness in that
    // medium is its length: what a traversal finds for it, without one, up
    // to the rounding of the traversal's union of its pieces (1e-15 of the
    // chord). When the chord lies in faces of some media but not all, the
    // others are traced. 0 when LUCENT_NO_FACE_REGIONS is set (for tests
    // and timing).
    size_t flat_faces() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// ChordTracer::surface_tolerance() of a tracer on this grid.
double chord_surface_tolerance(const Grid& grid);

// Thickness of every chord by the exact engine; memory and errors as for
// voxel_chords.
ChordTable exact_chords(const std::vector<const Solid*>& solids, const Cells& cells, const ChordsJob& job,
                        uint64_t max_bytes = uint64_t(8) << 30);

// The reference engine, built on CGAL, for tests and the benchmark only: an
// AABB tree gives every intersection of the segment with the triangles; the
// pieces between consecutive intersections are inside where the winding
// number at a point of theirs off the boundary is not zero (each shell's
// parity by CGAL's Side_of_triangle_mesh, times its orientation); pieces
// lying in a face, over a triangle whose plane holds both endpoints within
// `surface_tolerance`, count as inside, as in ChordTracer. Slow (hundreds of
// microseconds a chord) and independent of ChordTracer's predicates and
// traversal. It works in double: a chord along an edge whose endpoints are
// a rounding off it (computed on it) can come out outside both faces,
// where ChordTracer, on its lattice, finds it in them (fuzz_chords skips
// those).
class ReferenceChordTracer {
public:
    ReferenceChordTracer(const std::vector<const Solid*>& solids, double surface_tolerance);
    ~ReferenceChordTracer();
    ReferenceChordTracer(const ReferenceChordTracer&) = delete;
    ReferenceChordTracer& operator=(const ReferenceChordTracer&) = delete;
    // As ChordTracer::thickness. Not thread-safe (CGAL's trees are shared).
    void thickness(const Vec3& p, const Vec3& q, bool merged, double* out) const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace lucent
