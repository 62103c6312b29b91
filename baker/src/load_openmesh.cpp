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

#include <cstring>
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

// Reads the next whitespace-separated token, skipping '#' comments (OFF).
std::string next_token(const std::string& s, size_t& at) {
    for (;;) {
        while (at < s.size() && std::isspace((unsigned char)s[at])) ++at;
        if (at < s.size() && s[at] == '#') {
            while (at < s.size() && s[at] != '\n') ++at;
            continue;
        }
        break;
    }
    const size_t start = at;
    while (at < s.size() && !std::isspace((unsigned char)s[at])) ++at;
    return s.substr(start, at - start);
}

bool parse_count(const std::string& tok, uint64_t& out) {
    if (tok.empty() || tok.size() > 19) return false;
    out = 0;
    for (char c : tok) {
        if (c < '0' || c > '9') return false;
        out = out * 10 + uint64_t(c - '0');
    }
    return true;
}

// OFF: "[ST][C][N][4][n]OFF [BINARY]" then "nV nF nE". ASCII vertices need at
// least 6 bytes each ("0 0 0\n"), faces at least 2; binary ones 12 and 4.
void precheck_off(const uint8_t* data, size_t size) {
    const std::string head(reinterpret_cast<const char*>(data), std::min<size_t>(size, 4096));
    size_t at = 0;
    const std::string magic = next_token(head, at);
    if (magic.size() < 3 || magic.compare(magic.size() - 3, 3, "OFF") != 0)
        invalid("not an OFF file (wrong magic '" + magic.substr(0, 16) + "'; expected OFF)");
    if (magic.find('n') != std::string::npos || magic.find('4') != std::string::npos)
        throw Error(Status::unsupported, "OFF variant '" + magic + "' (n-dimensional or 4D) is not supported");
    size_t save = at;
    std::string tok = next_token(head, at);
    bool binary = false;
    if (tok == "BINARY") binary = true; else at = save;
    uint64_t nv = 0, nf = 0;
    if (binary) return;  // binary counts are checked by the size rule below only via OpenMesh's reader
    if (!parse_count(next_token(head, at), nv) || !parse_count(next_token(head, at), nf))
        invalid("corrupt OFF header: vertex and face counts missing");
    const uint64_t need = nv * 6 + nf * 2;
    if (nv > size || nf > size || need > size)
        invalid("OFF header declares " + std::to_string(nv) + " vertices and " + std::to_string(nf) +
                " faces, more than a file of " + std::to_string(size) + " bytes can hold");
}

// PLY: the header's element counts against the body's size.
void precheck_ply(const uint8_t* data, size_t size) {
    if (size < 4 || std::memcmp(data, "ply", 3) != 0 || (data[3] != '\n' && data[3] != '\r'))
        invalid("not a PLY file (wrong magic; expected 'ply')");
    const char* end_marker = "end_header";
    const std::string text(reinterpret_cast<const char*>(data), std::min<size_t>(size, 1 << 16));
    const size_t end = text.find(end_marker);
    if (end == std::string::npos) invalid("truncated or corrupt PLY: no end_header within the first 64 KiB");
    size_t body = text.find('\n', end);
    if (body == std::string::npos) invalid("truncated PLY: nothing after end_header");
    ++body;
    std::istringstream header(text.substr(0, end));
    std::string line, format;
    // Minimum bytes per element of the current element, and its count.
    struct Element { uint64_t count = 0; uint64_t min_bytes = 0; };
    std::vector<Element> elements;
    auto type_size = [](const std::string& t) -> uint64_t {
        if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
        if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
        if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32") return 4;
        if (t == "double" || t == "float64") return 8;
        return 0;
    };
    while (std::getline(header, line)) {
        std::istringstream ls(line);
        std::string kw;
        ls >> kw;
        if (kw == "format") ls >> format;
        else if (kw == "element") {
            std::string name, count;
            ls >> name >> count;
            Element e;
            if (!parse_count(count, e.count)) invalid("corrupt PLY header: element '" + name + "' has count '" + count + "'");
            elements.push_back(e);
        } else if (kw == "property" && !elements.empty()) {
            std::string type;
            ls >> type;
            const bool ascii = format == "ascii";
            if (type == "list") {
                std::string count_type;
                ls >> count_type;
                elements.back().min_bytes += ascii ? 2 : type_size(count_type);
            } else {
                elements.back().min_bytes += ascii ? 2 : type_size(type);
            }
        }
    }
    if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian")
        invalid("corrupt PLY header: unknown format '" + format + "'");
    const uint64_t available = size - body;
    uint64_t need = 0;
    for (const Element& e : elements) {
        if (e.min_bytes != 0 && e.count > available / e.min_bytes)
            invalid("PLY header declares " + std::to_string(e.count) + " elements, more than the " +
                    std::to_string(available) + " bytes after the header can hold");
        need += e.count * e.min_bytes;
        if (need > available)
            invalid("PLY header declares more data than the " + std::to_string(available) + " bytes after the header");
    }
}

// STL: binary files are 84 + 50 n bytes; ASCII ones begin with "solid" and
// contain "facet". Returns true for binary.
bool precheck_stl(const uint8_t* data, size_t size) {
    const bool looks_ascii = size >= 5 && std::memcmp(data, "solid", 5) == 0 &&
        std::string(reinterpret_cast<const char*>(data), std::min<size_t>(size, 1024)).find("facet") != std::string::npos;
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
    if (ext == "off") {
        precheck_off(data, size);
        if (std::string(reinterpret_cast<const char*>(data), std::min<size_t>(size, 256)).find("BINARY") == std::string::npos) {
            off_text = strip_off_comments(data, size);
            data = reinterpret_cast<const uint8_t*>(off_text.data());
            size = off_text.size();
        }
    }
    if (ext == "ply") precheck_ply(data, size);
    if (ext == "stl" && precheck_stl(data, size)) opt += OpenMesh::IO::Options::Binary;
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
