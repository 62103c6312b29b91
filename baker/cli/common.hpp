// What several commands share: the options that set up the cells stages,
// the thread limit, and stage timing on stderr.
#pragma once

#include "args.hpp"

#include "lucent/baker/cells.hpp"
#include "lucent/baker/gltf_bake.hpp"
#include "lucent/baker/pipeline.hpp"

#include <tbb/global_control.h>

#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace lucent::cli {

// --resolution, --material, --mesh, --no-self-intersections, --cell-points.
CellsJob cells_job_from(const Args& args);

// X,Y,Z for option --name: three numbers, not all zero; else Error(Status::usage).
Vec3 parse_vec3(const std::string& name, const std::string& value);

// --endpoints surface|center (default surface).
Endpoints endpoints_from(const Args& args);

// The tables of a .tlut (one, without primitives) or of a baked .glb/.gltf
// (each with the primitives that use it).
BakedAsset read_tables(const std::string& path);
// True for the extensions read_tables() reads as baked glTF.
bool is_baked_gltf(const std::string& path);
// The table --table K (default 0) names; Error(Status::usage) past the end.
const BakedTable& chosen_table(const BakedAsset& asset, const Args& args);

// Each baked medium's sigma per colour (KHR_materials_volume, per mesh
// unit), as the error metric's AccuracyJob::sigma wants it; a medium with
// no attenuation gets 1 per mesh unit. Merged (one channel for all media,
// --media merged), the first medium's alone.
std::vector<std::array<double, 3>> media_sigma(const Scene& scene, const CellsResult& result, bool merged = false);

// The names of a table's channels: each baked medium's, or "all media" for
// the one channel of merged media.
std::vector<std::string> channel_names(const CellsResult& result, bool merged);

// --threads K: limits TBB while the returned object lives (null: all cores).
std::unique_ptr<tbb::global_control> thread_limit_from(const Args& args);

// Stage times, kept for reports and printed on stderr when it is a
// terminal or with -v (quiet in pipes).
class StageTimer {
public:
    struct Record {
        std::string name;
        double seconds = 0.0;
        double peak_rss_mib = 0.0;  // this process's peak so far, at the stage's end
    };
    explicit StageTimer(const Args& args);
    bool verbose() const { return verbose_; }
    // Marks the start of stage `name` ("done" ends the last one).
    void stage(const char* name);
    const std::vector<Record>& records() const { return records_; }

private:
    bool verbose_ = false;
    std::chrono::steady_clock::time_point last_;
    std::string current_;
    std::vector<Record> records_;
};

// This process's peak resident set size so far, MiB.
double peak_rss_mib();

// A progress bar on stderr, drawn only when stderr is a terminal.
class ProgressBar {
public:
    explicit ProgressBar(const char* label);
    ~ProgressBar();
    void update(double fraction);  // thread-safe, rate-limited

private:
    const char* label_;
    bool enabled_;
    int drawn_ = -1;
};

}  // namespace lucent::cli
