// lucent bake: input -> cells -> chords -> .tlut.
#include "args.hpp"
#include "common.hpp"

#include "lucent/baker/accuracy.hpp"
#include "lucent/baker/chords.hpp"
#include "lucent/baker/error.hpp"
#include "lucent/baker/fixed_lights.hpp"
#include "lucent/baker/gltf_bake.hpp"
#include "lucent/baker/load.hpp"
#include "lucent/baker/lut.hpp"
#include "lucent/baker/pipeline.hpp"
#include "lucent/baker/vec3.hpp"
#include "lucent/lut.hpp"  // lut_max_code_error
#include "lucent/version.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <random>
#include <string>
#include <utility>

namespace lucent::cli {
namespace {

// The stored table against the CGAL reference engine on a fixed sample of
// chords: what the bake's choices (engine, resolution, bits) cost in
// accuracy, in mesh units, as the report states it.
// The codes compared are code_of(c, i, j), the stored table's (after
// --near-lossless, the decoder's); quantization_bound is the largest error
// the quantization and the codec allow, in mesh units: `bound` code steps.
// With `kept`, only pairs it keeps are sampled (a table reduced before its
// codes were chosen has no full table to measure).
template <class CodeOf>
nlohmann::ordered_json accuracy_sample(const CellsResult& r, Endpoints endpoints, bool merged, const LutContent& lut,
                                       const CodeOf& code_of, double bound, const LightPairs* kept) {
    const ReferenceChordTracer reference(r.solid_ptrs, chord_surface_tolerance(r.cells.grid));
    const auto& cells = r.cells.cells;
    const size_t m = cells.size(), channels = lut.channels.size();
    std::mt19937_64 rng(20261214);
    const size_t wanted = m < 2 ? 0 : 256;
    std::vector<double> want(std::max<size_t>(r.solids.size(), 1));
    std::vector<double> sum(channels, 0.0), worst(channels, 0.0);
    size_t samples = 0;
    // A reduced table may keep few pairs: at most 2^20 draws.
    for (size_t draw = 0; samples < wanted && draw < (size_t(1) << 20); ++draw) {
        const uint32_t i = uint32_t(rng() % m), j = uint32_t(rng() % m);
        if (kept && !kept->has(packed_index(i, j))) continue;
        ++samples;
        reference.thickness(cells[i].endpoint(endpoints), cells[j].endpoint(endpoints), merged, want.data());
        for (size_t c = 0; c < channels; ++c) {
            const double e = std::fabs(double(code_of(c, i, j)) * lut.channels[c].scale - want[c]);
            sum[c] += e;
            worst[c] = std::max(worst[c], e);
        }
    }
    if (samples < wanted)
        std::fprintf(stderr, "lucent: warning: the report's accuracy found only %zu kept pairs in %zu draws (of %zu wanted)\n", samples,
                     size_t(1) << 20, wanted);
    nlohmann::ordered_json out = nlohmann::ordered_json::array();
    for (size_t c = 0; c < channels; ++c)
        out.push_back({{"channel", lut.channels[c].name},
                       {"chords", samples},
                       {"pairs", kept ? "kept for the lights" : "all"},
                       {"mean_abs_error", samples ? sum[c] / double(samples) : 0.0},
                       {"max_abs_error", worst[c]},
                       {"half_code_step", 0.5 * lut.channels[c].scale},
                       {"quantization_bound", bound * lut.channels[c].scale}});
    return out;
}

// --max-error E: a mean error by the metric of DESIGN.md section 4, in
// voxels ("0.5"), as a fraction of the bounding-box diagonal ("0.002d") or
// in transmittance ("0.01t").
struct ErrorTarget {
    double value = 0.0;
    char unit = 'v';  // v voxels, d diagonal, t transmittance
    double of(const AccuracyReport& a) const {
        return unit == 'd' ? a.lut.diagonal.mean : unit == 't' ? a.lut.transmittance.mean : a.lut.voxels.mean;
    }
    const char* unit_name() const { return unit == 'd' ? "of the diagonal" : unit == 't' ? "in transmittance" : "voxels"; }
};

ErrorTarget parse_error_target(const std::string& text) {
    ErrorTarget t;
    std::string number = text;
    if (!number.empty() && (number.back() == 'd' || number.back() == 't')) {
        t.unit = number.back();
        number.pop_back();
    }
    char* end = nullptr;
    t.value = std::strtod(number.c_str(), &end);
    if (number.empty() || *end != '\0' || !(t.value > 0.0) || !std::isfinite(t.value))
        throw Error(Status::usage, "--max-error takes a positive number of voxels (0.5), a diagonal fraction (0.002d) or a "
                                   "transmittance (0.01t), not '" + text + "'");
    return t;
}

// One resolution's table as a --max-error or --max-bytes search measures
// it: the cells, the chords, the channels' names and the metric's job (16
// light directions, the media's sigma).
struct Candidate {
    CellsResult cells;
    ChordTable table;
    std::vector<std::string> names;
    AccuracyJob accuracy;
};

Candidate bake_candidate(const Scene& scene, CellsJob job, const ChordsJob& chords_job, bool exact, uint32_t resolution) {
    Candidate c;
    job.resolution = resolution;
    job.on_stage = nullptr;
    c.cells = run_to_cells(scene, job);
    const CellsResult& r = c.cells;
    c.table = exact ? exact_chords(r.solid_ptrs, r.cells, chords_job) : voxel_chords(r.voxels, r.cells, chords_job);
    c.names = channel_names(r, chords_job.merge_media);
    c.accuracy.light_directions = 16;
    c.accuracy.sigma = media_sigma(scene, r, chords_job.merge_media);
    return c;
}

struct ErrorChoice {
    uint32_t resolution = 0, bits = 8;
    double reached = 0.0;
    bool met = false;
    nlohmann::ordered_json tried = nlohmann::ordered_json::array();
};

// A resolution and bits whose table meets the target: resolutions from
// small to large, 8 bits before 16 at each, the first that meets it (the
// table grows with both, so this is the cheapest up to the one case where
// 16 bits at N would be larger than 8 bits at the next N). Measured on the metric's own chords (light entry points
// to vertices), which are not the table's cell pairs. Without a candidate
// meeting it, the last one tried (the largest, 16 bits).
ErrorChoice choose_for_error(const Scene& scene, const CellsJob& job, const ChordsJob& chords_job, bool exact, const ErrorTarget& target,
                             uint32_t largest, double code_tolerance) {
    ErrorChoice choice;
    for (uint32_t n : {16u, 24u, 32u, 48u, 64u, 96u, 128u, 192u, 256u}) {
        if (n > largest) break;
        const Candidate c = bake_candidate(scene, job, chords_job, exact, n);
        const CellsResult& r = c.cells;
        for (uint32_t bits : {8u, 16u}) {
            // The candidate as it would be written (its code tolerance, if
            // any, in code steps of these bits).
            const std::vector<uint8_t> bytes = encode_lut(make_lut(r.cells, chords_job.endpoints, c.table, bits, c.names, code_tolerance));
            Lut lut;
            if (lut_load(bytes.data(), bytes.size(), lut) != LutResult::ok) throw Error(Status::runtime, "a candidate table does not decode");
            const double e = target.of(measure_accuracy(r, lut, c.accuracy));
            choice.tried.push_back({{"resolution", n}, {"bits", bits}, {"mean_error", e}, {"lut_bytes", bytes.size()}});
            std::fprintf(stderr, "lucent: max-error: N %u, %u bits: mean error %.5g %s (target %.5g), %zu bytes\n", n, bits, e,
                         target.unit_name(), target.value, bytes.size());
            choice.resolution = n;
            choice.bits = bits;
            choice.reached = e;
            if (e <= target.value) {
                choice.met = true;
                return choice;
            }
        }
    }
    return choice;
}

// --max-bytes B: a budget for the encoded table, in bytes ("1094000") or
// with a decimal suffix ("1.094M", "512k").
uint64_t parse_byte_budget(const std::string& text) {
    std::string number = text;
    double unit = 1.0;
    if (!number.empty()) {
        const char last = number.back();
        if (last == 'k' || last == 'K') unit = 1e3;
        if (last == 'M') unit = 1e6;
        if (last == 'G') unit = 1e9;
        if (unit != 1.0) number.pop_back();
    }
    double value = 0.0;
    try {
        value = parse_decimal("max-bytes", number, 1e-9, 1e12) * unit;
    } catch (const Error&) {
        value = 0.0;
    }
    if (!(value >= 1.0))
        throw Error(Status::usage, "--max-bytes takes a number of bytes, at least 1 (1094000, 1.094M, 512k), not '" + text + "'");
    return uint64_t(value);
}

struct BytesChoice {
    uint32_t resolution = 0, bits = 8;
    double code_tolerance = 0.5;
    uint64_t bytes = 0;
    double mean_error = 0.0;  // of the diagonal
    bool met = false;
    nlohmann::ordered_json tried = nlohmann::ordered_json::array();
};

// The most accurate table within `budget` encoded bytes: over resolutions
// up to `largest`, 8 bits with each code tolerance (the given one only,
// when the user fixed it) and 16 bits with the nearest codes, the one of
// least mean error by DESIGN.md's metric as a fraction of the diagonal
// (comparable across resolutions; ties: fewer bytes). Bytes grow with the
// resolution, so the search stops at the first resolution where even its
// smallest candidate is over the budget. Measured on one mesh's table, as
// run_to_cells() bakes it, with the codec the bake writes.
BytesChoice choose_for_bytes(const Scene& scene, const CellsJob& job, const ChordsJob& chords_job, bool exact, uint64_t budget,
                             uint32_t largest, const std::vector<double>& tolerances, LutCodec codec) {
    BytesChoice choice;
    // Steps of at most 1.25 in N, so a budget is not left far from used:
    // pairs grow as N^4 (2.4 times a step), bytes a little slower (the one-
    // medium bottle: 2.6 times from N = 24 to 32, where pairs grow 3.2). The
    // chords of the largest N tried cost the most, and all the smaller ones
    // together about as much again (N^4 summed over the list below 56 is
    // 1.03 times 56^4).
    for (uint32_t n : {8u, 10u, 12u, 14u, 16u, 20u, 24u, 28u, 32u, 40u, 48u, 56u, 64u, 80u, 96u, 112u, 128u, 160u, 192u, 224u, 256u}) {
        if (n > largest) break;
        const Candidate c = bake_candidate(scene, job, chords_job, exact, n);
        const CellsResult& r = c.cells;
        // The largest tolerance first: the smallest table of this resolution.
        std::vector<std::pair<uint32_t, double>> candidates;
        for (auto t = tolerances.rbegin(); t != tolerances.rend(); ++t) candidates.push_back({8u, *t});
        candidates.push_back({16u, 0.5});
        uint64_t smallest_here = UINT64_MAX;
        for (const auto& [bits, tolerance] : candidates) {
            const std::vector<uint8_t> bytes = encode_lut(make_lut(r.cells, chords_job.endpoints, c.table, bits, c.names, tolerance), codec);
            smallest_here = std::min<uint64_t>(smallest_here, bytes.size());
            if (bytes.size() > budget) {
                choice.tried.push_back({{"resolution", n}, {"bits", bits}, {"code_tolerance", tolerance}, {"lut_bytes", bytes.size()},
                                        {"mean_error", nullptr}});
                std::fprintf(stderr, "lucent: max-bytes: N %u, %u bits, tolerance %g: %zu bytes, over the budget\n", n, bits, tolerance,
                             bytes.size());
                continue;
            }
            Lut lut;
            if (lut_load(bytes.data(), bytes.size(), lut) != LutResult::ok) throw Error(Status::runtime, "a candidate table does not decode");
            const double e = measure_accuracy(r, lut, c.accuracy).lut.diagonal.mean;
            choice.tried.push_back({{"resolution", n}, {"bits", bits}, {"code_tolerance", tolerance}, {"lut_bytes", bytes.size()},
                                    {"mean_error", e}});
            std::fprintf(stderr, "lucent: max-bytes: N %u, %u bits, tolerance %g: %zu bytes, mean error %.5g of the diagonal\n", n, bits,
                         tolerance, bytes.size(), e);
            if (!choice.met || e < choice.mean_error || (e == choice.mean_error && bytes.size() < choice.bytes)) {
                choice.met = true;
                choice.resolution = n;
                choice.bits = bits;
                choice.code_tolerance = tolerance;
                choice.bytes = bytes.size();
                choice.mean_error = e;
            }
        }
        if (smallest_here > budget) break;
    }
    return choice;
}

int run_bake(const Args& args) {
    if (!args.has("output")) throw Error(Status::usage, "missing -o OUT.tlut|OUT.glb|OUT.gltf");
    const std::string out = args.get("output");
    const std::string out_format = file_extension(out);
    if (out_format != "tlut" && out_format != "glb" && out_format != "gltf")
        throw Error(Status::usage, "'" + out + "': the bake writes .tlut, .glb or .gltf");
    const bool gltf_out = out_format != "tlut";
    if (args.has("tlut") && !gltf_out) throw Error(Status::usage, "--tlut needs glTF output (-o OUT.glb or OUT.gltf)");
    if (args.has("draco") && !gltf_out) throw Error(Status::usage, "--draco needs glTF output (-o OUT.glb or OUT.gltf)");
    const std::string thickness = args.get("thickness", "exact");
    if (thickness != "voxel" && thickness != "exact")
        throw Error(Status::usage, "--thickness must be exact or voxel, not '" + thickness + "'");
    uint32_t bits = args.has("bits") ? parse_uint("bits", args.get("bits"), 8, 16) : 8;
    FixedLights lights;
    for (const std::string& d : args.all("light-dir")) lights.directions.push_back(parse_vec3("light-dir", d));
    if (args.has("light-cone")) {
        if (lights.directions.empty() && !args.has("scene-lights"))
            throw Error(Status::usage, "--light-cone needs --light-dir or --scene-lights");
        char tail = 0;
        if (std::sscanf(args.get("light-cone").c_str(), "%lf%c", &lights.cone_degrees, &tail) != 1 || !(lights.cone_degrees >= 0.0) ||
            !(lights.cone_degrees <= 90.0))
            throw Error(Status::usage, "--light-cone takes degrees from 0 to 90, not '" + args.get("light-cone") + "'");
    }
    if (bits != 8 && bits != 16) throw Error(Status::usage, "--bits must be 8 or 16");
    const std::string media = args.get("media", "separate");
    if (media != "separate" && media != "merged") throw Error(Status::usage, "--media must be separate or merged");
    const std::string codec_arg = args.get("codec", "prans32");
    if (codec_arg != "prans32" && codec_arg != "prans" && codec_arg != "raw")
        throw Error(Status::usage, "--codec must be prans32, prans or raw");
    const LutCodec codec = codec_arg == "raw" ? LutCodec::raw : codec_arg == "prans" ? LutCodec::prans : LutCodec::prans32;
    const uint32_t near = args.has("near-lossless") ? parse_uint("near-lossless", args.get("near-lossless"), 0, lut_max_code_error) : 0;
    if (near > 0 && codec == LutCodec::raw) throw Error(Status::usage, "--near-lossless needs --codec prans32 or prans");
    double code_tolerance = 0.5;
    if (args.has("code-tolerance")) {
        code_tolerance = parse_decimal("code-tolerance", args.get("code-tolerance"), 0.5, lut_max_code_tolerance);
        if (code_tolerance > 0.5 && codec == LutCodec::raw)
            throw Error(Status::usage, "--code-tolerance only shrinks prans32 or prans tables; --codec raw would store every byte");
        if (code_tolerance > 0.5 && near > 0)
            throw Error(Status::usage, "--code-tolerance and --near-lossless are two ways to trade accuracy for size: give one");
    }

    const std::string report_path = args.get("report", "");
    CellsJob job = cells_job_from(args);
    ChordsJob chords_job;
    chords_job.endpoints = endpoints_from(args);
    chords_job.merge_media = media == "merged";
    const auto threads = thread_limit_from(args);
    StageTimer timer(args);
    job.on_stage = [&](const char* name) {
        if (std::string(name) != "done") timer.stage(name);
    };
    timer.stage("load");
    const Scene scene = load_scene(args.positional[0]);
    nlohmann::ordered_json max_error_report, max_bytes_report;
    if (args.has("max-bytes")) {
        if (args.has("max-error")) throw Error(Status::usage, "--max-bytes and --max-error each choose the table: give one");
        if (args.has("bits")) throw Error(Status::usage, "--max-bytes chooses the bits: do not give --bits");
        if (near > 0) throw Error(Status::usage, "--max-bytes chooses a code tolerance; it does not take --near-lossless");
        if (!lights.directions.empty() || args.has("scene-lights"))
            throw Error(Status::usage, "--max-bytes measures whole tables; it does not take --light-dir or --scene-lights");
        // The budget is one table's: with several baked meshes, run_to_cells()
        // asks for --mesh.
        const uint64_t budget = parse_byte_budget(args.get("max-bytes"));
        const uint32_t largest = args.has("resolution") ? job.resolution : 256;
        // Tolerances only shrink prans tables; raw stores every byte.
        std::vector<double> tolerances{0.5};
        if (args.has("code-tolerance")) tolerances = {code_tolerance};
        else if (codec != LutCodec::raw) tolerances = {0.5, 1.0, 1.5, 2.5, 4.5, 8.5};
        timer.stage("max-bytes");
        const BytesChoice choice =
            choose_for_bytes(scene, job, chords_job, thickness == "exact", budget, largest, tolerances, codec);
        if (choice.tried.empty()) throw Error(Status::usage, "--max-bytes: --resolution must allow at least 8");
        if (!choice.met) {
            uint64_t smallest = UINT64_MAX;
            for (const auto& t : choice.tried) smallest = std::min(smallest, t["lut_bytes"].get<uint64_t>());
            throw Error(Status::invalid_input, "--max-bytes " + args.get("max-bytes") + ": no table fits; the smallest tried (N 8) has " +
                                                   std::to_string(smallest) + " bytes");
        }
        job.resolution = choice.resolution;
        bits = choice.bits;
        code_tolerance = choice.code_tolerance;
        max_bytes_report = {{"budget", budget},       {"met", true},           {"resolution", choice.resolution},
                            {"bits", choice.bits},     {"code_tolerance", choice.code_tolerance},
                            {"lut_bytes", choice.bytes}, {"mean_error", choice.mean_error}, {"unit", "of the diagonal"},
                            {"tried", choice.tried}};
    }
    if (args.has("max-error")) {
        if (args.has("bits")) throw Error(Status::usage, "--max-error chooses the bits: do not give --bits");
        const ErrorTarget target = parse_error_target(args.get("max-error"));
        // With --max-error, --resolution bounds the search (its cost).
        const uint32_t largest = args.has("resolution") ? job.resolution : 256;
        timer.stage("max-error");
        const ErrorChoice choice = choose_for_error(scene, job, chords_job, thickness == "exact", target, largest, code_tolerance);
        if (choice.resolution == 0) throw Error(Status::usage, "--max-error: --resolution must allow at least 16");
        job.resolution = choice.resolution;
        bits = choice.bits;
        if (!choice.met)
            std::fprintf(stderr, "lucent: warning: --max-error %s not reached: the best tried, N %u at %u bits, has %.5g %s\n",
                         args.get("max-error").c_str(), choice.resolution, choice.bits, choice.reached, target.unit_name());
        max_error_report = {{"target", target.value}, {"unit", target.unit_name()}, {"statistic", "mean"},
                            {"met", choice.met}, {"resolution", choice.resolution}, {"bits", choice.bits},
                            {"reached", choice.reached}, {"tried", choice.tried}};
    }
    // A .tlut holds one mesh's table; a glTF output gets one per baked mesh.
    std::vector<CellsResult> results;
    if (gltf_out) results = run_to_cells_per_mesh(scene, job);
    else results.push_back(run_to_cells(scene, job));

    std::vector<BakedTable> tables;
    nlohmann::ordered_json mesh_reports = nlohmann::ordered_json::array();
    for (const CellsResult& r : results) {
        // The format's limits, before the chords: lut_cells() throws past them.
        (void)lut_cells(r.cells, chords_job.endpoints);
        timer.stage("chords");
        ChordTable table;
        {
            ProgressBar bar(results.size() > 1 ? "chords (per mesh)" : "chords");
            chords_job.on_progress = [&](double f) { bar.update(f); };
            table = thickness == "exact" ? exact_chords(r.solid_ptrs, r.cells, chords_job)
                                         : voxel_chords(r.voxels, r.cells, chords_job);
        }
        const std::vector<std::string> names = channel_names(r, chords_job.merge_media);
        // --scene-lights: the scene's directional lights in this mesh's space,
        // once per instance (a vector maps through the inverse linear part).
        FixedLights mesh_lights = lights;
        if (args.has("scene-lights")) {
            if (scene.directional_lights.empty())
                throw Error(Status::usage, "--scene-lights: the input places no KHR_lights_punctual directional light");
            for (const Instance& inst : scene.instances) {
                if (inst.mesh != r.mesh) continue;
                const Mat4 inv = invert_affine(inst.world);
                for (const Vec3& w : scene.directional_lights) {
                    const Vec3 d{inv[0] * w[0] + inv[4] * w[1] + inv[8] * w[2], inv[1] * w[0] + inv[5] * w[1] + inv[9] * w[2],
                                 inv[2] * w[0] + inv[6] * w[1] + inv[10] * w[2]};
                    if (!(d[0] * d[0] + d[1] * d[1] + d[2] * d[2] > 0.0))
                        throw Error(Status::invalid_input, "--scene-lights: the transform of node " + std::to_string(inst.node) +
                                                               " is singular, so its lights have no direction in the mesh's space");
                    mesh_lights.directions.push_back(d);
                }
            }
            if (mesh_lights.directions.size() == lights.directions.size())
                throw Error(Status::usage, "--scene-lights: mesh " + std::to_string(r.mesh) + " has no instance in the scene");
        }
        // With a code tolerance the pairs to keep come first: the dropped
        // ones are 0 when the codes are chosen, so the kept codes are
        // predicted from what the file holds. (Reduced after quantizing,
        // the kept codes would have been chosen to match codes that are
        // then zeroed.) The scale stays the whole table's, as without.
        std::optional<LightPairs> reduced_first;
        if (!mesh_lights.directions.empty() && code_tolerance > 0.5) {
            timer.stage("reduce");
            reduced_first = light_pairs(r, mesh_lights, chords_job.endpoints);
        }
        const LightPairs* kept_pairs = reduced_first ? &*reduced_first : nullptr;
        timer.stage("lut");
        LutContent lut = make_lut(r.cells, chords_job.endpoints, std::move(table), bits, names, code_tolerance,
                                  reduced_first ? &reduced_first->kept : nullptr);
        // The stored table's error against the reference, on the full table
        // (a reduced table's zeroed pairs are not errors), or on the kept
        // pairs alone when the table was reduced before its codes were chosen.
        nlohmann::ordered_json accuracy;
        // With a report and --near-lossless, the full table is encoded here
        // and decoded, so that the accuracy is the decoder's codes' (and the
        // bytes serve again below).
        std::vector<uint8_t> full_bytes;
        if (!report_path.empty()) {
            if (near > 0) {
                full_bytes = encode_lut(lut, codec, near);
                Lut decoded;
                if (lut_load(full_bytes.data(), full_bytes.size(), decoded) != LutResult::ok)
                    throw Error(Status::runtime, "the near-lossless table does not decode");
                accuracy = accuracy_sample(r, chords_job.endpoints, chords_job.merge_media, lut,
                                           [&](size_t c, uint32_t i, uint32_t j) { return decoded.code(i, j, uint32_t(c)); },
                                           double(near) + 0.5, kept_pairs);
            } else {
                accuracy = accuracy_sample(
                    r, chords_job.endpoints, chords_job.merge_media, lut,
                    [&](size_t c, uint32_t i, uint32_t j) {
                        const uint64_t k = packed_index(i, j);
                        return lut.bits == 8 ? uint32_t(lut.channels[c].codes8[k]) : uint32_t(lut.channels[c].codes16[k]);
                    },
                    code_tolerance, kept_pairs);
            }
        }
        nlohmann::ordered_json reduction;
        if (!mesh_lights.directions.empty() && codec == LutCodec::raw)
            std::fprintf(stderr, "lucent: warning: a reduced table only shrinks with the prans codec; --codec raw keeps every byte\n");
        if (!mesh_lights.directions.empty()) {
            if (!reduced_first) timer.stage("reduce");
            LightReduction red;
            nlohmann::ordered_json full_file_bytes;  // null when reduced before the codes were chosen
            if (reduced_first) {
                red = reduced_first->stats;
                lut.lights = recorded_lights(mesh_lights);
            } else {
                // The full table's size, for the report only (an extra encode).
                if (!report_path.empty() && full_bytes.empty()) full_bytes = encode_lut(lut, codec, near);
                if (!report_path.empty()) full_file_bytes = full_bytes.size();
                red = reduce_to_lights(r, mesh_lights, lut);
            }
            reduction = {{"light_directions", mesh_lights.directions.size()}, {"cone_degrees", mesh_lights.cone_degrees},
                         {"directions_sampled", red.directions}, {"pairs", red.pairs}, {"pairs_kept", red.pairs_kept},
                         {"full_file_bytes", full_file_bytes}};
            std::printf("%s: reduced to %zu light direction(s) (%zu sampled): %llu of %llu pairs kept (%.2f%%)\n", out.c_str(),
                        mesh_lights.directions.size(), red.directions, static_cast<unsigned long long>(red.pairs_kept),
                        static_cast<unsigned long long>(red.pairs), red.pairs ? 100.0 * double(red.pairs_kept) / double(red.pairs) : 0.0);
            timer.stage("encode");
        }
        // Unreduced, the table encoded for the accuracy is the one to write.
        std::vector<uint8_t> bytes = !full_bytes.empty() && mesh_lights.directions.empty() ? std::move(full_bytes)
                                                                                            : encode_lut(lut, codec, near);
        const uint64_t values = packed_count(uint32_t(lut.cells.size())) * lut.channels.size();
        std::printf("%s: mesh %d, %zu cells, %zu channel(s), %u bits, LUT %llu bytes (%.3f bits per value)\n", out.c_str(),
                    r.mesh, lut.cells.size(), lut.channels.size(), bits, static_cast<unsigned long long>(bytes.size()),
                    8.0 * double(bytes.size()) / double(values));
        if (!report_path.empty()) {
            timer.stage("accuracy");
            nlohmann::ordered_json j;
            j["mesh"] = r.mesh;
            nlohmann::ordered_json media_list = nlohmann::ordered_json::array();
            for (const Solid& sld : r.solids) media_list.push_back({{"name", sld.name}, {"triangles", sld.triangles.size()}});
            j["media"] = media_list;
            const Grid& g = r.cells.grid;
            j["grid"] = {{"resolution", job.resolution},
                         {"dims", {g.dims[0], g.dims[1], g.dims[2]}},
                         {"origin", {g.origin[0], g.origin[1], g.origin[2]}},
                         {"voxel_size", g.voxel_size}};
            j["cells"] = lut.cells.size();
            nlohmann::ordered_json channels = nlohmann::ordered_json::array();
            for (const LutChannel& ch : lut.channels) channels.push_back({{"name", ch.name}, {"scale", ch.scale}});
            j["channels"] = channels;
            j["lut"] = {{"values", values},
                        {"raw_bytes", values * (bits / 8)},
                        {"file_bytes", bytes.size()},
                        {"bits_per_value", 8.0 * double(bytes.size()) / double(values)}};
            if (!reduction.is_null()) {
                reduction["file_bytes"] = bytes.size();
                j["reduced_for_lights"] = reduction;
            }
            j["accuracy"] = {{"reference", "CGAL reference engine (ReferenceChordTracer), closed-solid thickness"},
                             {"channels", accuracy}};
            mesh_reports.push_back(j);
        }
        if (gltf_out) tables.push_back(baked_table(scene, r, chords_job.merge_media, std::move(bytes)));
        else write_file_bytes(out, bytes);
    }
    std::vector<std::string> warnings;
    if (gltf_out) {
        timer.stage("write");
        GltfBakeOptions options;
        options.tlut_sidecar = args.get("tlut", "");
        options.draco = args.has("draco");
        warnings = write_baked_gltf(scene, tables, out, options);
    }
    for (const std::string& w : warnings) std::fprintf(stderr, "lucent: warning: %s\n", w.c_str());
    timer.stage("done");
    if (!report_path.empty()) {
        nlohmann::ordered_json j;
        j["lucent"] = LUCENT_VERSION_STRING;
        j["input"] = args.positional[0];
        j["output"] = out;
        j["output_bytes"] = std::filesystem::file_size(out);
        size_t primitives = 0;
        for (const Mesh& m : scene.meshes) primitives += m.primitives.size();
        j["input_summary"] = {{"format", scene.format},
                              {"meshes", scene.meshes.size()},
                              {"primitives", primitives},
                              {"instances", scene.instances.size()},
                              {"materials", scene.materials.size()},
                              {"vertices", scene.vertex_count()},
                              {"triangles", scene.triangle_count()}};
        if (args.has("tlut")) j["tlut"] = args.get("tlut");
        j["warnings"] = warnings;
        j["thickness"] = thickness;
        j["endpoints"] = chords_job.endpoints == Endpoints::surface ? "surface" : "center";
        j["cell_points"] = job.cell_points == CellPoints::vertex ? "vertex" : "nearest";
        j["media_mode"] = media;
        j["bits"] = bits;
        j["codec"] = codec_arg;
        j["near_lossless"] = near;
        j["code_tolerance"] = code_tolerance;
        if (!max_error_report.is_null()) j["max_error"] = max_error_report;
        if (!max_bytes_report.is_null()) j["max_bytes"] = max_bytes_report;
        // One mesh: its fields at the top. Several: one entry each in "tables".
        if (mesh_reports.size() == 1) {
            for (auto it = mesh_reports[0].begin(); it != mesh_reports[0].end(); ++it) j[it.key()] = it.value();
        } else {
            j["tables"] = mesh_reports;
        }
        nlohmann::ordered_json stages = nlohmann::ordered_json::array();
        double total = 0.0;
        for (const StageTimer::Record& rec : timer.records()) {
            stages.push_back({{"name", rec.name}, {"seconds", rec.seconds}, {"peak_rss_mib", rec.peak_rss_mib}});
            total += rec.seconds;
        }
        j["stages"] = stages;
        j["seconds"] = total;
        j["peak_rss_mib"] = peak_rss_mib();
        j["threads"] = args.has("threads") ? args.get("threads") : "all";
        const std::string dump = j.dump(2) + "\n";
        write_file_bytes(report_path, std::vector<uint8_t>(dump.begin(), dump.end()));
    }
    return 0;
}

}  // namespace

const Command bake_command = {
    "bake",
    "bake the thickness table of every cell pair into a .tlut or a baked glTF",
    "IN -o OUT.tlut|OUT.glb|OUT.gltf [--tlut FILE] [--draco] [--resolution N] [--bits 8|16] [--endpoints surface|center]\n"
    "       [--thickness exact|voxel] [--threads K] [-r REPORT.json]",
    "Runs check, grid and cells as 'lucent cells' does, then the thickness of\n"
    "the chord between every pair of cells, per medium, and writes the table\n"
    "as format/SPEC.md describes. The exact engine (default) intersects each\n"
    "chord with the triangles; the voxel engine counts inside voxels along it\n"
    "(the paper's method). The output is the same for any thread count.\n"
    "With -o OUT.glb or OUT.gltf the input is written again with the table\n"
    "embedded (EXT_mesh_thickness_lut, schemas/) and each baked primitive's\n"
    "per-vertex cell IDs (_FEATURE_ID_n through EXT_mesh_features); the rest\n"
    "of a glTF input is kept as it is. A glTF output bakes every mesh with\n"
    "baked media (one table each) unless --mesh names one; a .tlut holds one.",
    {
        {"output", 'o', "OUT", "the .tlut, .glb or .gltf to write (replaced only once complete)"},
        {"tlut", 0, "FILE.tlut", "with glTF output: write the table as this sidecar (in the output's folder), not embedded"},
        {"draco", 0, "", "with glTF output: compress the baked primitives (KHR_draco_mesh_compression; cell IDs lossless)"},
        {"resolution", 0, "N", "voxels along the longest axis (default 64, 4..512)"},
        {"bits", 0, "B", "code bits: 8 (default) or 16"},
        {"endpoints", 0, "MODE", "chord endpoints: surface (default) or center (the paper's)"},
        {"thickness", 0, "MODE", "exact (default: against the triangles) or voxel (the paper's voxel counting)"},
        {"report", 'r', "REPORT.json", "write a report: grid, cells, stage times and peak RSS, LUT bytes, accuracy"},
        {"media", 0, "MODE", "separate (one channel per medium, default) or merged (one channel)"},
        {"codec", 0, "NAME", "prans32 (default: lossless, 32 rANS states), prans (8 states, for readers that predate codec 2) or raw"},
        {"near-lossless", 0, "E", "prans32/prans within E codes of the quantized table (0..15, default 0: lossless)"},
        {"code-tolerance", 0, "T", "each code within T code steps of the exact thickness, the one the codec predicts (0.5..255, default 0.5: the nearest code); smaller files that decode at lossless speed"},
        {"max-error", 0, "E", "choose resolution and bits: the smallest whose mean error (DESIGN.md's metric) is at most E, in voxels (0.5), diagonal fraction (0.002d) or transmittance (0.01t); --resolution is then the largest tried (default 256)"},
        {"max-bytes", 0, "B", "choose resolution, bits and code tolerance: the most accurate table (DESIGN.md's mean error as a fraction of the diagonal) whose encoded LUT is at most B bytes (1094000, 1.094M, 512k); --resolution is then the largest tried (default 256), --code-tolerance fixes the tolerance"},
        {"light-dir", 0, "X,Y,Z", "lights fixed relative to the object, towards the light in mesh space (repeatable): keep only the pairs they use (a reduced table, much smaller; other lights read 0)", true},
        {"scene-lights", 0, "", "like --light-dir, for each KHR_lights_punctual directional light the input places (per instance of the mesh)"},
        {"light-cone", 0, "DEG", "with --light-dir or --scene-lights: each light may move within this half-angle (0..90, default 0)"},
        {"material", 'm', "NAME", "bake this material (repeatable); default: the translucent ones", true},
        {"mesh", 0, "INDEX", "the mesh to bake when several have baked media"},
        {"cell-points", 0, "MODE", "surface endpoints: vertex (default: a mesh vertex in the cell when there is one, best for per-vertex shading) or nearest (the surface point nearest the voxel centre, best for per-fragment)"},
        {"no-self-intersections", 0, "", "skip the self-intersection test of the check (unchecked input)"},
        {"threads", 'j', "K", "worker threads (default: all cores; the output is the same for any K)"},
        {"verbose", 'v', "", "report each stage's time on stderr (default when stderr is a terminal)"},
    },
    1, 1, run_bake};

}  // namespace lucent::cli
