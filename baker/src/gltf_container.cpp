#include "gltf_container.hpp"

#include "lucent/baker/error.hpp"

#include <cctype>
#include <cstring>

namespace lucent::detail {
namespace {

[[noreturn]] void invalid(const std::string& message) { throw Error(Status::invalid_input, message); }

constexpr uint32_t glb_magic = 0x46546C67u;  // "glTF"
constexpr uint32_t chunk_json = 0x4E4F534Au; // "JSON"
constexpr uint32_t chunk_bin = 0x004E4942u;  // "BIN\0"

uint32_t read_u32(const uint8_t* p) {
    uint32_t v;
    std::memcpy(&v, p, 4);
    return v;  // GLB is little-endian, as is every platform lucent targets
}

void put_u32(std::vector<uint8_t>& out, uint32_t v) {
    for (int b = 0; b < 4; ++b) out.push_back(uint8_t(v >> (8 * b)));
}

}  // namespace

GlbChunks split_glb(const uint8_t* data, size_t size) {
    if (size < 12) invalid("truncated GLB: " + std::to_string(size) + " bytes, the header alone needs 12");
    if (std::memcmp(data, "glTF", 4) != 0) invalid("not a GLB file (wrong magic; expected 'glTF')");
    if (read_u32(data + 4) != 2)
        throw Error(Status::unsupported, "GLB version " + std::to_string(read_u32(data + 4)) + " (only 2 is supported)");
    const uint64_t declared = read_u32(data + 8);
    if (declared > size) invalid("truncated GLB: header declares " + std::to_string(declared) + " bytes, file has " + std::to_string(size));
    if (declared < 20) invalid("corrupt GLB: declared length " + std::to_string(declared) + " leaves no room for a chunk");
    const uint64_t json_len = read_u32(data + 12);
    if (read_u32(data + 16) != chunk_json) invalid("corrupt GLB: first chunk is not JSON");
    if (json_len > declared - 20) invalid("truncated GLB: JSON chunk of " + std::to_string(json_len) + " bytes does not fit");
    GlbChunks out;
    out.json.assign(reinterpret_cast<const char*>(data + 20), size_t(json_len));
    // The BIN chunk, when present, follows the JSON chunk (padded to 4).
    const uint64_t bin_at = 20 + ((json_len + 3) & ~uint64_t(3));
    if (bin_at + 8 <= declared && read_u32(data + bin_at + 4) == chunk_bin) {
        const uint64_t bin_len = read_u32(data + bin_at);
        if (bin_len > declared - bin_at - 8)
            invalid("truncated GLB: BIN chunk of " + std::to_string(bin_len) + " bytes does not fit");
        out.bin = data + bin_at + 8;
        out.bin_size = size_t(bin_len);
    }
    return out;
}

std::vector<uint8_t> make_glb(std::string json, const std::vector<uint8_t>& bin) {
    while (json.size() % 4) json.push_back(' ');
    const uint64_t bin_padded = (uint64_t(bin.size()) + 3) & ~uint64_t(3);
    const uint64_t total = 12 + 8 + uint64_t(json.size()) + (bin.empty() ? 0 : 8 + bin_padded);
    if (total > 0xFFFFFFFFull)
        throw Error(Status::unsupported, "the GLB would be " + std::to_string(total) + " bytes; the container holds at most 4 GiB");
    std::vector<uint8_t> out;
    out.reserve(size_t(total));
    put_u32(out, glb_magic);
    put_u32(out, 2);
    put_u32(out, uint32_t(total));
    put_u32(out, uint32_t(json.size()));
    put_u32(out, chunk_json);
    out.insert(out.end(), json.begin(), json.end());
    if (!bin.empty()) {
        put_u32(out, uint32_t(bin_padded));
        put_u32(out, chunk_bin);
        out.insert(out.end(), bin.begin(), bin.end());
        out.resize(size_t(total), 0);
    }
    return out;
}

std::string folder_of(const std::string& path) {
    const size_t slash = path.find_last_of('/');
    return slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
}

std::string name_of(const std::string& path) {
    const size_t slash = path.find_last_of('/');
    return slash == std::string::npos ? path : path.substr(slash + 1);
}

std::string join_path(const std::string& dir, const std::string& name) {
    return dir + (dir.empty() || dir.back() == '/' ? "" : "/") + name;
}

std::string uri_file_path(const std::string& base_dir, const std::string& uri) {
    return join_path(base_dir, percent_decode(uri));
}

std::string percent_decode(const std::string& s) {
    std::string out;
    for (size_t i = 0; i < s.size(); ++i) {
        if (s[i] == '%' && i + 2 < s.size() && std::isxdigit((unsigned char)s[i + 1]) &&
            std::isxdigit((unsigned char)s[i + 2])) {
            out.push_back(char(std::stoi(s.substr(i + 1, 2), nullptr, 16)));
            i += 2;
        } else {
            out.push_back(s[i]);
        }
    }
    return out;
}

void check_uri(const std::string& uri, const std::string& what, bool have_base_dir) {
    if (uri.rfind("data:", 0) == 0) return;
    const std::string path = percent_decode(uri);
    size_t colon = path.find(':');
    size_t first_sep = path.find_first_of("/\\");
    const bool has_scheme = colon != std::string::npos && (first_sep == std::string::npos || colon < first_sep);
    if (path.empty()) invalid(what + " has an empty URI");
    if (has_scheme || path[0] == '/' || path[0] == '\\')
        invalid(what + " URI '" + uri + "' is absolute; only relative URIs inside the input's folder are read");
    if (path.find('\0') != std::string::npos) invalid(what + " URI contains a NUL byte");
    int depth = 0;
    size_t start = 0;
    while (start <= path.size()) {
        size_t end = path.find_first_of("/\\", start);
        if (end == std::string::npos) end = path.size();
        const std::string seg = path.substr(start, end - start);
        if (seg == "..") {
            if (--depth < 0)
                invalid(what + " URI '" + uri + "' climbs out of the input's folder; refused");
        } else if (!seg.empty() && seg != ".") {
            ++depth;
        }
        start = end + 1;
    }
    if (!have_base_dir) invalid(what + " URI '" + uri + "' is external, but the input has no folder to resolve it in");
}

std::vector<uint8_t> decode_data_uri(const std::string& uri, const std::string& what) {
    const size_t comma = uri.find(',');
    if (uri.rfind("data:", 0) != 0 || comma == std::string::npos ||
        uri.compare(comma >= 7 ? comma - 7 : 0, 7, ";base64") != 0)
        invalid(what + ": only base64 data: URIs are supported");
    auto value = [](char c) -> int {
        if (c >= 'A' && c <= 'Z') return c - 'A';
        if (c >= 'a' && c <= 'z') return c - 'a' + 26;
        if (c >= '0' && c <= '9') return c - '0' + 52;
        if (c == '+' || c == '-') return 62;
        if (c == '/' || c == '_') return 63;
        return -1;
    };
    std::vector<uint8_t> out;
    out.reserve((uri.size() - comma) / 4 * 3);
    uint32_t acc = 0;
    int bits = 0;
    size_t i = comma + 1;
    for (; i < uri.size() && uri[i] != '='; ++i) {
        const int v = value(uri[i]);
        if (v < 0) invalid(what + ": the data: URI is not valid base64");
        acc = (acc << 6) | uint32_t(v);
        bits += 6;
        if (bits >= 8) {
            bits -= 8;
            out.push_back(uint8_t(acc >> bits));
        }
    }
    for (; i < uri.size(); ++i)
        if (uri[i] != '=') invalid(what + ": the data: URI has bytes after its padding");
    return out;
}

std::string image_mime_type(const uint8_t* d, size_t n) {
    if (n >= 8 && std::memcmp(d, "\x89PNG\r\n\x1a\n", 8) == 0) return "image/png";
    if (n >= 3 && d[0] == 0xFF && d[1] == 0xD8 && d[2] == 0xFF) return "image/jpeg";
    if (n >= 12 && std::memcmp(d, "RIFF", 4) == 0 && std::memcmp(d + 8, "WEBP", 4) == 0) return "image/webp";
    if (n >= 12 && std::memcmp(d, "\xABKTX 20\xBB\r\n\x1a\n", 12) == 0) return "image/ktx2";
    return "";
}

}  // namespace lucent::detail
