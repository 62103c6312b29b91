// lucent baker: triangle against axis-aligned box, the voxelizer's primitive.
//
// The grid stage visits the cells a triangle's bounds cover and asks three
// questions of each, one function per question:
//
//   triangle_overlaps_box     does the triangle reach this cell?
//   clip_triangle_to_box      which part of it lies in the cell?
//   point_of_triangle_in_box  one point of it that lies in the cell
//
//   #include "lucent/baker/box_triangle.hpp"
//
//   lucent::Box3 cell{{0, 0, 0}, {1, 1, 1}};
//   lucent::Vec3 p;
//   if (lucent::point_of_triangle_in_box(a, b, c, cell, p)) {
//       // p is in cell (lo <= p <= hi exactly) and on the triangle.
//   }
//
// Both sets are closed. A triangle that touches the box only at a face, an
// edge or a corner overlaps it, so a surface lying exactly on a cell boundary
// marks the cells on both sides (what a conservative voxelization needs).
//
// Degenerate input is handled as the point set it is: a zero-area triangle is
// a segment or a point, and overlaps the box when that segment or point
// touches it. A box with lo == hi on some axis is flat and still tested. A
// box with lo > hi on some axis, or any coordinate that is NaN or infinite,
// overlaps nothing: every function answers "no" (false, empty polygon).
//
// Precision: all arithmetic is done in double, relative to the box centre
// (the inputs are translated first), so a 1e-6 cell at 1e6 from the origin
// is tested as accurately as a unit cell at the origin. triangle_overlaps_box
// carries a bound on its own rounding error and never answers "no" for a
// triangle that touches the box: the error can only go the other way, so a
// triangle that misses the box by less than about 1e-14 times the larger of
// the box size and its vertices' distance from the box centre may count as
// overlapping (a 1e6-wide triangle whose plane passes 1e-9 from a cell
// may overlap it). The bound holds while the products it forms (coordinates
// relative to the box centre, cubed) neither overflow nor underflow:
// relative coordinates between about 1e-90 and 1e90, or exactly 0.
// Callers that need one consistent answer should take triangle_overlaps_box
// as the authority; the other two functions are consistent with it (see
// their contracts).
//
// triangle_overlaps_box does not allocate; the other two use small heap
// buffers. All are thread-safe (no shared state).
#pragma once

#include "lucent/baker/scene.hpp"

#include <vector>

namespace lucent {

// Axis-aligned box, lo <= hi componentwise; the closed set lo <= x <= hi.
struct Box3 {
    Vec3 lo{};
    Vec3 hi{};
};

// True when the closed triangle (a, b, c) and the closed box share a point.
// Separating-axis test over the 13 candidate axes (Akenine-Möller 2001: the 3
// box axes, the triangle normal, the 9 cross products of the box axes with
// the triangle edges); the edge axes alone also make it exact for zero-area
// triangles. Conservative under rounding, as described above.
bool triangle_overlaps_box(const Vec3& a, const Vec3& b, const Vec3& c, const Box3& box);

// The part of the triangle inside the box, by Sutherland-Hodgman clipping
// against the box's 6 planes: a convex polygon, its vertices in order around
// it, consecutive duplicates removed, every vertex inside the box (clamped:
// lo <= v <= hi exactly) and on the triangle to within rounding. At most 9
// vertices (3, plus one per plane).
//
// Empty when triangle_overlaps_box is false. When the triangle only touches
// the box, the result is the touching set, of zero area: usually 1 vertex
// (touching at a point) or 2 (along a segment); a triangle lying in a face
// plane gives its part of that face, a real polygon. A zero-area
// triangle gives points of its segment. Because a touching point is found by
// rounded intersection arithmetic, a triangle that only touches the box may
// also come back empty although triangle_overlaps_box is true;
// point_of_triangle_in_box covers that case.
std::vector<Vec3> clip_triangle_to_box(const Vec3& a, const Vec3& b, const Vec3& c, const Box3& box);

// A point of the triangle that lies in the box: the area centroid of the
// clipped polygon, or the average of its vertices when it has zero area (the
// triangle only touches the box, or has zero area itself). When clipping
// loses a touching point to rounding, the point of the triangle nearest the
// box is used instead. Returns false, leaving out unchanged, exactly when
// triangle_overlaps_box is false.
//
// The result is inside the box exactly (clamped: lo <= out <= hi) and on the
// triangle to within rounding: a few 1e-16 times the coordinates' distance
// from the box centre, plus the last rounding to an absolute position, so a
// 1e-6 cell at 1e6 from the origin gets a point within about 1e-10 (an ulp
// of 1e6) of the triangle.
bool point_of_triangle_in_box(const Vec3& a, const Vec3& b, const Vec3& c, const Box3& box,
                              Vec3& out);

}  // namespace lucent
