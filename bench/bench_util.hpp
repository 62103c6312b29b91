// What the benchmarks share: the median of repeated timings, this
// process's peak RSS, and the entry point's handling of --help and errors.
#pragma once

#include <sys/resource.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <exception>
#include <vector>

namespace lucent::bench {

// The median (the mean of the middle two for an even count); 0 for none.
inline double median(std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    const size_t h = v.size() / 2;
    return v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]);
}

// Peak resident set size of this process so far, MiB.
inline double peak_rss_mib() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return double(u.ru_maxrss) / 1024.0;
}

// A benchmark's main(): -h or --help prints "usage: NAME USAGE" and returns
// 0 without running; otherwise run(), whose exceptions (a samples folder
// that is not there, say) become "NAME: message" on stderr and exit code 1
// instead of an abort.
template <class Run>
int bench_main(int argc, char** argv, const char* name, const char* usage, Run&& run) {
    for (int a = 1; a < argc; ++a)
        if (std::strcmp(argv[a], "-h") == 0 || std::strcmp(argv[a], "--help") == 0) {
            std::printf("usage: %s %s\n", name, usage);
            return 0;
        }
    try {
        return run();
    } catch (const std::exception& e) {
        std::fflush(stdout);
        std::fprintf(stderr, "%s: %s\n", name, e.what());
        return 1;
    }
}

}  // namespace lucent::bench
