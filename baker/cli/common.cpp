#include "common.hpp"

#include "lucent/baker/error.hpp"
#include "lucent/baker/grid.hpp"
#include "lucent/baker/load.hpp"
#include "lucent/baker/lut.hpp"
#include "lucent/lut.hpp"

#include <cstdio>
#include <cstring>
#include <mutex>
#include <sys/resource.h>
#include <unistd.h>

namespace lucent::cli {

CellsJob cells_job_from(const Args& args) {
    CellsJob job;
    if (args.has("resolution")) job.resolution = parse_uint("resolution", args.get("resolution"), 4, max_resolution);
    job.materials = args.all("material");
    job.self_intersections = !args.has("no-self-intersections");
    if (args.has("mesh")) job.mesh = int(parse_uint("mesh", args.get("mesh"), 0, 1u << 30));
    const std::string points = args.get("cell-points", "vertex");
    if (points == "vertex") job.cell_points = CellPoints::vertex;
    else if (points == "nearest") job.cell_points = CellPoints::nearest;
    else throw Error(Status::usage, "--cell-points must be vertex or nearest, not '" + points + "'");
    return job;
}

Endpoints endpoints_from(const Args& args) {
    const std::string endpoints = args.get("endpoints", "surface");
    if (endpoints == "surface") return Endpoints::surface;
    if (endpoints == "center" || endpoints == "centre") return Endpoints::centre;
    throw Error(Status::usage, "--endpoints must be surface or center, not '" + endpoints + "'");
}

std::vector<std::array<double, 3>> media_sigma(const Scene& scene, const CellsResult& result, bool merged) {
    std::vector<std::array<double, 3>> out;
    for (const Solid& s : result.solids) {
        std::array<double, 3> sigma{1.0, 1.0, 1.0};
        if (s.material >= 0) {
            const Material& m = scene.materials[size_t(s.material)];
            std::array<double, 3> own{};
            for (size_t c = 0; c < 3; ++c) own[c] = volume_sigma(float(m.attenuation_color[c]), float(m.attenuation_distance));
            if (own[0] > 0 || own[1] > 0 || own[2] > 0) sigma = own;
        }
        out.push_back(sigma);
    }
    if (merged) out.resize(1);
    return out;
}

std::vector<std::string> channel_names(const CellsResult& result, bool merged) {
    if (merged) return {"all media"};
    std::vector<std::string> names;
    for (const Solid& s : result.solids) names.push_back(s.name);
    return names;
}

bool is_baked_gltf(const std::string& path) {
    const std::string ext = file_extension(path);
    return ext == "glb" || ext == "gltf";
}

const BakedTable& chosen_table(const BakedAsset& asset, const Args& args) {
    const uint32_t k = args.has("table") ? parse_uint("table", args.get("table"), 0, 1u << 30) : 0;
    if (k >= asset.tables.size())
        throw Error(Status::usage, "--table " + std::to_string(k) + ": the file has " + std::to_string(asset.tables.size()) + " table(s)");
    return asset.tables[k];
}

BakedAsset read_tables(const std::string& path) {
    if (is_baked_gltf(path)) return read_baked_gltf(path);
    BakedAsset asset;
    asset.tables.emplace_back();
    asset.tables[0].tlut = read_file_bytes(path);
    return asset;
}

std::unique_ptr<tbb::global_control> thread_limit_from(const Args& args) {
    if (!args.has("threads")) return nullptr;
    const uint32_t k = parse_uint("threads", args.get("threads"), 1, 4096);
    return std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(k));
}

StageTimer::StageTimer(const Args& args)
    : verbose_(args.has("verbose") || ::isatty(2)), last_(std::chrono::steady_clock::now()) {}

double peak_rss_mib() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return double(u.ru_maxrss) / 1024.0;  // Linux reports KiB
}

void StageTimer::stage(const char* name) {
    const auto now = std::chrono::steady_clock::now();
    if (!current_.empty()) {
        const double seconds = std::chrono::duration<double>(now - last_).count();
        records_.push_back(Record{current_, seconds, peak_rss_mib()});
        if (verbose_) std::fprintf(stderr, "lucent: %s: %.2f s\n", current_.c_str(), seconds);
    }
    current_ = std::strcmp(name, "done") == 0 ? "" : name;
    last_ = now;
}

namespace {
std::mutex progress_mutex;
}

ProgressBar::ProgressBar(const char* label) : label_(label), enabled_(::isatty(2) != 0) {}

ProgressBar::~ProgressBar() {
    if (enabled_ && drawn_ >= 0) std::fprintf(stderr, "\n");
}

void ProgressBar::update(double fraction) {
    if (!enabled_) return;
    const int percent = int(fraction * 100.0 + 1e-9);
    std::lock_guard<std::mutex> lock(progress_mutex);
    if (percent <= drawn_) return;
    drawn_ = percent;
    const int width = 40, filled = percent * width / 100;
    std::fprintf(stderr, "\rlucent: %s [%.*s%*s] %3d%%", label_, filled, "########################################",
                 width - filled, "", percent);
    std::fflush(stderr);
}

Vec3 parse_vec3(const std::string& name, const std::string& value) {
    Vec3 v{};
    char tail = 0;
    if (std::sscanf(value.c_str(), "%lf,%lf,%lf%c", &v[0], &v[1], &v[2], &tail) != 3)
        throw Error(Status::usage, "--" + name + " takes X,Y,Z (three numbers), not '" + value + "'");
    if (!(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] > 0)) throw Error(Status::usage, "--" + name + " must not be the zero vector");
    return v;
}

}  // namespace lucent::cli
