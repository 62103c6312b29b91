// The CGAL mesh corpus (libcgal-dev's data.tar.gz, about 150 meshes, many
// open or defective): every file loads or is refused with a documented
// status, never a crash or an unexpected exception; and the check's flags
// hold on the cases whose defects are known (most are named after them).
#include <catch2/catch.hpp>

#include "corpus.hpp"

#include "lucent/baker/check.hpp"
#include "lucent/baker/error.hpp"
#include "lucent/baker/load.hpp"
#include "lucent/baker/pipeline.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <dirent.h>
#include <map>
#include <string>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

namespace {

using lucent::test::corpus_dir;
using lucent::test::corpus_tarball;

std::vector<std::string> corpus_files() {
    std::vector<std::string> files;
    for (const char* sub : {"/data/meshes", "/data/points_3"}) {
        const std::string dir = corpus_dir() + sub;
        DIR* d = ::opendir(dir.c_str());
        if (!d) continue;
        while (dirent* e = ::readdir(d)) {
            const std::string name = e->d_name;
            const size_t dot = name.find_last_of('.');
            if (dot == std::string::npos) continue;
            if (lucent::is_supported_format(name.substr(dot + 1))) files.push_back(dir + "/" + name);
        }
        ::closedir(d);
    }
    std::sort(files.begin(), files.end());
    return files;
}

struct Outcome {
    bool loaded = false;
    lucent::Status status = lucent::Status::ok;
    std::string message;
    lucent::Scene scene;
    lucent::CheckReport report;
};

Outcome check_file(const std::string& path) {
    Outcome o;
    try {
        o.scene = lucent::load_scene(path);
        o.loaded = true;
        o.report = lucent::check_scene(o.scene);
    } catch (const lucent::Error& e) {
        o.status = e.status();
        o.message = e.what();
    }
    return o;
}

const lucent::MediumReport& only_medium(const Outcome& o) {
    REQUIRE(o.loaded);
    REQUIRE(o.report.media.size() == 1);
    return o.report.media[0];
}

}  // namespace

TEST_CASE("every CGAL corpus mesh loads or is refused cleanly", "[corpus]") {
    INFO("corpus: " << corpus_tarball << " (installed by scripts/install-deps.sh with libcgal-dev)");
    const std::vector<std::string> files = corpus_files();
    REQUIRE(files.size() >= 140);
    size_t loaded = 0, refused = 0, bakeable = 0;
    for (const std::string& f : files) {
        INFO(f);
        // Anything but lucent::Error escaping is a failure (Catch reports it).
        const Outcome o = check_file(f);
        if (o.loaded) {
            ++loaded;
            bakeable += o.report.bakeable();
        } else {
            ++refused;
            CHECK((o.status == lucent::Status::invalid_input || o.status == lucent::Status::unsupported));
            CHECK(!o.message.empty());
        }
    }
    // The meshes folder is mostly meshes; points_3 is point clouds.
    CHECK(loaded >= 130);
    CHECK(bakeable >= 40);
    CHECK(refused >= 11);
}

TEST_CASE("known defects of corpus meshes are reported", "[corpus]") {
    REQUIRE(!corpus_dir().empty());
    const std::string m = corpus_dir() + "/data/meshes/";

    SECTION("closed, clean meshes are bakeable") {
        for (const char* name : {"elephant.off", "cube.off", "cube_quad.off", "refined_elephant.off", "sphere.off"}) {
            INFO(name);
            const Outcome o = check_file(m + name);
            const lucent::MediumReport& r = only_medium(o);
            CHECK(r.check.closed());
            CHECK(r.check.edge_manifold());
            CHECK(r.check.oriented());
            CHECK_FALSE(r.check.self_intersecting());
            CHECK(r.check.components == 1);
            CHECK(r.check.signed_volume > 0.0);
            CHECK(o.report.bakeable());
        }
        // cube.off is the cube [-1, 1]^3.
        CHECK(only_medium(check_file(m + "cube.off")).check.signed_volume == Approx(8.0).epsilon(1e-12));
    }
    SECTION("open meshes") {
        for (const char* name : {"elephant-with-holes.off", "open_cube.off", "cube-ouvert.off", "hedra_open.off",
                                 "triangular_hole.off", "mesh_with_border.off", "corner_with_hole.off"}) {
            INFO(name);
            const Outcome o = check_file(m + name);
            CHECK_FALSE(only_medium(o).check.closed());
            CHECK(only_medium(o).check.boundary_edges > 0);
            CHECK_FALSE(o.report.bakeable());
        }
    }
    SECTION("inconsistently oriented meshes") {
        for (const char* name : {"cube-shuffled.off", "tet-shuffled.off", "blobby-shuffled.off", "oblong-shuffled.off"}) {
            INFO(name);
            const Outcome o = check_file(m + name);
            CHECK(only_medium(o).check.closed());
            CHECK_FALSE(only_medium(o).check.oriented());
            CHECK_FALSE(o.report.bakeable());
        }
    }
    SECTION("self-intersections, components, degenerate triangles") {
        const Outcome tet = check_file(m + "tetra_intersected_by_triangle.off");
        CHECK(only_medium(tet).check.self_intersecting());
        CHECK(only_medium(tet).check.components == 2);
        CHECK(only_medium(check_file(m + "blobby_3cc.off")).check.components == 3);
        CHECK(only_medium(check_file(m + "degtri_sliding.off")).check.degenerate_triangles > 0);
    }
    SECTION("point clouds hold no triangles") {
        for (const char* name : {"/data/points_3/kitten.off", "/data/points_3/ball.ply"}) {
            INFO(name);
            const Outcome o = check_file(corpus_dir() + name);
            CHECK_FALSE(o.loaded);
            CHECK(o.status == lucent::Status::invalid_input);
            CHECK(o.message.find("no triangles") != std::string::npos);
        }
    }
}

TEST_CASE("every bakeable corpus mesh gets cells and every other one a reason", "[corpus][cells]") {
    // The recorded outcome per mesh goes to corpus-outcomes.tsv in the test
    // work folder (docs/corpus-outcomes.md is made from it).
    const std::string out_path = std::string(LUCENT_TEST_WORK_DIR) + "/corpus-outcomes.tsv";
    FILE* out = std::fopen(out_path.c_str(), "w");
    REQUIRE(out != nullptr);
    std::fprintf(out, "mesh\toutcome\tcells\tvertices_mapped\tvertices\treason\n");
    size_t baked = 0;
    for (const std::string& f : corpus_files()) {
        INFO(f);
        const std::string name = f.substr(corpus_dir().size() + 1);
        lucent::Scene scene;
        try {
            scene = lucent::load_scene(f);
        } catch (const lucent::Error& e) {
            std::fprintf(out, "%s\trefused\t\t\t\t%s\n", name.c_str(), e.what());
            continue;
        }
        lucent::CellsJob job;
        job.resolution = 32;
        try {
            const lucent::CellsResult r = lucent::run_to_cells(scene, job);
            ++baked;
            CHECK(!r.cells.cells.empty());
            CHECK(r.cells.vertices_mapped > 0);
            CHECK(r.cells.vertices_mapped <= r.cells.vertices);
            std::fprintf(out, "%s\tbaked\t%zu\t%zu\t%zu\t\n", name.c_str(), r.cells.cells.size(), r.cells.vertices_mapped,
                         r.cells.vertices);
        } catch (const lucent::Error& e) {
            CHECK(e.status() == lucent::Status::invalid_input);
            std::string why = e.what();
            for (char& c : why) if (c == '\n' || c == '\t') c = ' ';
            std::fprintf(out, "%s\trefused\t\t\t\t%s\n", name.c_str(), why.c_str());
        }
    }
    std::fclose(out);
    CHECK(baked >= 40);
}
