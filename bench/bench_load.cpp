// Loading and checking cost, as ratios against baselines measured in the same
// run (these machines are shared and noisy, so absolute times mean little):
//   load   lucent::load_scene (tinygltf + bounds-checked accessors) against
//          tinygltf's own LoadBinaryFromFile of the same file;
//   check  lucent::check_scene (weld, topology, volume, exact self-
//          intersection test) against the load.
// Prints the median of several runs and the process's peak RSS.
#include "lucent/baker/check.hpp"
#include "lucent/baker/load.hpp"

#include <tiny_gltf.h>

#include "bench_util.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

namespace {

double median_seconds(int runs, const std::function<void()>& f) {
    std::vector<double> t;
    for (int i = 0; i < runs; ++i) {
        const auto a = std::chrono::steady_clock::now();
        f();
        t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count());
    }
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
}

bool no_images(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int, void*) {
    return true;
}

}  // namespace

static int run_bench(int argc, char** argv) {
    const std::string dir = argc > 1 ? argv[1] : "samples";
    const int runs = argc > 2 ? std::max(1, std::atoi(argv[2])) : 9;
    std::printf("%-12s %10s %10s %10s %8s %8s\n", "sample", "tinygltf", "load", "check", "load/tg", "check/ld");
    for (const char* name : {"cube-cavity", "torus", "bottle"}) {
        const std::string path = dir + "/" + name + ".glb";
        const double base = median_seconds(runs, [&] {
            tinygltf::TinyGLTF loader;
            loader.SetImageLoader(no_images, nullptr);
            tinygltf::Model model;
            std::string err, warn;
            if (!loader.LoadBinaryFromFile(&model, &err, &warn, path)) std::fprintf(stderr, "tinygltf: %s\n", err.c_str());
        });
        const double load = median_seconds(runs, [&] { lucent::load_scene(path); });
        const lucent::Scene scene = lucent::load_scene(path);
        const double check = median_seconds(runs, [&] { lucent::check_scene(scene); });
        std::printf("%-12s %9.2fms %9.2fms %9.2fms %7.2fx %7.2fx\n", name, base * 1e3, load * 1e3, check * 1e3,
                    load / base, check / load);
    }
    std::printf("peak RSS: %.1f MiB (medians of %d runs)\n", lucent::bench::peak_rss_mib(), runs);
    return 0;
}

int main(int argc, char** argv) {
    return lucent::bench::bench_main(argc, argv, "bench_load", "[SAMPLES_DIR=samples] [RUNS=9]",
                                     [&] { return run_bench(argc, argv); });
}
