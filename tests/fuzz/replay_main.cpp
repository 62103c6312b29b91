// A main for fuzz targets built without libFuzzer: runs the target over every
// file named on the command line (directories are walked one level), so CTest
// replays the corpus with any compiler.
#include <cstdint>
#include <cstdio>
#include <dirent.h>
#include <fstream>
#include <iterator>
#include <string>
#include <sys/stat.h>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

static int replay(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        std::fprintf(stderr, "replay: cannot read %s\n", path.c_str());
        return 1;
    }
    const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), {});
    LLVMFuzzerTestOneInput(bytes.data(), bytes.size());
    return 0;
}

int main(int argc, char** argv) {
    int failures = 0, runs = 0;
    for (int i = 1; i < argc; ++i) {
        struct stat st {};
        if (::stat(argv[i], &st) == 0 && S_ISDIR(st.st_mode)) {
            DIR* d = ::opendir(argv[i]);
            while (dirent* e = d ? ::readdir(d) : nullptr) {
                if (e->d_name[0] == '.') continue;
                const std::string path = std::string(argv[i]) + "/" + e->d_name;
                struct stat sub {};
                if (::stat(path.c_str(), &sub) != 0 || !S_ISREG(sub.st_mode)) continue;
                failures += replay(path);
                ++runs;
            }
            if (d) ::closedir(d);
        } else {
            failures += replay(argv[i]);
            ++runs;
        }
    }
    std::printf("replayed %d input(s)\n", runs);
    return failures ? 1 : 0;
}
