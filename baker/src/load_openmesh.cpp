// OBJ, PLY, STL and OFF through OpenMesh's readers.
//
// OpenMesh normally reads into a halfedge mesh, which silently drops faces
// that would make it non-manifold. lucent must see the file as it is (the
// check reports non-manifold edges, and every original vertex later gets a
// cell), so the readers feed SoupImporter, which keeps vertices and faces
// verbatim. Before a reader runs, the counts a header declares are checked
// against the bytes present, so a lying header cannot make it allocate or
// loop without bound.
#include "load_internal.hpp"

#include "lucent/baker/error.hpp"

#include <OpenMesh/Core/IO/IOManager.hh>
#include <OpenMesh/Core/IO/importer/BaseImporter.hh>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string_view>
#include <sstream>

namespace lucent::detail {
namespace {

[[noreturn]] void invalid(const std::string& message) { throw Error(Status::invalid_input, message); }

using OpenMesh::Vec2f;
using OpenMesh::Vec3d;
using OpenMesh::Vec3f;
using OpenMesh::Vec3uc;
using OpenMesh::Vec4f;
using OpenMesh::Vec4uc;
using OpenMesh::IO::BaseImporter;
using OpenMesh::EdgeHandle;
using OpenMesh::FaceHandle;
using OpenMesh::HalfedgeHandle;
using OpenMesh::VertexHandle;

// Collects the raw vertex list and faces (fan-triangulated) of any reader.
class SoupImporter final : public BaseImporter {
public:
    std::vector<Vec3> positions;
    std::vector<uint32_t> indices;
    size_t short_faces = 0;      // faces with fewer than three vertices
    size_t bad_index_faces = 0;  // faces referencing a vertex that does not exist
    size_t polygons = 0;         // faces with more than three vertices

    VertexHandle add_vertex(const Vec3f& p) override { return push({p[0], p[1], p[2]}); }
    VertexHandle add_vertex(const Vec3d& p) override { return push({p[0], p[1], p[2]}); }
    VertexHandle add_vertex() override { return push({0, 0, 0}); }
    HalfedgeHandle add_edge(VertexHandle, VertexHandle) override { return HalfedgeHandle(); }
    FaceHandle add_face(const VHandles& v) override {
        if (v.size() < 3) { ++short_faces; return FaceHandle(); }
        for (const VertexHandle& h : v)
            if (!h.is_valid() || size_t(h.idx()) >= positions.size()) { ++bad_index_faces; return FaceHandle(); }
        if (v.size() > 3) ++polygons;
        for (size_t i = 2; i < v.size(); ++i)
            indices.insert(indices.end(), {uint32_t(v[0].idx()), uint32_t(v[i - 1].idx()), uint32_t(v[i].idx())});
        return FaceHandle(int(faces_++));
    }
    FaceHandle add_face(HalfedgeHandle) override { return FaceHandle(); }
    void add_face_texcoords(FaceHandle, VertexHandle, const std::vector<Vec2f>&) override {}
    void add_face_texcoords(FaceHandle, VertexHandle, const std::vector<Vec3f>&) override {}
    void set_face_texindex(FaceHandle, int) override {}
    void set_point(VertexHandle v, const Vec3f& p) override {
        if (v.is_valid() && size_t(v.idx()) < positions.size()) positions[size_t(v.idx())] = {p[0], p[1], p[2]};
    }
    void set_halfedge(VertexHandle, HalfedgeHandle) override {}
    void set_normal(VertexHandle, const Vec3f&) override {}
    void set_normal(VertexHandle, const Vec3d&) override {}
    void set_color(VertexHandle, const Vec3uc&) override {}
    void set_color(VertexHandle, const Vec4uc&) override {}
    void set_color(VertexHandle, const Vec3f&) override {}
    void set_color(VertexHandle, const Vec4f&) override {}
    void set_texcoord(VertexHandle, const Vec2f&) override {}
    void set_status(VertexHandle, const OpenMesh::Attributes::StatusInfo&) override {}
    void set_next(HalfedgeHandle, HalfedgeHandle) override {}
    void set_face(HalfedgeHandle, FaceHandle) override {}
    void request_face_texcoords2D() override {}
    void set_texcoord(HalfedgeHandle, const Vec2f&) override {}
    void set_texcoord(VertexHandle, const Vec3f&) override {}
    void set_texcoord(HalfedgeHandle, const Vec3f&) override {}
    void set_status(HalfedgeHandle, const OpenMesh::Attributes::StatusInfo&) override {}
    void set_color(EdgeHandle, const Vec3uc&) override {}
    void set_color(EdgeHandle, const Vec4uc&) override {}
    void set_color(EdgeHandle, const Vec3f&) override {}
    void set_color(EdgeHandle, const Vec4f&) override {}
    void set_status(EdgeHandle, const OpenMesh::Attributes::StatusInfo&) override {}
    void set_normal(FaceHandle, const Vec3f&) override {}
    void set_normal(FaceHandle, const Vec3d&) override {}
    void set_color(FaceHandle, const Vec3uc&) override {}
    void set_color(FaceHandle, const Vec4uc&) override {}
    void set_color(FaceHandle, const Vec3f&) override {}
    void set_color(FaceHandle, const Vec4f&) override {}
    void set_status(FaceHandle, const OpenMesh::Attributes::StatusInfo&) override {}
    void add_texture_information(int, std::string) override {}
    // Deliberately ignores the reader's reserve(): its counts come from the
    // file's header, which may lie.
    void reserve(unsigned int, unsigned int, unsigned int) override {}
    bool is_triangle_mesh() const override { return false; }
    size_t n_vertices() const override { return positions.size(); }
    size_t n_faces() const override { return faces_; }
    size_t n_edges() const override { return 0; }

private:
    VertexHandle push(const Vec3& p) {
        positions.push_back(p);
        return VertexHandle(int(positions.size() - 1));
    }
    size_t faces_ = 0;
};

// What a structural walk of a file found: the counts the reader must
// deliver. A walk proves that every count and list length in the file is
// backed by bytes that are present, so OpenMesh's readers (which trust them,
// and crash or spin on lies) only ever see well-formed structure.
struct Declared {
    uint64_t vertices = 0;
    uint64_t faces = 0;
    // OFF only: the file rewritten as plain "OFF", counts on their own line,
    // then "x y z" per vertex and "k i1 .. ik" per face. OpenMesh's reader
    // misparses every looser spelling (counts on the magic line, a missing
    // edge count, extra tokens, colours) and can then spin without end.
    std::string canonical;
};

// Splits text into lines without their line ends.
std::vector<std::string_view> split_lines(std::string_view text) {
    std::vector<std::string_view> lines;
    size_t start = 0;
    while (start < text.size()) {
        size_t end = text.find('\n', start);
        if (end == std::string_view::npos) end = text.size();
        std::string_view line = text.substr(start, end - start);
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        lines.push_back(line);
        start = end + 1;
    }
    return lines;
}

std::vector<std::string_view> split_tokens(std::string_view line) {
    std::vector<std::string_view> tokens;
    size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && std::isspace((unsigned char)line[i])) ++i;
        const size_t start = i;
        while (i < line.size() && !std::isspace((unsigned char)line[i])) ++i;
        if (i > start) tokens.push_back(line.substr(start, i - start));
    }
    return tokens;
}

bool parse_count(std::string_view tok, uint64_t& out) {
    if (tok.empty() || tok.size() > 19) return false;
    out = 0;
    for (char c : tok) {
        if (c < '0' || c > '9') return false;
        out = out * 10 + uint64_t(c - '0');
    }
    return true;
}

// Parses a coordinate token; false when it is not a number. OpenMesh drops
// or misreads what it cannot parse (an OBJ "v nan" line vanishes and shifts
// every later index), so coordinates are checked before it runs.
bool parse_coordinate(std::string_view tok, double& out) {
    if (tok.empty() || tok.size() > 64) return false;
    char buf[65];
    std::memcpy(buf, tok.data(), tok.size());
    buf[tok.size()] = '\0';
    char* end = nullptr;
    out = std::strtod(buf, &end);
    return end == buf + tok.size();
}

void check_coordinates(const std::vector<std::string_view>& t, size_t first, const std::string& where) {
    for (size_t c = first; c < first + 3; ++c) {
        double v = 0.0;
        if (c >= t.size() || !parse_coordinate(t[c], v))
            invalid(where + ": coordinate '" + std::string(c < t.size() ? t[c].substr(0, 24) : "") + "' is not a number");
        if (!std::isfinite(v)) invalid(where + ": a non-finite (NaN or Inf) position");
    }
}

// Calls f(tokens) for each non-empty line, without holding more than one.
template <typename F>
void for_each_line(std::string_view text, F&& f) {
    size_t start = 0;
    while (start < text.size()) {
        size_t end = text.find('\n', start);
        if (end == std::string_view::npos) end = text.size();
        const std::vector<std::string_view> t = split_tokens(text.substr(start, end - start));
        if (!t.empty() && !f(t)) return;
        start = end + 1;
    }
}

// ASCII OFF (comments already stripped): "[C][N][ST]OFF", then "nV nF nE",
// one vertex per line, one face per line ("k i1 .. ik [colour]").
Declared walk_off(std::string_view text) {
    Declared d;
    enum { magic, counts, vertices, faces, done } state = magic;
    uint64_t seen = 0;
    auto parse_counts = [&](const std::vector<std::string_view>& t, size_t at) {
        if (t.size() < at + 2 || !parse_count(t[at], d.vertices) || !parse_count(t[at + 1], d.faces))
            invalid("corrupt OFF header: vertex and face counts missing");
        // Every vertex and face needs a line of at least two bytes.
        if (d.vertices > text.size() / 2 || d.faces > text.size() / 2 - d.vertices)
            invalid("OFF header declares " + std::to_string(d.vertices) + " vertices and " + std::to_string(d.faces) +
                    " faces, more than a file of " + std::to_string(text.size()) + " bytes can hold");
        state = d.vertices ? vertices : d.faces ? faces : done;
        d.canonical = "OFF\n" + std::to_string(d.vertices) + " " + std::to_string(d.faces) + " 0\n";
    };
    for_each_line(text, [&](const std::vector<std::string_view>& t) {
        switch (state) {
        case magic: {
            const std::string m(t[0].substr(0, 16));
            if (m.size() < 3 || m.compare(m.size() - 3, 3, "OFF") != 0)
                invalid("not an OFF file (wrong magic '" + m + "'; expected OFF)");
            const std::string prefix = m.substr(0, m.size() - 3);
            if (prefix.find('n') != std::string::npos || prefix.find('4') != std::string::npos)
                throw Error(Status::unsupported, "OFF variant '" + m + "' (n-dimensional or 4D) is not supported");
            if (t.size() > 1 && t[1] == "BINARY")
                throw Error(Status::unsupported, "binary OFF is not supported; convert it to ASCII OFF, PLY or STL");
            if (t.size() > 1) parse_counts(t, 1); else state = counts;
            return true;
        }
        case counts: parse_counts(t, 0); return true;
        case vertices:
            check_coordinates(t, 0, "corrupt OFF: vertex " + std::to_string(seen));
            for (size_t c = 0; c < 3; ++c) {
                d.canonical.append(t[c]);
                d.canonical.push_back(c < 2 ? ' ' : '\n');
            }
            if (++seen == d.vertices) { seen = 0; state = d.faces ? faces : done; }
            return true;
        case faces: {
            uint64_t k = 0;
            if (!parse_count(t[0], k) || k + 1 > t.size())
                invalid("corrupt OFF: face " + std::to_string(seen) + " declares more vertices than its line holds");
            for (uint64_t i = 1; i <= k; ++i) {
                uint64_t index = 0;
                if (!parse_count(t[i], index) || index >= d.vertices)
                    invalid("corrupt OFF: face " + std::to_string(seen) + " references vertex '" +
                            std::string(t[i].substr(0, 24)) + "' of " + std::to_string(d.vertices) + " (out-of-range index)");
            }
            for (uint64_t i = 0; i <= k; ++i) {
                d.canonical.append(t[i]);
                d.canonical.push_back(i < k ? ' ' : '\n');
            }
            if (++seen == d.faces) state = done;
            return true;
        }
        case done: return false;
        }
        return false;
    });
    if (state == magic) invalid("the OFF file is empty");
    if (state != done)
        invalid("truncated OFF: the header declares " + std::to_string(d.vertices) + " vertices and " +
                std::to_string(d.faces) + " faces, the file ends early");
    return d;
}

// ASCII STL: OpenMesh's reader uses uninitialised memory for a vertex it
// cannot parse, so every "vertex" line is checked first.
void walk_stl_ascii(std::string_view text) {
    size_t line_no = 0;
    for_each_line(text, [&](const std::vector<std::string_view>& t) {
        ++line_no;
        if (t[0] == "vertex") check_coordinates(t, 1, "corrupt STL: line " + std::to_string(line_no));
        return true;
    });
}

// OBJ: OpenMesh's reader asserts (aborting the process) on face tokens that
// do not start with an index, and indexes its vertex, texcoord and normal
// tables with the file's numbers unchecked. Every "f" token is checked here:
// v[/vt][/vn] with each index in range (1-based, or negative from the end).
Declared walk_obj(std::string_view text) {
    Declared d;
    uint64_t vt = 0, vn = 0;
    size_t line_no = 0;
    auto check_index = [&](std::string_view s, uint64_t have, bool optional, const char* table) {
        if (s.empty()) {
            if (optional) return;
            invalid("corrupt OBJ: line " + std::to_string(line_no) + ": a face vertex has no index");
        }
        const bool neg = s[0] == '-';
        uint64_t k = 0;
        if (!parse_count(neg ? s.substr(1) : s, k) || k == 0 || k > have)
            invalid("corrupt OBJ: line " + std::to_string(line_no) + ": " + table + " index '" + std::string(s.substr(0, 24)) +
                    "' is out of range (" + std::to_string(have) + " defined so far)");
    };
    for (std::string_view line : split_lines(text)) {
        ++line_no;
        const std::vector<std::string_view> t = split_tokens(line);
        if (t.empty()) continue;
        if (t[0] == "v") {
            check_coordinates(t, 1, "corrupt OBJ: line " + std::to_string(line_no));
            ++d.vertices;
        } else if (t[0] == "vt") ++vt;
        else if (t[0] == "vn") ++vn;
        else if (t[0] == "f") {
            if (t.size() < 2) invalid("corrupt OBJ: line " + std::to_string(line_no) + ": a face with no vertices");
            for (size_t i = 1; i < t.size(); ++i) {
                const std::string_view tok = t[i];
                const size_t s1 = tok.find('/');
                check_index(tok.substr(0, s1), d.vertices, false, "vertex");
                if (s1 == std::string_view::npos) continue;
                const size_t s2 = tok.find('/', s1 + 1);
                check_index(tok.substr(s1 + 1, s2 == std::string_view::npos ? std::string_view::npos : s2 - s1 - 1), vt, true, "texcoord");
                if (s2 != std::string_view::npos) check_index(tok.substr(s2 + 1), vn, true, "normal");
            }
            ++d.faces;
        }
    }
    return d;
}

// PLY: the header, then a walk over the body that checks every element and
// list against the bytes present.
Declared walk_ply(const uint8_t* data, size_t size) {
    if (size < 4 || std::memcmp(data, "ply", 3) != 0 || (data[3] != '\n' && data[3] != '\r'))
        invalid("not a PLY file (wrong magic; expected 'ply')");
    const std::string_view text(reinterpret_cast<const char*>(data), std::min<size_t>(size, 1 << 16));
    size_t end = text.find("\nend_header");
    // The line must be exactly "end_header": OpenMesh reads on as header
    // past "end_headerX" and never stops.
    while (end != std::string_view::npos && end + 11 < text.size() && text[end + 11] != '\n' &&
           !(text[end + 11] == '\r' && end + 12 < text.size() && text[end + 12] == '\n'))
        end = text.find("\nend_header", end + 1);
    if (end == std::string_view::npos) invalid("truncated or corrupt PLY: no end_header line within the first 64 KiB");
    size_t body = text.find('\n', end + 1);
    if (body == std::string_view::npos) invalid("truncated PLY: nothing after end_header");
    ++body;
    auto type_size = [](std::string_view t) -> uint64_t {
        if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
        if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
        if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32") return 4;
        if (t == "double" || t == "float64") return 8;
        return 0;
    };
    struct Property { uint64_t size = 0; uint64_t count_size = 0; bool list = false; std::string name; };
    struct Element { std::string name; uint64_t count = 0; std::vector<Property> props; };
    std::vector<Element> elements;
    std::string format;
    const std::vector<std::string_view> lines = split_lines(text.substr(0, end + 11));
    for (size_t i = 1; i < lines.size(); ++i) {
        const std::vector<std::string_view> t = split_tokens(lines[i]);
        if (t.empty()) continue;
        const std::string_view kw = t[0];
        if (kw == "comment" || kw == "obj_info" || kw == "end_header") continue;
        if (kw == "format") {
            if (t.size() != 3 || t[2] != "1.0") invalid("corrupt PLY header: bad format line");
            format = std::string(t[1]);
        } else if (kw == "element") {
            Element e;
            if (t.size() != 3 || !parse_count(t[2], e.count)) invalid("corrupt PLY header: bad element line");
            e.name = std::string(t[1]);
            elements.push_back(e);
        } else if (kw == "property") {
            if (elements.empty()) invalid("corrupt PLY header: property before any element");
            Property p;
            if (t.size() == 5 && t[1] == "list") {
                p.list = true;
                p.count_size = type_size(t[2]);
                p.size = type_size(t[3]);
                if (t[2] == "float" || t[2] == "double" || t[2] == "float32" || t[2] == "float64") p.count_size = 0;
                p.name = std::string(t[4]);
            } else if (t.size() == 3) {
                p.size = type_size(t[1]);
                p.name = std::string(t[2]);
            }
            if (p.size == 0 || (p.list && p.count_size == 0)) invalid("corrupt PLY header: bad property line");
            elements.back().props.push_back(p);
        } else {
            invalid("corrupt PLY header: unknown keyword '" + std::string(kw.substr(0, 32)) + "'");
        }
    }
    if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian")
        invalid("corrupt PLY header: unknown format '" + format + "'");
    // OpenMesh spins on a face element with no vertex element before it,
    // and reads nothing from vertices without x, y and z.
    Declared d;
    bool have_vertex = false;
    for (const Element& e : elements) {
        if (e.name == "vertex") {
            int xyz = 0;
            for (const Property& pr : e.props)
                xyz += !pr.list && (pr.name == "x" || pr.name == "y" || pr.name == "z");
            if (xyz != 3) invalid("corrupt PLY header: the vertex element lacks scalar x, y and z properties");
            have_vertex = true;
            d.vertices = e.count;
        }
        if (e.name == "face") {
            if (!have_vertex) invalid("corrupt PLY header: a face element without a vertex element before it");
            d.faces = e.count;
        }
    }
    if (!have_vertex) invalid("corrupt PLY header: no vertex element");
    const uint8_t* p = data + body;
    const uint64_t avail = size - body;
    const std::string what = "truncated or corrupt PLY: ";
    if (format == "ascii") {
        // Tokens, in order; each scalar takes one, each list 1 + its count.
        const std::string_view rest(reinterpret_cast<const char*>(p), size_t(avail));
        size_t at = 0;
        auto next = [&](std::string_view& tok) {
            while (at < rest.size() && std::isspace((unsigned char)rest[at])) ++at;
            const size_t s0 = at;
            while (at < rest.size() && !std::isspace((unsigned char)rest[at])) ++at;
            tok = rest.substr(s0, at - s0);
            return !tok.empty();
        };
        for (const Element& e : elements) {
            // One byte per entry even for property-less elements: OpenMesh
            // loops over the count, so no count may outgrow the file.
            if (e.count > avail) invalid(what + "element '" + e.name + "' declares " + std::to_string(e.count) + " entries");
            if (e.props.empty()) continue;
            for (uint64_t n = 0; n < e.count; ++n)
                for (const Property& pr : e.props) {
                    std::string_view tok;
                    if (!next(tok)) invalid(what + "element '" + e.name + "' ends early");
                    if (e.name == "vertex" && !pr.list && (pr.name == "x" || pr.name == "y" || pr.name == "z")) {
                        double v = 0.0;
                        if (!parse_coordinate(tok, v)) invalid(what + "vertex coordinate '" + std::string(tok.substr(0, 24)) + "' is not a number");
                        if (!std::isfinite(v)) invalid("vertex " + std::to_string(n) + " has a non-finite (NaN or Inf) position");
                    }
                    if (!pr.list) continue;
                    uint64_t k = 0;
                    if (!parse_count(tok, k)) invalid(what + "bad list length in element '" + e.name + "'");
                    if (k > (rest.size() - at) / 2 + 1) invalid(what + "list length " + std::to_string(k) + " exceeds the file");
                    for (uint64_t x = 0; x < k; ++x) {
                        uint64_t item = 0;
                        if (!next(tok)) invalid(what + "element '" + e.name + "' ends early");
                        if (e.name == "face" && (pr.name == "vertex_indices" || pr.name == "vertex_index") &&
                            !parse_count(tok, item))
                            invalid(what + "face index '" + std::string(tok.substr(0, 24)) + "' is not a vertex number");
                    }
                }
        }
        return d;
    }
    const bool big = format == "binary_big_endian";
    uint64_t off = 0;
    for (const Element& e : elements) {
        uint64_t fixed = 0;
        bool has_list = false;
        for (const Property& pr : e.props) {
            fixed += pr.list ? pr.count_size : pr.size;
            has_list = has_list || pr.list;
        }
        if (e.count > avail || (fixed && e.count > (avail - off) / fixed))
            invalid(what + "element '" + e.name + "' declares " + std::to_string(e.count) + " entries, more than the file holds");
        if (!has_list) {
            off += e.count * fixed;
            continue;
        }
        for (uint64_t n = 0; n < e.count; ++n)
            for (const Property& pr : e.props) {
                if (!pr.list) {
                    if (pr.size > avail - off) invalid(what + "element '" + e.name + "' ends early");
                    off += pr.size;
                    continue;
                }
                if (pr.count_size > avail - off) invalid(what + "element '" + e.name + "' ends early");
                uint64_t k = 0;
                for (uint64_t b = 0; b < pr.count_size; ++b)
                    k |= uint64_t(p[off + (big ? pr.count_size - 1 - b : b)]) << (8 * b);
                off += pr.count_size;
                if (k > (avail - off) / pr.size) invalid(what + "list length " + std::to_string(k) + " exceeds the file");
                off += k * pr.size;
            }
    }
    return d;
}

// STL: binary files are 84 + 50 n bytes; ASCII ones begin with "solid" and
// contain "facet". Returns true for binary.
bool precheck_stl(const uint8_t* data, size_t size) {
    // "solid" can also begin a binary header; ASCII files then say "facet"
    // or "endsolid" somewhere (the solid's name may be long).
    const std::string_view all(reinterpret_cast<const char*>(data), size);
    const bool looks_ascii = size >= 5 && std::memcmp(data, "solid", 5) == 0 &&
        (all.find("facet") != std::string_view::npos || all.find("endsolid") != std::string_view::npos);
    if (size >= 84) {
        uint32_t n;
        std::memcpy(&n, data + 80, 4);
        const uint64_t expect = 84 + uint64_t(n) * 50;
        if (expect == size) return true;
        if (!looks_ascii) {
            if (expect > size)
                invalid("binary STL declares " + std::to_string(n) + " triangles (" + std::to_string(expect) +
                        " bytes) but the file has " + std::to_string(size) + " bytes (truncated?)");
            invalid("binary STL declares " + std::to_string(n) + " triangles but has " +
                    std::to_string(size - expect) + " unexpected trailing bytes");
        }
    }
    if (!looks_ascii) invalid("not an STL file (neither a binary header nor ASCII 'solid ... facet')");
    return false;
}

// OFF allows '#' comments anywhere (CGAL writes them before the header and
// between sections); OpenMesh's reader does not: it misparses the counts
// and can spin for seconds on what follows.
std::string strip_off_comments(const uint8_t* data, size_t size) {
    std::string out;
    out.reserve(size);
    bool in_comment = false;
    for (size_t i = 0; i < size; ++i) {
        const char c = char(data[i]);
        if (c == '#') in_comment = true;
        if (c == '\n') in_comment = false;
        // OpenMesh also wants "OFF" as the very first bytes.
        if (!in_comment && !(out.empty() && std::isspace((unsigned char)c))) out.push_back(c);
    }
    return out;
}

}  // namespace

Scene load_openmesh(const uint8_t* data, size_t size, const std::string& ext) {
    if (size == 0) invalid("the file is empty");
    OpenMesh::IO::Options opt;
    std::string off_text;
    Declared declared;
    bool have_declared = false;
    if (ext == "off") {
        off_text = strip_off_comments(data, size);
        declared = walk_off(off_text);
        have_declared = true;
        off_text = std::move(declared.canonical);
        data = reinterpret_cast<const uint8_t*>(off_text.data());
        size = off_text.size();
    }
    if (ext == "obj") {
        // Vertex counts only: OpenMesh may skip faces it cannot use.
        walk_obj(std::string_view(reinterpret_cast<const char*>(data), size));
    }
    if (ext == "ply") {
        declared = walk_ply(data, size);
        have_declared = true;
    }
    if (ext == "stl") {
        if (precheck_stl(data, size)) opt += OpenMesh::IO::Options::Binary;
        else walk_stl_ascii(std::string_view(reinterpret_cast<const char*>(data), size));
    }
    std::istringstream stream(std::string(reinterpret_cast<const char*>(data), size), std::ios::binary);
    SoupImporter soup;
    // OpenMesh's readers print diagnostics to its own log streams; they are
    // not errors lucent can attribute, so keep the output clean.
    omerr().disable();
    omlog().disable();
    bool ok = false;
    try {
        ok = OpenMesh::IO::IOManager().read(stream, ext, soup, opt);
    } catch (const std::bad_alloc&) {
        throw;
    } catch (const std::exception& e) {
        invalid(std::string("the ") + ext + " reader failed: " + e.what());
    }
    if (!ok && soup.positions.empty()) invalid("the " + ext + " reader could not parse the file");
    if (have_declared && soup.positions.size() != declared.vertices)
        invalid("the " + ext + " file declares " + std::to_string(declared.vertices) + " vertices but the reader got " +
                std::to_string(soup.positions.size()) + " (truncated or corrupt)");
    const size_t faces_seen = soup.n_faces() + soup.short_faces + soup.bad_index_faces;
    if (have_declared && faces_seen != declared.faces)
        invalid("the " + ext + " file declares " + std::to_string(declared.faces) + " faces but the reader got " +
                std::to_string(faces_seen) + " (truncated or corrupt)");
    Scene scene;
    Mesh mesh;
    Primitive prim;
    prim.positions = std::move(soup.positions);
    prim.indices = std::move(soup.indices);
    if (soup.bad_index_faces)
        invalid(std::to_string(soup.bad_index_faces) + " face(s) reference vertices that do not exist (out-of-range index)");
    if (soup.short_faces)
        scene.warnings.push_back(std::to_string(soup.short_faces) + " face(s) with fewer than 3 vertices skipped");
    if (soup.polygons)
        scene.warnings.push_back(std::to_string(soup.polygons) + " polygon(s) with more than 3 vertices fan-triangulated");
    if (!ok) scene.warnings.push_back("the " + ext + " reader reported an error; kept what it read");
    mesh.primitives.push_back(std::move(prim));
    scene.meshes.push_back(std::move(mesh));
    Instance inst;
    scene.instances.push_back(inst);
    return scene;
}

}  // namespace lucent::detail
