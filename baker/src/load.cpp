// Format dispatch, file reading and the checks every loader shares.
#include "load_internal.hpp"

#include "lucent/baker/error.hpp"

#include <cctype>
#include <cmath>
#include <fstream>
#include <string>
#include <sys/stat.h>

namespace lucent {
namespace detail {

std::string lower_ascii(std::string s) {
    for (char& c : s)
        if (c >= 'A' && c <= 'Z') c = char(c - 'A' + 'a');
    return s;
}

std::vector<uint8_t> read_file(const std::string& path, uint64_t max_bytes) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) throw Error(Status::io, "cannot open '" + path + "'");
    if (S_ISDIR(st.st_mode)) throw Error(Status::io, "'" + path + "' is a directory");
    if (!S_ISREG(st.st_mode)) throw Error(Status::io, "'" + path + "' is not a regular file");
    if (uint64_t(st.st_size) > max_bytes)
        throw Error(Status::invalid_input, "'" + path + "' is " + std::to_string(st.st_size) +
                                               " bytes, more than the limit of " +
                                               std::to_string(max_bytes));
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(Status::io, "cannot open '" + path + "'");
    std::vector<uint8_t> bytes(size_t(st.st_size));
    if (!bytes.empty() && !in.read(reinterpret_cast<char*>(bytes.data()), std::streamsize(bytes.size())))
        throw Error(Status::io, "cannot read '" + path + "'");
    return bytes;
}

void validate_scene(const Scene& scene) {
    size_t triangles = 0;
    for (size_t m = 0; m < scene.meshes.size(); ++m) {
        const Mesh& mesh = scene.meshes[m];
        for (size_t p = 0; p < mesh.primitives.size(); ++p) {
            const Primitive& prim = mesh.primitives[p];
            const std::string where = "mesh " + std::to_string(m) + " primitive " + std::to_string(p);
            for (size_t v = 0; v < prim.positions.size(); ++v)
                for (double c : prim.positions[v])
                    if (!std::isfinite(c))
                        throw Error(Status::invalid_input, where + ": vertex " + std::to_string(v) +
                                                               " has a non-finite (NaN or Inf) position");
            if (prim.indices.size() % 3 != 0)
                throw Error(Status::invalid_input, where + ": index count is not a multiple of 3");
            for (size_t i = 0; i < prim.indices.size(); ++i)
                if (prim.indices[i] >= prim.positions.size())
                    throw Error(Status::invalid_input,
                                where + ": index " + std::to_string(i) + " is " +
                                    std::to_string(prim.indices[i]) + ", out of range for " +
                                    std::to_string(prim.positions.size()) + " vertices");
            if (!prim.normals.empty() && prim.normals.size() != prim.positions.size())
                throw Error(Status::invalid_input, where + ": normal count differs from vertex count");
            triangles += prim.triangle_count();
        }
    }
    if (triangles == 0) throw Error(Status::invalid_input, "the input holds no triangles (empty mesh)");
}

}  // namespace detail

std::string file_extension(const std::string& path) {
    const size_t slash = path.find_last_of('/');
    const size_t dot = path.find_last_of('.');
    if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
    std::string ext = path.substr(dot + 1);
    for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    return ext;
}

bool is_supported_format(const std::string& extension) {
    const std::string e = detail::lower_ascii(extension);
    return e == "gltf" || e == "glb" || e == "obj" || e == "ply" || e == "stl" || e == "off";
}

Scene load_scene_from_memory(const uint8_t* data, size_t size, const std::string& format,
                             const std::string& base_dir, const LoadOptions& options) {
    const std::string ext = detail::lower_ascii(format);
    Scene scene;
    if (ext == "gltf" || ext == "glb")
        scene = detail::load_gltf(data, size, ext == "glb", base_dir, options);
    else if (ext == "obj" || ext == "ply" || ext == "stl" || ext == "off")
        scene = detail::load_openmesh(data, size, ext);
    else
        throw Error(Status::unsupported,
                    "unsupported input format '" + format + "' (supported: gltf, glb, obj, ply, stl, off)");
    scene.format = ext;
    detail::validate_scene(scene);
    return scene;
}

Scene load_scene(const std::string& path, const LoadOptions& options) {
    // Whether the path exists is told before its extension is judged.
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) throw Error(Status::io, "cannot open '" + path + "'");
    if (S_ISDIR(st.st_mode)) throw Error(Status::io, "'" + path + "' is a directory");
    const size_t slash = path.find_last_of('/');
    const size_t dot = path.find_last_of('.');
    if (dot == std::string::npos || (slash != std::string::npos && dot < slash))
        throw Error(Status::unsupported, "cannot tell the format of '" + path +
                                             "' (no extension; supported: gltf, glb, obj, ply, stl, off)");
    const std::string ext = path.substr(dot + 1);
    if (!is_supported_format(ext))
        throw Error(Status::unsupported, "unsupported input format '." + ext + "' of '" + path +
                                             "' (supported: gltf, glb, obj, ply, stl, off)");
    const std::vector<uint8_t> bytes = detail::read_file(path, options.max_file_bytes);
    const std::string base_dir = slash == std::string::npos ? std::string(".") : path.substr(0, slash + 1);
    Scene scene;
    try {
        scene = load_scene_from_memory(bytes.data(), bytes.size(), ext, base_dir, options);
    } catch (const Error& e) {
        throw Error(e.status(), path + ": " + e.what());
    }
    scene.source_path = path;
    return scene;
}

}  // namespace lucent
