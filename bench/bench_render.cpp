// bench_render: frame time of the lut, lut-fragment, tsm and lambert
// shaders on the three samples, as ratios against tsm (translucent shadow
// maps, the baseline the paper compares with) measured in the same run.
// Each frame is the light pass plus the shading pass at 1280x720, to
// glFinish, on the gl backend (Mesa's llvmpipe here, a GPU where there is
// one): the median of `frames` frames, repeated `runs` times.
//
// usage: bench_render SAMPLES_DIR WORK_DIR [runs] [frames]
#include "bench_util.hpp"

#include "lucent/baker/chords.hpp"
#include "lucent/baker/gltf_bake.hpp"
#include "lucent/baker/load.hpp"
#include "lucent/baker/lut.hpp"
#include "lucent/baker/pipeline.hpp"
#include "lucent/baker/render.hpp"

#include <cstdio>
#include <cstdlib>
#include <string>

using namespace lucent;

namespace {

// The sample baked at its paper resolution (exact, 8 bits) into work_dir.
std::string baked(const std::string& samples, const std::string& work, const std::string& name, uint32_t resolution) {
    const Scene scene = load_scene(samples + "/" + name + ".glb");
    CellsJob job;
    job.resolution = resolution;
    const CellsResult r = run_to_cells(scene, job);
    ChordsJob cj;
    std::vector<std::string> names;
    for (const Solid& s : r.solids) names.push_back(s.name);
    const LutContent lut = make_lut(r.cells, cj.endpoints, exact_chords(r.solid_ptrs, r.cells, cj), 8, names);
    const std::string out = work + "/bench-render-" + name + ".glb";
    write_baked_gltf(scene, {baked_table(scene, r, false, encode_lut(lut))}, out);
    return out;
}

}  // namespace

static int run_bench(int argc, char** argv) {
    if (argc < 3) {
        std::fprintf(stderr, "usage: bench_render SAMPLES_DIR WORK_DIR [runs] [frames]\n");
        return 1;
    }
    const std::string samples = argv[1], work = argv[2];
    const int runs = argc > 3 ? std::atoi(argv[3]) : 3, frames = argc > 4 ? std::atoi(argv[4]) : 15;
    RenderView view;
    view.width = 1280;
    view.height = 720;
    view.light_size = 1024;
    struct Sample { const char* name; uint32_t resolution; };
    const Sample list[] = {{"cube-cavity", 25}, {"torus", 60}, {"bottle", 56}};
    const std::pair<RenderMethod, const char*> methods[] = {
        {RenderMethod::tsm, "tsm"}, {RenderMethod::lut, "lut"}, {RenderMethod::lut_fragment, "lut-fragment"}, {RenderMethod::lambert, "lambert"}};
    std::printf("bench_render: ms per frame (light pass + shading, 1280x720, light pass 1024^2), median of %d frames, "
                "%d runs; ratio = method / tsm in the same run\n", frames, runs);
    for (const Sample& s : list) {
        const auto asset = load_render_asset(baked(samples, work, s.name, s.resolution));
        std::vector<std::vector<double>> ms(4), ratio(4);
        for (int r = 0; r < runs; ++r) {
            double tsm = 0.0;
            for (size_t m = 0; m < 4; ++m) {
                const double t = bench::median(gl_frame_seconds(*asset, view, methods[m].first, frames)) * 1e3;
                if (m == 0) tsm = t;
                ms[m].push_back(t);
                ratio[m].push_back(t / tsm);
            }
        }
        for (size_t m = 0; m < 4; ++m)
            std::printf("  %-12s %-13s %8.2f ms  (%5.1f fps)  x tsm %.3f\n", s.name, methods[m].second, bench::median(ms[m]),
                        1e3 / bench::median(ms[m]), bench::median(ratio[m]));
    }
    std::printf("  peak RSS %.0f MiB\n", bench::peak_rss_mib());
    return 0;
}

int main(int argc, char** argv) {
    return lucent::bench::bench_main(argc, argv, "bench_render", "SAMPLES_DIR WORK_DIR [RUNS=3] [FRAMES=15]",
                                     [&] { return run_bench(argc, argv); });
}
