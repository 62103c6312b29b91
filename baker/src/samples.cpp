// lucent baker: the paper's three scenes, generated procedurally.
//
// Orientation rule for every sample: a triangle is counter-clockwise seen from
// outside the medium it bounds, so its right-hand normal points away from the
// material (into air, or into the neighbouring medium). Vertex normals follow
// the same side.
//
// Watertightness: solids.hpp welds vertices with bitwise-equal positions, so
// every position that two patches share (cube edges, seams, disc rims, the
// liquid/glass interface) is computed from the same doubles by the same
// expression, and values that are exactly 0 or exactly on a face are produced
// exactly rather than by a rounded sin/cos.
#include "lucent/baker/samples.hpp"

#include "lucent/baker/error.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace lucent {
namespace {

constexpr double pi = 3.14159265358979323846;

// -0.0 and +0.0 have different bits: a position computed as -r * 0.0 on one
// patch would not weld with +0.0 on another, and the bytes written would
// depend on which expression produced the zero.
double clean(double v) { return v == 0.0 ? 0.0 : v; }

struct CosSin {
    double c;
    double s;
};

// cos and sin of 2*pi*i/n. When n is a multiple of 4 the angle is reduced to
// the first quadrant and rotated back by quarter turns, so quarter turns are
// exact (cos(pi/2) is 0, not 6e-17) and the four quadrants are exact mirrors.
CosSin unit_circle(int i, int n) {
    i = ((i % n) + n) % n;
    if (n % 4 == 0) {
        const int quarter = n / 4;
        const int quadrant = i / quarter;
        const int rem = i % quarter;
        const double a = 2.0 * pi * static_cast<double>(rem) / static_cast<double>(n);
        double c = std::cos(a);
        double s = std::sin(a);
        for (int q = 0; q < quadrant; ++q) {
            const double t = c;
            c = -s;
            s = t;
        }
        return {clean(c), clean(s)};
    }
    const double a = 2.0 * pi * static_cast<double>(i) / static_cast<double>(n);
    double c = std::cos(a);
    double s = std::sin(a);
    // Without the quadrant reduction the only exact angles left are 0 and
    // (for even n) pi; snap the tiny residues rounding leaves there.
    if (std::fabs(c) < 1e-15) c = 0.0;
    if (std::fabs(s) < 1e-15) s = 0.0;
    return {clean(c), clean(s)};
}

// (1 - s) * a + s * b returns a exactly at s = 0 and b exactly at s = 1, which
// a + (b - a) * s does not: the ends of a subdivided segment must be the same
// doubles as the segment's end points used elsewhere.
double lerp(double a, double b, double s) { return (1.0 - s) * a + s * b; }

std::array<float, 3> unit_normal(double x, double y, double z) {
    const double len = std::sqrt(x * x + y * y + z * z);
    return {static_cast<float>(x / len), static_cast<float>(y / len),
            static_cast<float>(z / len)};
}

uint32_t add_vertex(Primitive& prim, double x, double y, double z,
                    const std::array<float, 3>& normal) {
    const auto index = static_cast<uint32_t>(prim.positions.size());
    prim.positions.push_back({clean(x), clean(y), clean(z)});
    prim.normals.push_back(normal);
    return index;
}

void add_triangle(Primitive& prim, uint32_t a, uint32_t b, uint32_t c, bool flip) {
    prim.indices.push_back(a);
    prim.indices.push_back(flip ? c : b);
    prim.indices.push_back(flip ? b : c);
}

// One ring of a surface of revolution around +Y: radius r at height y, with
// the profile's outward normal (nr, ny) in the (radius, height) plane. A ring
// with r == 0 is a pole: one vertex, joined to its neighbour ring by a fan.
struct Ring {
    double r;
    double y;
    double nr;
    double ny;
};

// Revolves a smooth run of rings into `prim`. Ring k at angle phi_j sits at
// (r cos phi, y, -r sin phi) (a rotation about +Y). With the rings listed in
// profile order, the profile normal is (dy, -dr) of the profile direction, so
// a profile that runs bottom pole -> out -> up -> in -> top pole gets outward
// normals; `flip` reverses winding and normals for surfaces that bound the
// material from the inside. `seam` duplicates the column at phi = 2*pi (same
// cos/sin entries, so bitwise equal to column 0) instead of wrapping indices.
void revolve(Primitive& prim, const std::vector<Ring>& rings,
             const std::vector<CosSin>& circle, bool seam, bool flip) {
    const int segments = static_cast<int>(circle.size());
    const int columns = seam ? segments + 1 : segments;
    const double sign = flip ? -1.0 : 1.0;
    std::vector<std::vector<uint32_t>> ids(rings.size());
    for (size_t k = 0; k < rings.size(); ++k) {
        const Ring& ring = rings[k];
        if (ring.r == 0.0) {
            ids[k].push_back(add_vertex(prim, 0.0, ring.y, 0.0,
                                        unit_normal(0.0, sign * ring.ny, 0.0)));
            continue;
        }
        for (int j = 0; j < columns; ++j) {
            const CosSin& cs = circle[static_cast<size_t>(j % segments)];
            ids[k].push_back(add_vertex(
                prim, ring.r * cs.c, ring.y, -ring.r * cs.s,
                unit_normal(sign * ring.nr * cs.c, sign * ring.ny, -sign * ring.nr * cs.s)));
        }
    }
    // Column j + 1 of the last quad: wraps to 0 without a seam.
    auto next = [&](int j) { return seam ? j + 1 : (j + 1) % segments; };
    for (size_t k = 0; k + 1 < rings.size(); ++k) {
        const std::vector<uint32_t>& a = ids[k];
        const std::vector<uint32_t>& b = ids[k + 1];
        for (int j = 0; j < segments; ++j) {
            const auto j0 = static_cast<size_t>(j);
            const auto j1 = static_cast<size_t>(next(j));
            if (a.size() == 1) {
                add_triangle(prim, a[0], b[j1], b[j0], flip);
            } else if (b.size() == 1) {
                add_triangle(prim, a[j0], a[j1], b[0], flip);
            } else {
                add_triangle(prim, a[j0], a[j1], b[j0], flip);
                add_triangle(prim, a[j1], b[j1], b[j0], flip);
            }
        }
    }
}

std::vector<CosSin> circle_table(int segments) {
    std::vector<CosSin> table;
    table.reserve(static_cast<size_t>(segments));
    for (int j = 0; j < segments; ++j) table.push_back(unit_circle(j, segments));
    return table;
}

Scene make_scene(const std::string& name) {
    Scene scene;
    scene.source_path = "sample:" + name;
    scene.format = "sample";
    Mesh mesh;
    mesh.name = name;
    scene.meshes.push_back(mesh);
    Instance instance;
    instance.mesh = 0;
    instance.node_name = name;
    instance.node = 0;
    instance.world = identity_matrix();
    scene.instances.push_back(instance);
    return scene;
}

Material translucent_material(const std::string& name, std::array<double, 3> color,
                              double distance, double thickness, double ior) {
    Material m;
    m.name = name;
    m.has_volume = true;
    m.has_transmission = true;
    m.transmission_factor = 1.0;
    m.attenuation_color = color;
    m.attenuation_distance = distance;
    m.thickness_factor = thickness;
    m.base_color = {1.0, 1.0, 1.0, 1.0};
    m.ior = ior;
    return m;
}

// ---------------------------------------------------------------- cube-cavity

// 6 faces of 9 x 9 vertices (486) plus a 48 x 32 UV sphere with a seam column
// (2 + 31 * 49 = 1521): 2007 vertices, near the paper's 2020.
constexpr int cube_cells = 8;
constexpr int sphere_segments = 48;
constexpr int sphere_stacks = 32;
constexpr double cavity_radius = 0.3;

void add_cube_face(Primitive& prim, int axis, double side) {
    // (u, v, axis) is a right-handed frame, so u x v is +axis; the negative
    // face swaps u and v to keep the outward normal on the right-hand side.
    int u = (axis + 1) % 3;
    int v = (axis + 2) % 3;
    if (side < 0) std::swap(u, v);
    std::array<double, 3> n = {0.0, 0.0, 0.0};
    n[static_cast<size_t>(axis)] = side;
    const std::array<float, 3> normal = unit_normal(n[0], n[1], n[2]);
    const uint32_t base = static_cast<uint32_t>(prim.positions.size());
    constexpr int count = cube_cells + 1;
    for (int j = 0; j < count; ++j) {
        for (int i = 0; i < count; ++i) {
            // Every face uses the same grid coordinates and the face value is
            // exactly +-0.5, so vertices on shared cube edges are bitwise equal.
            std::array<double, 3> p = {0.0, 0.0, 0.0};
            p[static_cast<size_t>(axis)] = 0.5 * side;
            p[static_cast<size_t>(u)] = lerp(-0.5, 0.5, static_cast<double>(i) / cube_cells);
            p[static_cast<size_t>(v)] = lerp(-0.5, 0.5, static_cast<double>(j) / cube_cells);
            add_vertex(prim, p[0], p[1], p[2], normal);
        }
    }
    for (int j = 0; j < cube_cells; ++j) {
        for (int i = 0; i < cube_cells; ++i) {
            const uint32_t a = base + static_cast<uint32_t>(j * count + i);
            const uint32_t b = a + 1;
            const uint32_t c = a + count + 1;
            const uint32_t d = a + count;
            add_triangle(prim, a, b, c, false);
            add_triangle(prim, a, c, d, false);
        }
    }
}

Scene make_cube_cavity() {
    Scene scene = make_scene("cube-cavity");
    Primitive prim;
    prim.material = 0;
    for (int axis = 0; axis < 3; ++axis) {
        add_cube_face(prim, axis, 1.0);
        add_cube_face(prim, axis, -1.0);
    }
    // The sphere as a revolved half circle from the bottom pole to the top:
    // latitude theta_i = pi * i / stacks is step i of a 2 * stacks circle, so
    // the poles and the equator are exact.
    std::vector<Ring> rings;
    for (int i = 0; i <= sphere_stacks; ++i) {
        const CosSin t = unit_circle(i, 2 * sphere_stacks);
        rings.push_back({cavity_radius * t.s, -cavity_radius * t.c, t.s, -t.c});
    }
    // The material lies outside the sphere: its outside is the cavity, so the
    // sphere's triangles and normals face the centre.
    revolve(prim, rings, circle_table(sphere_segments), /*seam=*/true, /*flip=*/true);
    scene.meshes[0].primitives.push_back(prim);
    scene.materials.push_back(
        translucent_material("cube-material", {0.9, 0.55, 0.35}, 0.5, 1.0, 1.5));
    return scene;
}

// ---------------------------------------------------------------------- torus

constexpr int torus_segments = 96;
constexpr double torus_major = 1.0;
constexpr double torus_minor = 0.4;

Scene make_torus() {
    Scene scene = make_scene("torus");
    Primitive prim;
    prim.material = 0;
    const std::vector<CosSin> circle = circle_table(torus_segments);
    constexpr int n = torus_segments;
    // Vertex (i, j): i around the z axis, j around the tube. Indices wrap in
    // both directions, so there is no seam to duplicate.
    for (int i = 0; i < n; ++i) {
        const CosSin& u = circle[static_cast<size_t>(i)];
        for (int j = 0; j < n; ++j) {
            const CosSin& v = circle[static_cast<size_t>(j)];
            const double ring = torus_major + torus_minor * v.c;
            add_vertex(prim, ring * u.c, ring * u.s, torus_minor * v.s,
                       unit_normal(v.c * u.c, v.c * u.s, v.s));
        }
    }
    // d/du x d/dv points away from the tube's core circle, so (i,j) ->
    // (i+1,j) -> (i+1,j+1) is counter-clockwise seen from outside.
    auto id = [](int i, int j) { return static_cast<uint32_t>((i % n) * n + (j % n)); };
    for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) {
            add_triangle(prim, id(i, j), id(i + 1, j), id(i + 1, j + 1), false);
            add_triangle(prim, id(i, j), id(i + 1, j + 1), id(i, j + 1), false);
        }
    }
    scene.meshes[0].primitives.push_back(prim);
    scene.materials.push_back(
        translucent_material("torus-material", {0.4, 0.8, 0.5}, 0.6, 0.8, 1.5));
    return scene;
}

// --------------------------------------------------------------------- bottle

// Outer profile, bottom to top: a flat bottom disc, a straight body, a
// shoulder made of a convex arc, a straight cone and a concave arc (all
// tangent-continuous), a straight neck and a flat top disc. Circular arcs and
// lines have exact offset curves, so the inner wall is the true inward offset
// by the wall thickness: the convex arc keeps its centre with radius
// rho1 - t (rho1 > t, no cusp), the concave one radius rho2 + t. A smooth
// (cosine) shoulder of this height would have a curvature radius below t and
// its offset would fold over.
constexpr double bottle_height = 1.0;
constexpr double wall = 0.03 * bottle_height;
constexpr double body_radius = 0.30;
constexpr double neck_radius = 0.10;
constexpr double body_top = 0.60;   // where the shoulder starts
constexpr double liquid_level = 0.5;
constexpr double shoulder_rho1 = 0.08;  // convex arc, body side
constexpr double shoulder_rho2 = 0.04;  // concave arc, neck side
// The cone is tilted 70 degrees from vertical: 7/36 of a turn.
constexpr int cone_turn_num = 7;
constexpr int cone_turn_den = 36;

constexpr int bottle_segments = 72;
constexpr int bottom_rings = 14;   // concentric rings of the bottom disc
constexpr int lower_steps = 28;    // body, bottom .. liquid level
constexpr int upper_steps = 5;     // body, liquid level .. body_top
constexpr int arc1_steps = 6;
constexpr int cone_steps = 6;
constexpr int arc2_steps = 4;
constexpr int neck_steps = 12;
constexpr int top_rings = 5;       // concentric rings of the top disc
constexpr int liquid_top_rings = 14;

struct BottleProfile {
    std::vector<Ring> bottom;  // centre -> rim, normal (0,-1)
    std::vector<Ring> wall;    // bottom corner -> top corner, smooth
    std::vector<Ring> top;     // rim -> centre, normal (0,1)
};

// The profile offset inwards by `offset` (0: outer surface, wall: inner).
BottleProfile bottle_profile(double offset) {
    BottleProfile p;
    const double bottom = offset;
    const double top = bottle_height - offset;
    const double rb = body_radius - offset;
    const double rn = neck_radius - offset;

    p.bottom.push_back({0.0, bottom, 0.0, -1.0});
    for (int k = 1; k <= bottom_rings; ++k)
        p.bottom.push_back({rb * (static_cast<double>(k) / bottom_rings), bottom, 0.0, -1.0});

    // The liquid level is a ring of the body so that the liquid's top rim
    // coincides with a ring of the glass's inner wall.
    for (int k = 0; k <= lower_steps; ++k)
        p.wall.push_back({rb, lerp(bottom, liquid_level, static_cast<double>(k) / lower_steps), 1.0, 0.0});
    for (int k = 1; k <= upper_steps; ++k)
        p.wall.push_back({rb, lerp(liquid_level, body_top, static_cast<double>(k) / upper_steps), 1.0, 0.0});

    // Shoulder geometry of the outer profile; the offset shares its centres
    // and cone length.
    const CosSin beta = unit_circle(cone_turn_num, cone_turn_den);
    const double rho = shoulder_rho1 + shoulder_rho2;
    const double cone_length = (body_radius - neck_radius - rho * (1.0 - beta.c)) / beta.s;
    const double neck_bottom = body_top + rho * beta.s + cone_length * beta.c;
    const double c1r = body_radius - shoulder_rho1;   // convex arc centre (c1r, body_top)
    const double c2r = neck_radius + shoulder_rho2;   // concave arc centre (c2r, neck_bottom)
    const double r1 = shoulder_rho1 - offset;
    const double r2 = shoulder_rho2 + offset;

    // Arc angles are steps of a fine circle (beta * k / steps), so the arc
    // ends land exactly on beta.
    for (int k = 1; k <= arc1_steps; ++k) {
        const CosSin a = unit_circle(cone_turn_num * k, cone_turn_den * arc1_steps);
        p.wall.push_back({c1r + r1 * a.c, body_top + r1 * a.s, a.c, a.s});
    }
    const double e1r = c1r + r1 * beta.c;
    const double e1y = body_top + r1 * beta.s;
    // The cone's last point is the concave arc's first, emitted by the arc.
    for (int k = 1; k < cone_steps; ++k) {
        const double s = cone_length * (static_cast<double>(k) / cone_steps);
        p.wall.push_back({e1r - s * beta.s, e1y + s * beta.c, beta.c, beta.s});
    }
    // The arc's psi = 0 end is the neck's first ring, emitted by the neck with
    // the exact neck radius.
    for (int k = 0; k < arc2_steps; ++k) {
        const CosSin a = unit_circle(cone_turn_num * (arc2_steps - k), cone_turn_den * arc2_steps);
        p.wall.push_back({c2r - r2 * a.c, neck_bottom - r2 * a.s, a.c, a.s});
    }
    for (int k = 0; k <= neck_steps; ++k)
        p.wall.push_back({rn, lerp(neck_bottom, top, static_cast<double>(k) / neck_steps), 1.0, 0.0});

    for (int k = top_rings; k >= 1; --k)
        p.top.push_back({rn * (static_cast<double>(k) / top_rings), top, 0.0, 1.0});
    p.top.push_back({0.0, top, 0.0, 1.0});
    return p;
}

Scene make_bottle() {
    Scene scene = make_scene("bottle");
    const std::vector<CosSin> circle = circle_table(bottle_segments);
    const BottleProfile outer = bottle_profile(0.0);
    const BottleProfile inner = bottle_profile(wall);

    // The disc rims repeat the wall's corner rings as separate vertices: the
    // normal is discontinuous there, the positions are bitwise equal.
    Primitive glass;
    glass.material = 0;
    revolve(glass, outer.bottom, circle, false, false);
    revolve(glass, outer.wall, circle, false, false);
    revolve(glass, outer.top, circle, false, false);
    // The inner wall bounds the glass from inside: it faces the cavity.
    revolve(glass, inner.bottom, circle, false, true);
    revolve(glass, inner.wall, circle, false, true);
    revolve(glass, inner.top, circle, false, true);

    // The liquid's bottom and side are the glass's inner rings up to the
    // liquid level, revolved by the same code, so its triangles are the
    // glass's inner-wall triangles with the winding reversed (coincident
    // faces, normals towards the glass).
    Primitive liquid;
    liquid.material = 1;
    std::vector<Ring> side;
    for (const Ring& ring : inner.wall) {
        if (ring.y > liquid_level) break;
        side.push_back(ring);
    }
    const Ring& rim = side.back();
    std::vector<Ring> surface;
    for (int k = liquid_top_rings; k >= 1; --k)
        surface.push_back({rim.r * (static_cast<double>(k) / liquid_top_rings), rim.y, 0.0, 1.0});
    surface.push_back({0.0, rim.y, 0.0, 1.0});
    revolve(liquid, inner.bottom, circle, false, false);
    revolve(liquid, side, circle, false, false);
    revolve(liquid, surface, circle, false, false);

    scene.meshes[0].primitives.push_back(glass);
    scene.meshes[0].primitives.push_back(liquid);
    scene.materials.push_back(
        translucent_material("glass", {0.92, 0.96, 0.94}, 2.0, 0.03, 1.5));
    scene.materials.push_back(
        translucent_material("liquid", {0.75, 0.2, 0.15}, 0.25, 0.5, 1.33));
    return scene;
}

}  // namespace

std::vector<std::string> sample_names() { return {"cube-cavity", "torus", "bottle"}; }

Scene make_sample(const std::string& name) {
    Scene scene;
    if (name == "cube-cavity") scene = make_cube_cavity();
    else if (name == "torus") scene = make_torus();
    else if (name == "bottle") scene = make_bottle();
    else throw Error(Status::usage, "unknown sample '" + name + "' (known: cube-cavity, torus, bottle)");
    for (Mesh& mesh : scene.meshes)
        for (size_t p = 0; p < mesh.primitives.size(); ++p) mesh.primitives[p].source_index = int(p);
    return scene;
}

}  // namespace lucent
