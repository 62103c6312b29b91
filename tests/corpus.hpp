// The CGAL mesh corpus (libcgal-dev's data.tar.gz), extracted once into the
// tests' work folder for the cases that read it (test_corpus.cpp, and the
// corpus meshes test_chords.cpp runs).
#pragma once

#include <cstdio>
#include <cstdlib>
#include <string>
#include <sys/stat.h>
#include <unistd.h>

namespace lucent::test {

inline const char* const corpus_tarball = "/usr/share/doc/libcgal-dev/data.tar.gz";

// The folder holding data/meshes and data/points_3; empty when the tarball
// cannot be extracted.
inline std::string corpus_dir() {
    static const std::string dir = [] {
        const std::string d = std::string(LUCENT_TEST_WORK_DIR) + "/cgal-corpus";
        struct stat st {};
        if (::stat(d.c_str(), &st) != 0) {
            // CTest runs several corpus cases at once: each extracts into its
            // own folder and renames it into place, which is atomic, so no
            // case ever reads a half-extracted corpus. The loser of the race
            // removes its copy.
            const std::string tmp = d + ".tmp." + std::to_string(::getpid());
            const std::string cmd = "rm -rf '" + tmp + "' && mkdir -p '" + tmp + "' && tar xzf " + corpus_tarball +
                                    " -C '" + tmp + "' data/meshes data/points_3";
            if (std::system(cmd.c_str()) != 0) return std::string();
            if (std::rename(tmp.c_str(), d.c_str()) != 0) std::system(("rm -rf '" + tmp + "'").c_str());
            if (::stat(d.c_str(), &st) != 0) return std::string();
        }
        return d;
    }();
    return dir;
}

}  // namespace lucent::test
