// Grid and Cells cost, against a baseline measured in the same run (these
// machines are shared and noisy, so absolute times mean little):
//   voxelize  lucent::make_grid + lucent::voxelize (inside/outside of every
//             voxel centre for every baked medium, exact winding numbers
//             along grid lines);
//   cells     lucent::extract_cells over that voxelization;
//   baseline  CGAL's Side_of_triangle_mesh (Surface_mesh built from each
//             solid's points and triangles, AABB tree, ray parity) queried at
//             every voxel centre of the same grid for the same solids: the
//             per-point classification that voxelize() replaces. Its time
//             includes building the meshes and trees. Where the full grid
//             would take too long it is timed on every S-th z-slice and
//             extrapolated; the table says so (column "S").
// It also prints how often lucent's inside flag agrees with CGAL's answer
// (ON_BOUNDED_SIDE = inside), counting centres CGAL puts ON_BOUNDARY
// separately, with example centres for any disagreement.
//
// Each (input, N) runs in forked child processes, one for lucent's stages and
// one for the baseline, and each child's peak RSS is read with wait4, so the
// numbers are per configuration and do not accumulate (they include loading
// and checking the input). Times are medians of several runs (one run where a
// run is slow). lucent runs its stages on TBB (all cores); the goal is N = 256 under
// one second on 2 cores.
//
// Usage: bench_cells [samples-dir] [cgal-data-dir] [runs]
// The CGAL corpus meshes are read from <cgal-data-dir>/data/meshes/ and
// extracted there from libcgal-dev's data.tar.gz when missing.
#include "lucent/baker/cells.hpp"
#include "lucent/baker/check.hpp"
#include "lucent/baker/grid.hpp"
#include "lucent/baker/load.hpp"
#include "lucent/baker/solids.hpp"

#include "bench_util.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <functional>
#include <memory>
#include <set>
#include <string>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

namespace {

using K = CGAL::Epick;
using Point = K::Point_3;
using Mesh = CGAL::Surface_mesh<Point>;
using Side = CGAL::Side_of_triangle_mesh<Mesh, K>;

double now_s() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

using lucent::bench::median;

bool file_exists(const std::string& path) {
    struct stat st {};
    return ::stat(path.c_str(), &st) == 0;
}

// The baked solids of the input, chosen as run_to_cells() chooses them: the
// media check_scene() marks baked, of the only mesh that has any.
struct Input {
    lucent::Scene scene;
    std::vector<lucent::Solid> solids;
    std::vector<const lucent::Solid*> ptrs;
};

std::unique_ptr<Input> load_input(const std::string& path) {
    auto in = std::make_unique<Input>();
    in->scene = lucent::load_scene(path);
    const lucent::CheckReport report = lucent::check_scene(in->scene);
    if (!report.bakeable()) throw std::runtime_error("not bakeable: " + report.reasons.front());
    std::set<int> meshes;
    for (const lucent::MediumReport& m : report.media)
        if (m.baked) meshes.insert(m.mesh);
    if (meshes.size() != 1) throw std::runtime_error("expected one mesh with baked media");
    std::vector<lucent::Solid> all = lucent::build_solids(in->scene);
    for (size_t i = 0; i < all.size(); ++i)
        if (report.media[i].baked && all[i].mesh == *meshes.begin()) in->solids.push_back(std::move(all[i]));
    for (const lucent::Solid& s : in->solids) in->ptrs.push_back(&s);
    return in;
}

// Plain data sent from a child back to the parent through a pipe.
struct LucentResult {
    char error[256] = {};
    size_t solids = 0, triangles = 0, voxels = 0, cells = 0;
    uint32_t dims[3] = {};
    double voxelize_ms = 0, cells_ms = 0, total_ms = 0;
    int runs = 0;
};

struct BaselineResult {
    char error[256] = {};
    double setup_ms = 0;    // Surface_mesh + AABB tree, all solids
    double query_ms = 0;    // the sampled queries, all solids
    double total_ms = 0;    // setup + queries, extrapolated to the whole grid
    int slice_step = 1;     // every slice_step-th z-slice was queried
    int runs = 0;
    size_t queried = 0;     // centre x solid pairs queried
    size_t lucent_inside = 0;  // of those, inside by lucent
    size_t agree = 0, disagree = 0, boundary = 0;
    size_t lucent_in_cgal_out = 0, lucent_out_cgal_in = 0;
    char examples[2048] = {};
};

template <class R>
bool read_all(int fd, R& r) {
    char* p = reinterpret_cast<char*>(&r);
    size_t got = 0;
    while (got < sizeof(R)) {
        const ssize_t n = ::read(fd, p + got, sizeof(R) - got);
        if (n <= 0) return false;
        got += size_t(n);
    }
    return true;
}

// Runs f in a forked child; returns its result and the child's peak RSS.
template <class R>
R in_child(const std::function<void(R&)>& f, double& peak_rss_mib) {
    std::fflush(stdout);
    std::fflush(stderr);
    int fds[2];
    if (::pipe(fds) != 0) {
        std::perror("pipe");
        std::exit(1);
    }
    const pid_t pid = ::fork();
    if (pid < 0) {
        std::perror("fork");
        std::exit(1);
    }
    if (pid == 0) {
        ::close(fds[0]);
        R r;
        try {
            f(r);
        } catch (const std::exception& e) {
            std::snprintf(r.error, sizeof r.error, "%s", e.what());
        }
        const char* p = reinterpret_cast<const char*>(&r);
        size_t put = 0;
        while (put < sizeof(R)) {
            const ssize_t n = ::write(fds[1], p + put, sizeof(R) - put);
            if (n <= 0) _exit(2);
            put += size_t(n);
        }
        std::fflush(stdout);
        _exit(0);
    }
    ::close(fds[1]);
    R r;
    const bool ok = read_all(fds[0], r);
    ::close(fds[0]);
    int status = 0;
    rusage ru{};
    ::wait4(pid, &status, 0, &ru);
    peak_rss_mib = ru.ru_maxrss / 1024.0;
    if (!ok || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
        std::snprintf(r.error, sizeof r.error, "child failed (status %d)", status);
    return r;
}

// A run longer than this is not repeated.
constexpr double slow_run_s = 2.0;

void run_lucent(const std::string& path, uint32_t n, int runs, LucentResult& r) {
    const std::unique_ptr<Input> in = load_input(path);
    r.solids = in->solids.size();
    for (const lucent::Solid& s : in->solids) r.triangles += s.triangles.size();
    std::vector<double> vox_t, cells_t, total_t;
    for (int run = 0; run < runs; ++run) {
        const double a = now_s();
        const lucent::Grid grid = lucent::make_grid(in->ptrs, n);
        lucent::Voxelization vox = lucent::voxelize(in->ptrs, grid);
        const double b = now_s();
        lucent::Cells cells = lucent::extract_cells(in->ptrs, vox);
        const double c = now_s();
        vox_t.push_back((b - a) * 1e3);
        cells_t.push_back((c - b) * 1e3);
        total_t.push_back((c - a) * 1e3);
        r.voxels = grid.voxel_count();
        for (int i = 0; i < 3; ++i) r.dims[i] = grid.dims[size_t(i)];
        r.cells = cells.cells.size();
        r.runs = run + 1;
        if (c - a > slow_run_s) break;
    }
    r.voxelize_ms = median(vox_t);
    r.cells_ms = median(cells_t);
    r.total_ms = median(total_t);
}

const char* side_name(CGAL::Bounded_side s) {
    return s == CGAL::ON_BOUNDED_SIDE ? "inside" : s == CGAL::ON_BOUNDARY ? "boundary" : "outside";
}

void run_baseline(const std::string& path, uint32_t n, int runs, int slice_step, BaselineResult& r) {
    const std::unique_ptr<Input> in = load_input(path);
    const lucent::Grid grid = lucent::make_grid(in->ptrs, n);
    const lucent::Voxelization vox = lucent::voxelize(in->ptrs, grid);  // for agreement, untimed
    r.slice_step = slice_step;
    std::vector<uint32_t> slices;
    for (uint32_t k = uint32_t(slice_step) / 2; k < grid.dims[2]; k += uint32_t(slice_step)) slices.push_back(k);
    const double scale = double(grid.dims[2]) / double(slices.size());
    const size_t per_slice = size_t(grid.dims[0]) * grid.dims[1];

    std::vector<std::vector<CGAL::Bounded_side>> sides(in->solids.size());
    std::vector<double> setup_t, query_t, total_t;
    for (int run = 0; run < runs; ++run) {
        double setup = 0, query = 0;
        for (size_t s = 0; s < in->solids.size(); ++s) {
            const lucent::Solid& solid = *in->ptrs[s];
            const double a = now_s();
            std::vector<Point> points;
            points.reserve(solid.points.size());
            for (const lucent::Vec3& p : solid.points) points.emplace_back(p[0], p[1], p[2]);
            std::vector<std::array<size_t, 3>> polygons;
            polygons.reserve(solid.triangles.size());
            for (const auto& t : solid.triangles) polygons.push_back({t[0], t[1], t[2]});
            Mesh mesh;
            CGAL::Polygon_mesh_processing::polygon_soup_to_polygon_mesh(points, polygons, mesh);
            Side side(mesh);
            // The AABB tree is built lazily by the first query inside the box.
            const lucent::Vec3 mid = grid.centre(grid.dims[0] / 2, grid.dims[1] / 2, grid.dims[2] / 2);
            (void)side(Point(mid[0], mid[1], mid[2]));
            const double b = now_s();
            std::vector<CGAL::Bounded_side>& out = sides[s];
            out.assign(slices.size() * per_slice, CGAL::ON_UNBOUNDED_SIDE);
            size_t q = 0;
            for (uint32_t k : slices)
                for (uint32_t j = 0; j < grid.dims[1]; ++j)
                    for (uint32_t i = 0; i < grid.dims[0]; ++i) {
                        const lucent::Vec3 c = grid.centre(i, j, k);
                        out[q++] = side(Point(c[0], c[1], c[2]));
                    }
            const double c = now_s();
            setup += (b - a) * 1e3;
            query += (c - b) * 1e3;
        }
        setup_t.push_back(setup);
        query_t.push_back(query);
        total_t.push_back(setup + query * scale);
        r.runs = run + 1;
        if ((setup + query) * 1e-3 > slow_run_s) break;
    }
    r.setup_ms = median(setup_t);
    r.query_ms = median(query_t);
    r.total_ms = median(total_t);

    std::string examples;
    int shown = 0;
    for (size_t s = 0; s < in->solids.size(); ++s) {
        size_t q = 0;
        for (uint32_t k : slices)
            for (uint32_t j = 0; j < grid.dims[1]; ++j)
                for (uint32_t i = 0; i < grid.dims[0]; ++i, ++q) {
                    const CGAL::Bounded_side cg = sides[s][q];
                    const bool lucent_in = vox.inside[s][grid.index(i, j, k)] != 0;
                    ++r.queried;
                    r.lucent_inside += lucent_in;
                    if (cg == CGAL::ON_BOUNDARY) {
                        ++r.boundary;
                        continue;
                    }
                    if (lucent_in == (cg == CGAL::ON_BOUNDED_SIDE)) {
                        ++r.agree;
                        continue;
                    }
                    ++r.disagree;
                    ++(lucent_in ? r.lucent_in_cgal_out : r.lucent_out_cgal_in);
                    if (shown < 5) {
                        ++shown;
                        const lucent::Vec3 c = grid.centre(i, j, k);
                        char line[320];
                        std::snprintf(line, sizeof line, "    %s voxel (%u,%u,%u) centre (%.9g, %.9g, %.9g): lucent %s, CGAL %s\n",
                                      in->solids[s].name.c_str(), i, j, k, c[0], c[1], c[2],
                                      lucent_in ? "inside" : "outside", side_name(cg));
                        examples += line;
                    }
                }
    }
    std::snprintf(r.examples, sizeof r.examples, "%s", examples.c_str());
}

}  // namespace

static int run_bench(int argc, char** argv) {
    const std::string samples = argc > 1 ? argv[1] : "samples";
    const std::string data_dir = argc > 2 ? argv[2] : "build/cgal-data";
    const int runs = argc > 3 ? std::max(1, std::atoi(argv[3])) : 3;

    const std::string meshes = data_dir + "/data/meshes/";
    const char* corpus[] = {"refined_elephant.off", "armadillo.off"};
    if (!file_exists(meshes + corpus[0]) || !file_exists(meshes + corpus[1])) {
        const std::string cmd = "mkdir -p '" + data_dir + "' && tar xzf /usr/share/doc/libcgal-dev/data.tar.gz -C '" +
                                data_dir + "' data/meshes/" + corpus[0] + " data/meshes/" + corpus[1];
        std::printf("extracting the CGAL corpus meshes: %s\n", cmd.c_str());
        std::fflush(stdout);
        if (std::system(cmd.c_str()) != 0) {
            std::fprintf(stderr, "bench_cells: cannot extract the CGAL corpus into %s\n", data_dir.c_str());
            return 1;
        }
    }
    const std::vector<std::string> inputs = {samples + "/bottle.glb", meshes + corpus[0], meshes + corpus[1]};

    std::printf("lucent Grid + Cells vs CGAL Side_of_triangle_mesh at every voxel centre\n");
    std::printf("lucent runs on TBB, all cores (goal: N=256 total < 1000 ms on 2 cores); %u hardware threads here\n",
                std::thread::hardware_concurrency());
    std::printf("times: medians of up to %d runs (runs over %.0f s are not repeated); RSS: peak of each forked child\n",
                runs, slow_run_s);
    std::printf("S: the baseline queried every S-th z-slice and was extrapolated to the whole grid (S=1: all of it);\n"
                "   agreement counts the queried centres only, per solid, ON_BOUNDARY excluded\n\n");
    std::printf("%-22s %4s %15s %10s %9s %8s %9s %9s %10s %2s %8s %9s %9s %6s %8s %8s\n", "input", "N", "grid",
                "voxels", "cells M", "vox ms", "cells ms", "total ms", "CGAL ms", "S", "CGAL/vox", "CGAL/tot",
                "agree %", "bndry", "RSS MiB", "CGAL MiB");

    std::vector<std::string> notes;
    for (const std::string& path : inputs) {
        const std::string name = path.substr(path.find_last_of('/') + 1);
        for (uint32_t n : {64u, 128u, 256u}) {
            double rss = 0, base_rss = 0;
            const LucentResult lr =
                in_child<LucentResult>([&](LucentResult& r) { run_lucent(path, n, runs, r); }, rss);
            if (lr.error[0]) {
                std::printf("%-22s %4u  lucent failed: %s\n", name.c_str(), n, lr.error);
                continue;
            }
            const int step = n >= 256 ? 8 : 1;
            const BaselineResult br = in_child<BaselineResult>(
                [&](BaselineResult& r) { run_baseline(path, n, runs, step, r); }, base_rss);
            if (br.error[0]) {
                std::printf("%-22s %4u  baseline failed: %s\n", name.c_str(), n, br.error);
                continue;
            }
            char dims[32];
            std::snprintf(dims, sizeof dims, "%ux%ux%u", lr.dims[0], lr.dims[1], lr.dims[2]);
            const size_t judged = br.agree + br.disagree;
            const double agree = judged ? 100.0 * double(br.agree) / double(judged) : 100.0;
            std::printf("%-22s %4u %15s %10zu %9zu %8.1f %9.1f %9.1f %10.1f %2d %7.1fx %8.1fx %9.5f %6zu %8.1f %8.1f\n",
                        name.c_str(), n, dims, lr.voxels, lr.cells, lr.voxelize_ms, lr.cells_ms, lr.total_ms,
                        br.total_ms, br.slice_step, br.total_ms / lr.voxelize_ms, br.total_ms / lr.total_ms, agree,
                        br.boundary, rss, base_rss);
            std::fflush(stdout);
            char note[512];
            std::snprintf(note, sizeof note,
                          "%s N=%u: %zu solid(s), %zu triangles; lucent %d run(s); baseline %d run(s), setup %.1f ms + "
                          "queries %.1f ms over %zu centre-solid pairs%s, %zu inside by lucent; disagreements %zu (lucent in/CGAL out %zu, "
                          "lucent out/CGAL in %zu), ON_BOUNDARY %zu",
                          name.c_str(), n, lr.solids, lr.triangles, lr.runs, br.runs, br.setup_ms, br.query_ms,
                          br.queried, br.slice_step > 1 ? " (sampled slices, extrapolated)" : "", br.lucent_inside, br.disagree,
                          br.lucent_in_cgal_out, br.lucent_out_cgal_in, br.boundary);
            notes.push_back(note);
            if (br.examples[0]) notes.push_back(br.examples);
        }
    }
    std::printf("\n");
    for (const std::string& note : notes) std::printf("%s%s", note.c_str(), note.back() == '\n' ? "" : "\n");
    return 0;
}

int main(int argc, char** argv) {
    return lucent::bench::bench_main(argc, argv, "bench_cells", "[SAMPLES_DIR=samples] [CGAL_DATA_DIR=build/cgal-data] [RUNS=3]",
                                     [&] { return run_bench(argc, argv); });
}
