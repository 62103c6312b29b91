// The CLI's conventions: --help everywhere, the exit-code table, errors on
// stderr as "lucent: error: ...", and --json that parses.
#include <catch2/catch.hpp>

#include "lucent/baker/lut.hpp"
#include "lucent/baker/render.hpp"
#include "lucent/baker/samples.hpp"
#include "lucent/baker/write.hpp"

#include <nlohmann/json.hpp>
#include <openvdb/openvdb.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

namespace {

struct Run {
    int exit_code = -1;
    std::string out;  // stdout
    std::string err;  // stderr
};

Run run_cli(const std::string& args) {
    // One file per process and call: CTest runs the test cases in parallel.
    static int calls = 0;
    const std::string err_file = std::string(LUCENT_TEST_WORK_DIR) + "/cli-stderr-" + std::to_string(::getpid()) + "-" +
                                 std::to_string(++calls) + ".txt";
    const std::string cmd = std::string("'") + LUCENT_CLI + "' " + args + " 2>'" + err_file + "'";
    Run r;
    FILE* p = ::popen(cmd.c_str(), "r");
    REQUIRE(p != nullptr);
    std::array<char, 4096> buf;
    size_t n;
    while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
    const int status = ::pclose(p);
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    if (FILE* f = std::fopen(err_file.c_str(), "rb")) {
        while ((n = std::fread(buf.data(), 1, buf.size(), f)) > 0) r.err.append(buf.data(), n);
        std::fclose(f);
    }
    std::remove(err_file.c_str());
    return r;
}

const std::string samples = std::string(LUCENT_SOURCE_DIR) + "/samples/";

// A whole file; empty when it cannot be read.
std::string slurp(const std::string& path) {
    std::string s;
    if (std::FILE* f = std::fopen(path.c_str(), "rb")) {
        std::array<char, 65536> buf;
        size_t n;
        while ((n = std::fread(buf.data(), 1, buf.size(), f)) > 0) s.append(buf.data(), n);
        std::fclose(f);
    }
    return s;
}

}  // namespace

TEST_CASE("every command has --help and exits 0 with it", "[cli]") {
    for (const char* cmd : {"--help", "check --help", "sample --help", "help check", "check -h", "bake --help",
                            "validate --help", "inspect --help"}) {
        INFO(cmd);
        const Run r = run_cli(cmd);
        CHECK(r.exit_code == 0);
        CHECK(r.out.find("usage: lucent") != std::string::npos);
    }
    CHECK(run_cli("--version").out.rfind("lucent ", 0) == 0);
}

TEST_CASE("usage errors exit 1 and point at the command's help", "[cli]") {
    const Run none = run_cli("");
    CHECK(none.exit_code == 1);
    const Run unknown = run_cli("frobnicate");
    CHECK(unknown.exit_code == 1);
    CHECK(unknown.err.find("lucent: error: unknown command 'frobnicate'") != std::string::npos);
    const Run bad_opt = run_cli("check " + samples + "torus.glb --frob");
    CHECK(bad_opt.exit_code == 1);
    CHECK(bad_opt.err.find("lucent: error: unknown option '--frob'") != std::string::npos);
    CHECK(bad_opt.err.find("See 'lucent check --help'.") != std::string::npos);
    CHECK(run_cli("check").exit_code == 1);
    CHECK(run_cli("check a b").exit_code == 1);
    CHECK(run_cli("sample torus").exit_code == 1);  // no -o
    CHECK(run_cli("sample teapot -o /dev/null").exit_code == 1);
    CHECK(run_cli("check " + samples + "bottle.glb --material nope").exit_code == 1);
}

TEST_CASE("check reports the bottle's two media as bakeable", "[cli]") {
    const Run text = run_cli("check " + samples + "bottle.glb");
    CHECK(text.exit_code == 0);
    CHECK(text.out.find("bakeable: yes") != std::string::npos);

    const Run r = run_cli("check " + samples + "bottle.glb --json");
    REQUIRE(r.exit_code == 0);
    const nlohmann::json j = nlohmann::json::parse(r.out);
    CHECK(j["bakeable"] == true);
    CHECK(j["format"] == "glb");
    CHECK(j["vertices"].get<size_t>() > 13000);
    REQUIRE(j["materials"].size() == 2);
    CHECK(j["materials"][0]["translucent"] == true);
    CHECK(j["materials"][0]["extensions"][0] == "KHR_materials_volume");
    REQUIRE(j["media"].size() == 2);
    for (const auto& m : j["media"]) {
        CHECK(m["baked"] == true);
        CHECK(m["closed"] == true);
        CHECK(m["edge_manifold"] == true);
        CHECK(m["oriented"] == true);
        CHECK(m["self_intersecting"] == false);
        CHECK(m["degenerate_triangles"] == 0);
        CHECK(m["volume"].get<double>() > 0.0);
    }
    CHECK(j["media"][0]["components"] == 2);  // outer and inner wall of the glass
    CHECK(j["media"][1]["components"] == 1);
    REQUIRE(j["meshes"][0]["instances"].size() == 1);
    CHECK(j["meshes"][0]["instances"][0]["uniform_scale"] == 1.0);
}

TEST_CASE("a sample written twice is byte-identical and equals the committed one", "[cli][samples]") {
    for (const char* name : {"cube-cavity", "torus", "bottle"}) {
        INFO(name);
        const std::string a = std::string(LUCENT_TEST_WORK_DIR) + "/" + name + "-a.glb";
        const std::string b = std::string(LUCENT_TEST_WORK_DIR) + "/" + name + "-b.glb";
        REQUIRE(run_cli(std::string("sample ") + name + " -o " + a).exit_code == 0);
        REQUIRE(run_cli(std::string("sample ") + name + " -o " + b).exit_code == 0);
        const std::string bytes = slurp(a);
        CHECK(!bytes.empty());
        CHECK(bytes == slurp(b));
        CHECK(bytes == slurp(samples + name + ".glb"));  // regenerate with scripts/update-samples.sh
    }
}

TEST_CASE("check --json answers in JSON even when the input is refused", "[cli]") {
    const Run r = run_cli("check " + std::string(LUCENT_SOURCE_DIR) + "/tests/data/bad/wrong-magic.glb --json");
    CHECK(r.exit_code == 3);
    const nlohmann::json j = nlohmann::json::parse(r.out);
    CHECK(j["bakeable"] == false);
    CHECK(j["error"]["status"] == "invalid_input");
    CHECK(j["error"]["exit_code"] == 3);
    CHECK(j["error"]["message"].get<std::string>().find("wrong magic") != std::string::npos);
    CHECK(r.err.find("lucent: error: ") != std::string::npos);
}

TEST_CASE("I/O errors exit 2", "[cli]") {
    const Run missing = run_cli("check /nonexistent/mesh.obj");
    CHECK(missing.exit_code == 2);
    CHECK(missing.err.rfind("lucent: error: ", 0) == 0);
    CHECK(run_cli("sample torus -o /nonexistent/dir/t.glb").exit_code == 2);
}

TEST_CASE("cells --json lists the grid and the cells in ID order and --vdb writes readable grids", "[cli][cells]") {
    const std::string vdb = std::string(LUCENT_TEST_WORK_DIR) + "/cube-cavity-cells.vdb";
    const Run r = run_cli("cells " + samples + "cube-cavity.glb --resolution 25 --json --vdb " + vdb);
    REQUIRE(r.exit_code == 0);
    const nlohmann::json j = nlohmann::json::parse(r.out);
    CHECK(j["grid"]["dims"] == nlohmann::json::array({25, 25, 25}));
    CHECK(j["grid"]["voxel_size"].get<double>() == Approx(1.0 / 23.0));
    CHECK(j["grid"]["origin"].size() == 3);
    CHECK(j["endpoints"] == "surface");
    const size_t m = j["cells"].get<size_t>();
    REQUIRE(j["cell_list"].size() == m);
    CHECK(j["vertices"] == 2007);
    CHECK(j["vertices_mapped"] == 486);  // the cube's; the cavity's are hidden
    for (size_t id = 0; id < m; ++id) {
        const auto& c = j["cell_list"][id];
        REQUIRE(c["id"] == id);
        REQUIRE(c["voxel"].size() == 3);
        REQUIRE(c["point"].size() == 3);
        REQUIRE(c["centre"].size() == 3);
    }
    CHECK(run_cli("cells " + samples + "torus.glb --endpoints center --json --compact").exit_code == 0);
    CHECK(run_cli("cells " + samples + "torus.glb --resolution 2").exit_code == 1);
    CHECK(run_cli("cells " + samples + "torus.glb --endpoints middle").exit_code == 1);
    CHECK(run_cli("cells " + std::string(LUCENT_SOURCE_DIR) + "/tests/data/bad/wrong-magic.glb").exit_code == 3);

    openvdb::initialize();
    openvdb::io::File file(vdb);
    file.open();
    openvdb::GridPtrVecPtr grids = file.getGrids();
    auto inside = openvdb::gridPtrCast<openvdb::BoolGrid>(file.readGrid("inside_cube-cavity/cube-material"));
    auto cells = openvdb::gridPtrCast<openvdb::Int32Grid>(file.readGrid("cells"));
    file.close();
    REQUIRE(grids->size() == 2);
    REQUIRE(inside);
    REQUIRE(cells);
    CHECK(cells->activeVoxelCount() == m);
    // Index space: voxel (i, j, k)'s centre at integer (i, j, k).
    const auto& first = j["cell_list"][0];
    const openvdb::Coord ijk(first["voxel"][0].get<int>(), first["voxel"][1].get<int>(), first["voxel"][2].get<int>());
    CHECK(cells->tree().getValue(ijk) == 0);
    const openvdb::Vec3d world = cells->indexToWorld(ijk);
    for (int a = 0; a < 3; ++a) CHECK(world[a] == Approx(first["centre"][a].get<double>()));
}

TEST_CASE("lucent bake writes a .tlut that validate and inspect read back", "[cli]") {
    const std::string out = std::string(LUCENT_TEST_WORK_DIR) + "/cli-bake-bottle.tlut";
    std::remove(out.c_str());
    const Run bake = run_cli("bake '" + samples + "bottle.glb' -o '" + out + "' --resolution 16 --bits 16");
    REQUIRE(bake.exit_code == 0);
    CHECK(bake.out.find("2 channel(s), 16 bits") != std::string::npos);
    const Run valid = run_cli("validate '" + out + "'");
    CHECK(valid.exit_code == 0);
    CHECK(valid.out.find("valid .tlut (format version 1)") != std::string::npos);
    const Run inspect = run_cli("inspect '" + out + "' --json --cells");
    REQUIRE(inspect.exit_code == 0);
    const nlohmann::json j = nlohmann::json::parse(inspect.out);
    CHECK(j["format_version"] == 1);
    CHECK(j["bits"] == 16);
    CHECK(j["channels"] == 2);
    CHECK(j["channel_list"][0]["name"] == "bottle/glass");
    CHECK(j["channel_list"][1]["name"] == "bottle/liquid");
    CHECK(j["cell_list"].size() == j["cells"].get<size_t>());
    // The same cells as `lucent cells` at the same resolution.
    const Run cells = run_cli("cells '" + samples + "bottle.glb' --resolution 16 --json");
    REQUIRE(cells.exit_code == 0);
    const nlohmann::json c = nlohmann::json::parse(cells.out);
    REQUIRE(c["cells"] == j["cells"]);
    size_t far = 0;
    for (size_t i = 0; i < c["cell_list"].size(); ++i) {
        CHECK(c["cell_list"][i]["voxel"] == j["cell_list"][i]["voxel"]);
        for (size_t a = 0; a < 3; ++a) {
            // The stored point is within 1/65536 voxel of the baked one.
            far += std::abs(c["cell_list"][i]["point"][a].get<double>() - j["cell_list"][i]["point"][a].get<double>()) >
                   c["grid"]["voxel_size"].get<double>() / 65536.0;
            far += std::abs(c["cell_list"][i]["centre"][a].get<double>() - j["cell_list"][i]["centre"][a].get<double>()) > 1e-12;
        }
    }
    CHECK(far == 0);
    // One medium with --media merged, the same file for any thread count.
    const std::string merged = std::string(LUCENT_TEST_WORK_DIR) + "/cli-bake-merged.tlut";
    REQUIRE(run_cli("bake '" + samples + "bottle.glb' -o '" + merged + "' --resolution 16 --media merged -j 1").exit_code == 0);
    CHECK(nlohmann::json::parse(run_cli("inspect '" + merged + "' --json").out)["channels"] == 1);
    const std::string merged8 = std::string(LUCENT_TEST_WORK_DIR) + "/cli-bake-merged-j8.tlut";
    REQUIRE(run_cli("bake '" + samples + "bottle.glb' -o '" + merged8 + "' --resolution 16 --media merged -j 8").exit_code == 0);
    const Run cmp = run_cli("validate '" + merged8 + "'");
    CHECK(cmp.exit_code == 0);
    std::FILE* a = std::fopen(merged.c_str(), "rb");
    std::FILE* b = std::fopen(merged8.c_str(), "rb");
    REQUIRE(a);
    REQUIRE(b);
    int ca, cb;
    size_t differ = 0;
    do {
        ca = std::fgetc(a);
        cb = std::fgetc(b);
        differ += ca != cb;
    } while (ca != EOF && cb != EOF);
    std::fclose(a);
    std::fclose(b);
    CHECK(differ == 0);
}

TEST_CASE("lucent validate and inspect refuse bad tables with the spec's error names", "[cli]") {
    const std::string vectors = std::string(LUCENT_SOURCE_DIR) + "/tests/conformance/vectors/";
    const std::pair<const char*, const char*> cases[] = {
        {"bad_identifier.tlut", "BAD_IDENTIFIER"},
        {"trailing_bytes.tlut", "TRAILING_BYTES"},
        {"bad_section_checksum.tlut", "BAD_SECTION_CHECKSUM"},
        {"corrupt_stream_state.tlut", "CORRUPT_STREAM"},
        {"invalid_cells_duplicate.tlut", "INVALID_CELLS"},
    };
    for (const auto& [file, name] : cases) {
        INFO(file);
        const Run v = run_cli("validate '" + vectors + file + "'");
        CHECK(v.exit_code == 3);
        CHECK(v.err.find(name) != std::string::npos);
    }
    const Run missing = run_cli("validate '" + vectors + "no-such-file.tlut'");
    CHECK(missing.exit_code == 2);
    CHECK(run_cli("inspect '" + vectors + "bad_identifier.tlut'").exit_code == 3);
    CHECK(run_cli("inspect '" + vectors + "valid_prans8_smooth.tlut'").exit_code == 0);
    const Run prans32 = run_cli("inspect '" + vectors + "valid_prans32_noisy.tlut' --json");
    CHECK(prans32.exit_code == 0);
    CHECK(prans32.out.find("\"prans32\"") != std::string::npos);
    CHECK(run_cli("bake '" + samples + "bottle.glb' -o x.tlut --codec zip").exit_code == 1);
    CHECK(run_cli("bake '" + samples + "bottle.glb' -o x.tlut --codec raw --near-lossless 1").exit_code == 1);
    CHECK(run_cli("validate '" + samples + "bottle.glb'").exit_code == 3);  // glTF without EXT_mesh_thickness_lut
    const Run bad_bits = run_cli("bake '" + samples + "bottle.glb' -o x.tlut --bits 12");
    CHECK(bad_bits.exit_code == 1);
    CHECK(run_cli("bake '" + samples + "bottle.glb' -o x.tlut --thickness fuzzy").exit_code == 1);
    CHECK(run_cli("bake '" + samples + "bottle.glb'").exit_code == 1);
}

TEST_CASE("lucent bake -r writes a report, the same bytes for any thread count, and export writes the EXR", "[cli]") {
    const std::string work = std::string(LUCENT_TEST_WORK_DIR) + "/cli-bake-report";
    const std::string a = work + "-1.tlut", b = work + "-2.tlut", report = work + ".json", exr = work + ".exr";
    for (const std::string& f : {a, b, report, exr}) std::remove(f.c_str());
    REQUIRE(run_cli("bake '" + samples + "cube-cavity.glb' -o '" + a + "' --resolution 14 -j 1 -r '" + report + "'").exit_code == 0);
    REQUIRE(run_cli("bake '" + samples + "cube-cavity.glb' -o '" + b + "' --resolution 14 --threads 2").exit_code == 0);
    const std::string bytes = slurp(a);
    REQUIRE(!bytes.empty());
    CHECK(bytes == slurp(b));
    const nlohmann::json j = nlohmann::json::parse(slurp(report));
    CHECK(j["thickness"] == "exact");
    CHECK(j["cells"].get<int>() > 100);
    CHECK(j["lut"]["file_bytes"].get<size_t>() == bytes.size());
    std::vector<std::string> stages;
    for (const auto& s : j["stages"]) stages.push_back(s["name"]);
    CHECK(stages == std::vector<std::string>{"load", "check", "grid", "cells", "chords", "lut", "accuracy"});
    CHECK(j["peak_rss_mib"].get<double>() > 1.0);
    // Exact engine, 8 bits: the stored values are the reference's to within
    // a half code step (plus the engines' 1e-6 agreement).
    const auto& acc = j["accuracy"]["channels"][0];
    CHECK(acc["chords"].get<int>() == 256);
    CHECK(acc["max_abs_error"].get<double>() <= acc["half_code_step"].get<double>() * 1.0001 + 1e-6);
    const Run ex = run_cli("export '" + a + "' --lut-exr '" + exr + "'");
    CHECK(ex.exit_code == 0);
    CHECK(slurp(exr).substr(0, 4) == std::string("\x76\x2f\x31\x01", 4));  // the OpenEXR magic
    CHECK(run_cli("export '" + a + "'").exit_code == 1);
    CHECK(run_cli("export '" + work + "-missing.tlut' --lut-exr '" + exr + "'").exit_code == 2);
}

TEST_CASE("lucent bake --code-tolerance: a smaller lossless file, its error within the stated bound", "[cli]") {
    const std::string work = std::string(LUCENT_TEST_WORK_DIR) + "/cli-code-tolerance";
    const std::string nearest = work + "-nearest.tlut", shaped = work + "-3.tlut", report = work + ".json";
    for (const std::string& f : {nearest, shaped, report}) std::remove(f.c_str());
    const std::string bake = "bake '" + samples + "cube-cavity.glb' --resolution 14 ";
    REQUIRE(run_cli(bake + "-o '" + nearest + "'").exit_code == 0);
    REQUIRE(run_cli(bake + "-o '" + shaped + "' --code-tolerance 3 -r '" + report + "'").exit_code == 0);
    CHECK(slurp(shaped).size() < slurp(nearest).size());
    const Run v = run_cli("validate '" + shaped + "'");
    CHECK(v.exit_code == 0);
    const nlohmann::json j = nlohmann::json::parse(slurp(report));
    CHECK(j["code_tolerance"].get<double>() == 3.0);
    const auto& acc = j["accuracy"]["channels"][0];
    CHECK(acc["quantization_bound"].get<double>() == Approx(6.0 * acc["half_code_step"].get<double>()));
    CHECK(acc["max_abs_error"].get<double>() <= acc["quantization_bound"].get<double>() * 1.0001 + 1e-6);
    CHECK(acc["max_abs_error"].get<double>() > acc["half_code_step"].get<double>());  // it does trade accuracy
    for (const char* bad : {"0.3", "256", "two", "nan", ""})
        CHECK(run_cli(bake + "-o x.tlut --code-tolerance '" + bad + "'").exit_code == 1);
    CHECK(run_cli(bake + "-o x.tlut --code-tolerance 2 --near-lossless 1").exit_code == 1);
    CHECK(run_cli(bake + "-o x.tlut --code-tolerance 2 --codec raw").exit_code == 1);
    for (const char* bad : {" 2", "0x1p1", "2e0", "+2", "."})
        CHECK(run_cli(bake + "-o x.tlut --code-tolerance '" + bad + "'").exit_code == 1);
    // --near-lossless: the report's accuracy is the decoded codes', within
    // E + 1/2 steps.
    REQUIRE(run_cli(bake + "-o '" + shaped + "' --near-lossless 4 -r '" + report + "'").exit_code == 0);
    const nlohmann::json nl = nlohmann::json::parse(slurp(report));
    const auto& nacc = nl["accuracy"]["channels"][0];
    CHECK(nacc["quantization_bound"].get<double>() == Approx(9.0 * nacc["half_code_step"].get<double>()));
    CHECK(nacc["max_abs_error"].get<double>() <= nacc["quantization_bound"].get<double>() * 1.0001 + 1e-6);
    CHECK(nacc["max_abs_error"].get<double>() > nacc["half_code_step"].get<double>() * 1.0001 + 1e-6);
    // --max-error measures its candidates with the tolerance they are written with.
    const std::string me = "bake '" + samples + "cube-cavity.glb' -o '" + shaped + "' --resolution 16 --max-error 0.01 -r '" + report + "'";
    REQUIRE(run_cli(me).exit_code == 0);
    const double plain_error = nlohmann::json::parse(slurp(report))["max_error"]["tried"][0]["mean_error"].get<double>();
    REQUIRE(run_cli(me + " --code-tolerance 8.5").exit_code == 0);
    const double shaped_error = nlohmann::json::parse(slurp(report))["max_error"]["tried"][0]["mean_error"].get<double>();
    CHECK(shaped_error > plain_error * 1.05);
    // With fixed lights the table is reduced first: the accuracy is the kept
    // pairs', and there is no full table to size.
    REQUIRE(run_cli(bake + "-o '" + shaped + "' --code-tolerance 2.5 --light-dir 0,0.3,-1 -r '" + report + "'").exit_code == 0);
    const nlohmann::json lj = nlohmann::json::parse(slurp(report));
    CHECK(lj["reduced_for_lights"]["full_file_bytes"].is_null());
    CHECK(lj["reduced_for_lights"]["pairs_kept"].get<uint64_t>() > 0);
    const auto& lacc = lj["accuracy"]["channels"][0];
    CHECK(lacc["pairs"] == "kept for the lights");
    CHECK(lacc["chords"].get<int>() == 256);
    CHECK(lacc["max_abs_error"].get<double>() <= lacc["quantization_bound"].get<double>() * 1.0001 + 1e-6);
    CHECK(run_cli("validate '" + shaped + "'").exit_code == 0);
}

TEST_CASE("lucent bake writes baked glTF that validate, inspect and export read", "[cli]") {
    const std::string work = std::string(LUCENT_TEST_WORK_DIR) + "/cli-baked";
    const std::string glb = work + ".glb", gltf = work + ".gltf", sidecar = work + "-table.tlut", exr = work + ".exr";
    const std::string report = work + "-report.json";
    REQUIRE(run_cli("bake '" + samples + "bottle.glb' -o '" + glb + "' --resolution 14 -r '" + report + "'").exit_code == 0);
    const Run v = run_cli("validate '" + glb + "'");
    CHECK(v.exit_code == 0);
    CHECK(v.out.find("table 0: valid .tlut") != std::string::npos);
    const Run inspect = run_cli("inspect '" + glb + "' --json");
    REQUIRE(inspect.exit_code == 0);
    const nlohmann::json j = nlohmann::json::parse(inspect.out);
    REQUIRE(j["tables"].size() == 1);
    CHECK(j["tables"][0]["channels"] == 2);
    CHECK(j["tables"][0]["primitives"][0]["vertices"] == 11668);
    CHECK(j["tables"][0]["primitives"][0]["vertices_with_cell"].get<int>() > 0);
    CHECK(run_cli("export '" + glb + "' --lut-exr '" + exr + "'").exit_code == 0);
    CHECK(run_cli("export '" + glb + "' --lut-exr '" + exr + "' --table 1").exit_code == 1);

    REQUIRE(run_cli("bake '" + samples + "bottle.glb' -o '" + gltf + "' --resolution 14 --tlut '" + sidecar + "' --draco").exit_code == 0);
    CHECK(run_cli("validate '" + gltf + "'").exit_code == 0);
    std::FILE* f = std::fopen(sidecar.c_str(), "rb");
    CHECK(f != nullptr);
    if (f) std::fclose(f);
    CHECK(run_cli("validate '" + sidecar + "'").exit_code == 0);

    // Two meshes with baked media: a glTF output gets a table for each, a
    // .tlut asks which one.
    const std::string fixture = std::string(LUCENT_SOURCE_DIR) + "/tests/data/gltf/preserve/scene.gltf";
    const std::string two = work + "-two.glb", two_report = work + "-two.json";
    REQUIRE(run_cli("bake '" + fixture + "' -o '" + two + "' -m glass -m painted --resolution 10 -r '" + two_report + "'").exit_code == 0);
    const Run two_inspect = run_cli("inspect '" + two + "' --json");
    REQUIRE(two_inspect.exit_code == 0);
    const nlohmann::json tj = nlohmann::json::parse(two_inspect.out);
    REQUIRE(tj["tables"].size() == 2);
    CHECK(tj["tables"][0]["mesh"] == 0);
    CHECK(tj["tables"][1]["mesh"] == 1);
    CHECK(tj["tables"][1]["primitives"][0]["mesh"] == 1);
    CHECK(nlohmann::json::parse(slurp(two_report))["tables"].size() == 2);
    CHECK(run_cli("bake '" + fixture + "' -o '" + work + "-two.tlut' -m glass -m painted --resolution 10").exit_code == 1);
    CHECK(run_cli("bake '" + fixture + "' -o '" + work + "-one.glb' -m glass -m painted --mesh 1 --resolution 10").exit_code == 0);

    CHECK(run_cli("bake '" + samples + "bottle.glb' -o x.tlut --tlut y.tlut").exit_code == 1);
    CHECK(run_cli("bake '" + samples + "bottle.glb' -o x.tlut --draco").exit_code == 1);
    CHECK(run_cli("bake '" + samples + "bottle.glb' -o x.obj").exit_code == 1);
    CHECK(run_cli("bake '" + samples + "bottle.glb' -o '" + gltf + "' --tlut /tmp/elsewhere.tlut --resolution 8").exit_code == 1);
    CHECK(run_cli("bake '" + samples + "bottle.glb' -o /nonexistent/dir/x.glb --resolution 8").exit_code == 2);
}

TEST_CASE("lucent render writes PNG and EXR images and refuses bad options", "[cli]") {
    const std::string work = std::string(LUCENT_TEST_WORK_DIR) + "/cli-render";
    const std::string glb = work + ".glb", png = work + ".png", exr = work + ".exr";
    REQUIRE(run_cli("bake '" + samples + "cube-cavity.glb' -o '" + glb + "' --resolution 10").exit_code == 0);
    const Run r = run_cli("render '" + glb + "' -o '" + png + "' --size 64x48 --backend cpu --compare-exact");
    REQUIRE(r.exit_code == 0);
    CHECK(r.out.find("RMSE against exact") != std::string::npos);
    std::FILE* f = std::fopen(png.c_str(), "rb");
    REQUIRE(f != nullptr);
    unsigned char head[8] = {0};
    CHECK(std::fread(head, 1, 8, f) == 8);
    std::fclose(f);
    CHECK(std::memcmp(head, "\x89PNG\r\n\x1a\n", 8) == 0);
    CHECK(run_cli("render '" + glb + "' -o '" + exr + "' --size 32x32 --method tsm --backend gl").exit_code == 0);
    CHECK(run_cli("render '" + glb + "' -o '" + png + "' --method exact --backend gl").exit_code == 5);
    CHECK(run_cli("render '" + glb + "' -o '" + png + "' --method fuzzy").exit_code == 1);
    CHECK(run_cli("render '" + glb + "' -o '" + png + "' --size 0x10").exit_code == 1);
    CHECK(run_cli("render '" + glb + "' -o '" + png + "' --light-dir 0,0,0").exit_code == 1);
    CHECK(run_cli("render '" + glb + "' -o '" + work + ".bmp' --backend cpu --size 8x8").exit_code == 1);
    CHECK(run_cli("render '" + samples + "bottle.glb' -o '" + png + "'").exit_code == 3);  // not baked
}

TEST_CASE("lucent study writes one CSV row and one JSON row per configuration", "[cli]") {
    const std::string dir = std::string(LUCENT_TEST_WORK_DIR) + "/cli-study";
    const Run r = run_cli("study '" + samples + "torus.glb' --out '" + dir +
                          "' --resolutions 8,10 --bits 8 --endpoints surface,center --thickness voxel --lights 2");
    REQUIRE(r.exit_code == 0);
    CHECK(r.out.find("[paper]") != std::string::npos);
    const std::string text = slurp(dir + "/study.json");
    REQUIRE(!text.empty());
    const nlohmann::json j = nlohmann::json::parse(text);
    REQUIRE(j["rows"].size() == 4);  // 2 resolutions x 2 endpoints
    CHECK(j["rows"][0]["lut"]["voxels"]["mean"].get<double>() >= 0.0);
    CHECK(j["rows"][3]["paper_config"] == true);
    const std::string csv = slurp(dir + "/study.csv");
    CHECK(std::count(csv.begin(), csv.end(), '\n') == 5);  // header + 4 rows
    // The charts, and the same charts redrawn from the JSON alone.
    const std::string png_magic = "\x89PNG\r\n\x1a\n";
    for (const char* chart : {"/error-vs-bytes.png", "/error-vs-time.png"}) {
        const std::string png = slurp(dir + chart);
        REQUIRE(png.size() > 1000);
        CHECK(png.compare(0, 8, png_magic) == 0);
    }
    const std::string redrawn = dir + "-redrawn";
    REQUIRE(run_cli("study --plot-from '" + dir + "/study.json' --out '" + redrawn + "'").exit_code == 0);
    CHECK(slurp(redrawn + "/error-vs-bytes.png") == slurp(dir + "/error-vs-bytes.png"));
    CHECK(run_cli("study --plot-from '" + dir + "/study.csv' --out '" + redrawn + "'").exit_code == 3);
    CHECK(run_cli("study --plot-from '" + dir + "/absent.json' --out '" + redrawn + "'").exit_code == 2);
    CHECK(run_cli("study --out '" + redrawn + "'").exit_code == 1);
    // A resolution past the format's 65535 cells is skipped, not the study.
    const std::string skip = dir + "-skip";
    const Run over = run_cli("study '" + samples + "cube-cavity.glb' --out '" + skip +
                             "' --resolutions 8,112 --bits 8 --endpoints center --thickness voxel --lights 2");
    REQUIRE(over.exit_code == 0);
    CHECK(over.err.find("resolution 112 skipped") != std::string::npos);
    const nlohmann::json sj = nlohmann::json::parse(slurp(skip + "/study.json"));
    CHECK(sj["rows"].size() == 1);
    REQUIRE(sj["skipped"].size() == 1);
    CHECK(sj["skipped"][0]["resolution"] == 112);
    CHECK(run_cli("study '" + samples + "torus.glb' --out '" + dir + "' --bits 12").exit_code == 1);
    CHECK(run_cli("study '" + samples + "torus.glb' --out '" + dir + "' --thickness fuzzy").exit_code == 1);
    // --code-tolerances: a row per tolerance, each a smaller table than the
    // nearest codes' and at least its error; a curve of its own in the charts.
    const std::string tol = dir + "-tolerances";
    REQUIRE(run_cli("study '" + samples + "cube-cavity.glb' --out '" + tol +
                    "' --resolutions 12 --bits 8 --endpoints surface --thickness exact --lights 2 --code-tolerances 0.5,3")
                .exit_code == 0);
    const nlohmann::json tj = nlohmann::json::parse(slurp(tol + "/study.json"));
    REQUIRE(tj["rows"].size() == 2);
    CHECK(tj["rows"][0]["code_tolerance"].get<double>() == 0.5);
    CHECK(tj["rows"][1]["code_tolerance"].get<double>() == 3.0);
    CHECK(tj["rows"][1]["lut_bytes"].get<size_t>() < tj["rows"][0]["lut_bytes"].get<size_t>());
    CHECK(tj["rows"][1]["lut"]["voxels"]["mean"].get<double>() >= tj["rows"][0]["lut"]["voxels"]["mean"].get<double>() * 0.999);
    CHECK(slurp(tol + "/error-vs-bytes.png").size() > 1000);
    for (const char* bad : {"0.4", "300", "x", "1,,2"})
        CHECK(run_cli("study '" + samples + "torus.glb' --out '" + dir + "' --code-tolerances '" + bad + "'").exit_code == 1);
    // --media: merged rows (one channel, as bake --media merged writes)
    // beside the separate ones on the bottle's two media; a CSV column and
    // a curve of their own. With one medium merged would repeat separate.
    const std::string med = dir + "-media";
    REQUIRE(run_cli("study '" + samples + "bottle.glb' --out '" + med +
                    "' --resolutions 10 --bits 8 --endpoints surface --thickness exact --lights 2 --media separate,merged")
                .exit_code == 0);
    const nlohmann::json mj = nlohmann::json::parse(slurp(med + "/study.json"));
    REQUIRE(mj["rows"].size() == 2);
    CHECK(mj["rows"][0]["media"] == "separate");
    CHECK(mj["rows"][1]["media"] == "merged");
    CHECK(mj["rows"][0]["cells"] == mj["rows"][1]["cells"]);
    // One channel of the two: about half the bytes, and its bits per value
    // counted over that one channel.
    const double separate_bytes = mj["rows"][0]["lut_bytes"].get<double>(), merged_bytes = mj["rows"][1]["lut_bytes"].get<double>();
    CHECK(merged_bytes < 0.75 * separate_bytes);
    const double values = double(mj["rows"][1]["cells"].get<uint64_t>()) * double(mj["rows"][1]["cells"].get<uint64_t>() + 1) / 2.0;
    CHECK(mj["rows"][1]["bits_per_value"].get<double>() == Approx(8.0 * merged_bytes / values));
    const std::string mcsv = slurp(med + "/study.csv");
    CHECK(mcsv.find(",code_tolerance,media\n") != std::string::npos);
    CHECK(mcsv.find(",0.5,merged\n") != std::string::npos);
    // Its own curve: relabelled as separate media, the row joins the other's
    // curve and the chart changes.
    nlohmann::json relabelled = mj;
    relabelled["rows"][1]["media"] = "separate";
    const std::string relabelled_json = med + "/relabelled.json";
    const std::string relabelled_text = relabelled.dump();
    lucent::write_file_bytes(relabelled_json, std::vector<uint8_t>(relabelled_text.begin(), relabelled_text.end()));
    REQUIRE(run_cli("study --plot-from '" + relabelled_json + "' --out '" + med + "-relabelled'").exit_code == 0);
    REQUIRE(run_cli("study --plot-from '" + med + "/study.json' --out '" + med + "-redrawn'").exit_code == 0);
    CHECK(slurp(med + "-redrawn/error-vs-bytes.png") == slurp(med + "/error-vs-bytes.png"));
    CHECK(slurp(med + "-relabelled/error-vs-bytes.png") != slurp(med + "/error-vs-bytes.png"));
    const Run one = run_cli("study '" + samples + "torus.glb' --out '" + med + "-one' --resolutions 8 --bits 8 --endpoints surface" +
                            " --thickness voxel --lights 2 --media separate,merged");
    REQUIRE(one.exit_code == 0);
    CHECK(one.err.find("one medium") != std::string::npos);
    CHECK(nlohmann::json::parse(slurp(med + "-one/study.json"))["rows"].size() == 1);
    CHECK(run_cli("study '" + samples + "torus.glb' --out '" + dir + "' --media both").exit_code == 1);
}

TEST_CASE("lucent bake --max-error picks the smallest table that meets the error and reports it", "[cli]") {
    const std::string work = std::string(LUCENT_TEST_WORK_DIR) + "/cli-max-error";
    const std::string out = work + ".tlut", report = work + ".json";
    REQUIRE(run_cli("bake '" + samples + "cube-cavity.glb' -o '" + out + "' --max-error 0.5 -r '" + report + "'").exit_code == 0);
    nlohmann::json j = nlohmann::json::parse(slurp(report));
    CHECK(j["max_error"]["met"] == true);
    CHECK(j["max_error"]["reached"].get<double>() <= 0.5);
    CHECK(j["grid"]["resolution"] == j["max_error"]["resolution"]);
    CHECK(j["bits"] == j["max_error"]["bits"]);
    // A target out of reach within the bound: the best tried, with a warning.
    const Run far = run_cli("bake '" + samples + "cube-cavity.glb' -o '" + out + "' --max-error 1e-9d --resolution 16 -r '" + report + "'");
    CHECK(far.exit_code == 0);
    CHECK(far.err.find("not reached") != std::string::npos);
    j = nlohmann::json::parse(slurp(report));
    CHECK(j["max_error"]["met"] == false);
    CHECK(j["max_error"]["tried"].size() == 2);  // N 16 at 8 and 16 bits
    CHECK(run_cli("bake '" + samples + "cube-cavity.glb' -o '" + out + "' --max-error 0.5 --bits 8").exit_code == 1);
    CHECK(run_cli("bake '" + samples + "cube-cavity.glb' -o '" + out + "' --max-error fast").exit_code == 1);
    CHECK(run_cli("bake '" + samples + "cube-cavity.glb' -o '" + out + "' --max-error -1").exit_code == 1);
    CHECK(run_cli("bake '" + samples + "cube-cavity.glb' -o '" + out + "' --max-error 0.5 --resolution 8").exit_code == 1);
}

TEST_CASE("lucent bake --max-bytes writes the most accurate table within the budget and reports the search", "[cli]") {
    const std::string work = std::string(LUCENT_TEST_WORK_DIR) + "/cli-max-bytes";
    const std::string out = work + ".tlut", report = work + ".json", again = work + "-again.tlut";
    const uint64_t budget = 60000;
    REQUIRE(run_cli("bake '" + samples + "cube-cavity.glb' -o '" + out + "' --max-bytes 60k --resolution 32 -r '" + report + "'").exit_code ==
            0);
    const nlohmann::json j = nlohmann::json::parse(slurp(report));
    const auto& mb = j["max_bytes"];
    CHECK(mb["budget"] == budget);
    const std::string bytes = slurp(out);
    CHECK(bytes.size() <= budget);
    CHECK(bytes.size() == mb["lut_bytes"].get<size_t>());
    CHECK(j["grid"]["resolution"] == mb["resolution"]);
    CHECK(j["bits"] == mb["bits"]);
    // Every candidate within the budget was measured, none over it; the
    // chosen one has the least error of those; the search went past the
    // chosen resolution until even its smallest table was over.
    size_t within = 0, over = 0;
    double least = 1e300;
    uint32_t last = 0;
    for (const auto& t : mb["tried"]) {
        const bool fits = t["lut_bytes"].get<uint64_t>() <= budget;
        CHECK(fits == t["mean_error"].is_number());
        if (fits) least = std::min(least, t["mean_error"].get<double>());
        (fits ? within : over) += 1;
        last = t["resolution"].get<uint32_t>();
    }
    CHECK(within >= 4);
    CHECK(over >= 1);
    CHECK(mb["mean_error"].get<double>() == least);
    CHECK(last > mb["resolution"].get<uint32_t>());
    // The same table from its settings given by hand.
    char tolerance[32];
    std::snprintf(tolerance, sizeof tolerance, "%g", mb["code_tolerance"].get<double>());
    REQUIRE(run_cli("bake '" + samples + "cube-cavity.glb' -o '" + again + "' --resolution " + std::to_string(mb["resolution"].get<uint32_t>()) +
                    " --bits " + std::to_string(mb["bits"].get<uint32_t>()) + " --code-tolerance " + tolerance)
                .exit_code == 0);
    CHECK(slurp(again) == bytes);
    // A budget nothing meets stops the bake with the smallest size tried.
    const Run tiny = run_cli("bake '" + samples + "cube-cavity.glb' -o '" + work + "-tiny.tlut' --max-bytes 1k --resolution 16");
    CHECK(tiny.exit_code == 3);
    CHECK(tiny.err.find("no table fits") != std::string::npos);
    for (const char* bad : {"0", "x", "1.5q", "-2k", "0.5"})
        CHECK(run_cli("bake '" + samples + "cube-cavity.glb' -o '" + out + "' --max-bytes '" + bad + "'").exit_code == 1);
    CHECK(run_cli("bake '" + samples + "cube-cavity.glb' -o '" + out + "' --max-bytes 60k --bits 8").exit_code == 1);
    CHECK(run_cli("bake '" + samples + "cube-cavity.glb' -o '" + out + "' --max-bytes 60k --max-error 0.5").exit_code == 1);
    CHECK(run_cli("bake '" + samples + "cube-cavity.glb' -o '" + out + "' --max-bytes 60k --light-dir 0,0,1").exit_code == 1);
    CHECK(run_cli("bake '" + samples + "cube-cavity.glb' -o '" + out + "' --max-bytes 60k --near-lossless 2").exit_code == 1);
    CHECK(run_cli("bake '" + samples + "cube-cavity.glb' -o '" + out + "' --max-bytes 60k --resolution 6").exit_code == 1);
}

TEST_CASE("lucent bake --light-dir writes a reduced table that renders that light as the full table does", "[cli][fixed_lights]") {
    const std::string work = std::string(LUCENT_TEST_WORK_DIR) + "/cli-fixed-light";
    const std::string full = work + "-full.glb", reduced = work + "-reduced.glb", report = work + ".json";
    REQUIRE(run_cli("bake '" + samples + "torus.glb' -o '" + full + "' --resolution 24").exit_code == 0);
    const Run r = run_cli("bake '" + samples + "torus.glb' -o '" + reduced + "' --resolution 24 --light-dir -0.4,0.5,-1 -r '" + report + "'");
    REQUIRE(r.exit_code == 0);
    CHECK(r.out.find("reduced to 1 light direction") != std::string::npos);
    const nlohmann::json j = nlohmann::json::parse(slurp(report));
    const auto& red = j["reduced_for_lights"];
    CHECK(red["pairs_kept"].get<uint64_t>() < red["pairs"].get<uint64_t>() / 10);
    CHECK(red["file_bytes"].get<uint64_t>() * 4 < red["full_file_bytes"].get<uint64_t>());
    CHECK(slurp(reduced).size() < slurp(full).size());
    // The runtime path: the renderer reads the reduced table through the
    // same format and shading; for its light the per-vertex image is the
    // full table's, and for another light it is not.
    const auto a = lucent::load_render_asset(full), b = lucent::load_render_asset(reduced);
    lucent::RenderView view;
    view.width = view.height = 96;
    view.light_size = 256;
    view.light_dir = {-0.4, 0.5, -1.0};
    const lucent::Image fa = lucent::render(*a, view, lucent::RenderMethod::lut, lucent::RenderBackend::cpu);
    const lucent::Image fb = lucent::render(*b, view, lucent::RenderMethod::lut, lucent::RenderBackend::cpu);
    CHECK(lucent::image_rmse(fa, fb) < 1e-3);
    // The reference shaders read it the same way (GL, Mesa's llvmpipe here).
    const lucent::Image ga = lucent::render(*a, view, lucent::RenderMethod::lut, lucent::RenderBackend::gl);
    const lucent::Image gb = lucent::render(*b, view, lucent::RenderMethod::lut, lucent::RenderBackend::gl);
    CHECK(lucent::image_rmse(ga, gb) < 1e-3);
    // Per fragment the shader blends neighbouring cells, some of whose pairs
    // the reduction did not keep: close, not equal.
    const lucent::Image pa = lucent::render(*a, view, lucent::RenderMethod::lut_fragment, lucent::RenderBackend::gl);
    const lucent::Image pb = lucent::render(*b, view, lucent::RenderMethod::lut_fragment, lucent::RenderBackend::gl);
    CHECK(lucent::image_rmse(pa, pb) < 0.01);  // 0.0013 measured
    view.light_dir = {1.0, 0.0, 0.2};
    const lucent::Image sa = lucent::render(*a, view, lucent::RenderMethod::lut, lucent::RenderBackend::cpu);
    const lucent::Image sb = lucent::render(*b, view, lucent::RenderMethod::lut, lucent::RenderBackend::cpu);
    CHECK(lucent::image_rmse(sa, sb) > 0.02);
    CHECK(run_cli("bake '" + samples + "torus.glb' -o '" + reduced + "' --light-cone 5").exit_code == 1);
    CHECK(run_cli("bake '" + samples + "torus.glb' -o '" + reduced + "' --light-dir 0,0,1 --light-cone 95").exit_code == 1);
    CHECK(run_cli("bake '" + samples + "torus.glb' -o '" + reduced + "' --light-dir 0,0,0").exit_code == 1);
}

TEST_CASE("lucent bake --scene-lights takes the input's KHR_lights_punctual directional lights in the mesh's space", "[cli][fixed_lights]") {
    const std::string work = std::string(LUCENT_TEST_WORK_DIR) + "/cli-scene-lights";
    // The torus as .gltf, plus a directional light on a node turned 90
    // degrees about +Y: it shines along -X, so towards it is +X (with the
    // quaternion's rounding, z = -2.2e-16; exactly axis-aligned rays graze
    // the torus differently, so the test gives --light-dir the same value).
    lucent::write_scene(lucent::make_sample("torus"), work + ".gltf");
    nlohmann::json g = nlohmann::json::parse(slurp(work + ".gltf"));
    const std::string unlit = work + "-unlit.gltf";
    {
        std::FILE* f = std::fopen(unlit.c_str(), "wb");
        const std::string text = g.dump();
        std::fwrite(text.data(), 1, text.size(), f);
        std::fclose(f);
    }
    g["extensionsUsed"].push_back("KHR_lights_punctual");
    g["extensions"]["KHR_lights_punctual"]["lights"] = {{{"type", "directional"}, {"name", "sun"}}};
    g["nodes"].push_back({{"name", "sun"}, {"rotation", {0.0, 0.70710678118654752, 0.0, 0.70710678118654752}},
                          {"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}});
    g["scenes"][0]["nodes"].push_back(g["nodes"].size() - 1);
    const std::string lit = work + "-lit.gltf";
    {
        std::FILE* f = std::fopen(lit.c_str(), "wb");
        const std::string text = g.dump();
        std::fwrite(text.data(), 1, text.size(), f);
        std::fclose(f);
    }
    const std::string a = work + "-scene.json", b = work + "-dir.json";
    REQUIRE(run_cli("bake '" + lit + "' -o '" + work + "-a.tlut' --resolution 16 --scene-lights -r '" + a + "'").exit_code == 0);
    REQUIRE(run_cli("bake '" + lit + "' -o '" + work + "-b.tlut' --resolution 16 --light-dir 1,0,-2.220446049250313e-16 -r '" + b + "'").exit_code == 0);
    const nlohmann::json ja = nlohmann::json::parse(slurp(a)), jb = nlohmann::json::parse(slurp(b));
    CHECK(ja["reduced_for_lights"]["light_directions"] == 1);
    CHECK(ja["reduced_for_lights"]["pairs_kept"] == jb["reduced_for_lights"]["pairs_kept"]);
    CHECK(ja["reduced_for_lights"]["file_bytes"] == jb["reduced_for_lights"]["file_bytes"]);
    // The mesh's node turned 45 degrees about +Z and stretched 2x along its
    // y: the light (+X in the world) is A^-1 (1, 0, 0) in the mesh's space,
    // S^-1 R^-1 (1, 0, 0) = (0.7071, -0.3536, 0), normalized (2, -1, 0) / sqrt 5.
    g["nodes"][0]["rotation"] = {0.0, 0.0, 0.38268343236508984, 0.92387953251128674};
    g["nodes"][0]["scale"] = {1.0, 2.0, 1.0};
    const std::string turned = work + "-turned.gltf";
    {
        std::FILE* f = std::fopen(turned.c_str(), "wb");
        const std::string text = g.dump();
        std::fwrite(text.data(), 1, text.size(), f);
        std::fclose(f);
    }
    REQUIRE(run_cli("bake '" + turned + "' -o '" + work + "-t.tlut' --resolution 16 --scene-lights").exit_code == 0);
    const Run info = run_cli("inspect '" + work + "-t.tlut' --json");
    REQUIRE(info.exit_code == 0);
    const nlohmann::json ij = nlohmann::json::parse(info.out);
    const auto& d = ij["reduced_for_lights"]["directions"][0];
    CHECK(d[0].get<double>() == Approx(2.0 / std::sqrt(5.0)).margin(1e-12));
    CHECK(d[1].get<double>() == Approx(-1.0 / std::sqrt(5.0)).margin(1e-12));
    CHECK(d[2].get<double>() == Approx(0.0).margin(1e-12));
    // No light in the input: a usage error, not a silent full table.
    CHECK(run_cli("bake '" + unlit + "' -o '" + work + "-c.tlut' --resolution 16 --scene-lights").exit_code == 1);
}
