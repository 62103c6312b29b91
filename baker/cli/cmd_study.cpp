// lucent study: the speed/accuracy trade of the bake's knobs, measured.
#include "args.hpp"
#include "common.hpp"

#include "lucent/baker/accuracy.hpp"
#include "lucent/baker/chords.hpp"
#include "lucent/baker/error.hpp"
#include "lucent/baker/load.hpp"
#include "lucent/baker/lut.hpp"
#include "lucent/baker/pipeline.hpp"
#include "lucent/baker/plot.hpp"
#include "lucent/baker/render.hpp"
#include "lucent/lut.hpp"
#include "lucent/version.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <sys/stat.h>

namespace lucent::cli {
namespace {

std::vector<std::string> split_list(const std::string& name, const std::string& value, const std::vector<std::string>& allowed) {
    std::vector<std::string> out;
    std::stringstream in(value);
    for (std::string item; std::getline(in, item, ',');) {
        if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), item) == allowed.end())
            throw Error(Status::usage, "--" + name + ": '" + item + "' is not one of the allowed values");
        out.push_back(item);
    }
    if (out.empty()) throw Error(Status::usage, "--" + name + " needs at least one value");
    return out;
}

double seconds_since(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

nlohmann::ordered_json stats_json(const ErrorStats& s) { return {{"mean", s.mean}, {"p95", s.p95}, {"max", s.max}}; }

// The study's two charts: mean thickness error (fraction of the diagonal,
// comparable across resolutions) against LUT bytes and against bake time.
// One curve per mode (thickness x endpoints x bits, 16 bits dashed) along
// resolution; the paper's configuration ringed; translucent shadow maps'
// error, which has no table, as a reference line (median over the rows).
void write_study_plots(const nlohmann::ordered_json& study, const std::string& dir) {
    // JSON writes NaN as null: such a point is skipped, not an error.
    auto number = [](const nlohmann::ordered_json& v) { return v.is_number() ? v.get<double>() : std::nan(""); };
    struct Mode {
        const char* thickness;
        const char* endpoints;
        Rgb colour;
    };
    const Mode modes[] = {{"exact", "surface", {0.10f, 0.35f, 0.80f}},
                          {"exact", "center", {0.10f, 0.60f, 0.30f}},
                          {"voxel", "surface", {0.85f, 0.50f, 0.05f}},
                          {"voxel", "center", {0.80f, 0.10f, 0.15f}}};
    const nlohmann::ordered_json& rows = study.at("rows");
    std::string input = study.value("input", std::string());
    input = input.substr(input.find_last_of('/') + 1);
    // Rows from --code-tolerances above 0.5 (a study.json without the field
    // has none) get curves of their own, lighter than their mode's.
    auto tolerance_of = [](const nlohmann::ordered_json& row) {
        return row.contains("code_tolerance") && row.at("code_tolerance").is_number() ? row.at("code_tolerance").get<double>() : 0.5;
    };
    // Rows from --media merged get curves of their own too, darker than
    // their mode's (a study.json without the field has separate media only).
    auto merged_of = [](const nlohmann::ordered_json& row) { return row.value("media", std::string("separate")) == "merged"; };
    std::vector<double> tolerances{0.5};
    for (const auto& row : rows)
        if (std::find(tolerances.begin(), tolerances.end(), tolerance_of(row)) == tolerances.end()) tolerances.push_back(tolerance_of(row));
    std::sort(tolerances.begin() + 1, tolerances.end());
    for (const char* x_axis : {"bytes", "time"}) {
        Chart chart;
        const bool bytes = std::string(x_axis) == "bytes";
        chart.title = input + ": thickness error against " + (bytes ? "LUT bytes" : "bake time");
        chart.x_label = bytes ? "encoded LUT bytes" : "bake seconds (cells + chords + LUT)";
        chart.y_label = "mean abs error / bbox diagonal";
        std::vector<double> tsm;
        for (const Mode& mode : modes)
            for (uint32_t bits : {8u, 16u})
            for (const bool merged : {false, true})
            for (size_t k = 0; k < tolerances.size(); ++k) {
                const double tolerance = tolerances[k];
                ChartSeries s;
                s.name = std::string(mode.thickness) + " " + mode.endpoints + " " + std::to_string(bits) + "-bit";
                const bool paper = std::string(mode.thickness) == "voxel" && std::string(mode.endpoints) == "center" && bits == 8 &&
                                   k == 0 && !merged;
                const bool lucent_default = std::string(mode.thickness) == "exact" && std::string(mode.endpoints) == "surface" &&
                                            bits == 8 && k == 0 && !merged;
                if (paper) s.name += " (paper)";
                if (lucent_default) s.name += " (default)";
                char tolerance_text[40];
                std::snprintf(tolerance_text, sizeof tolerance_text, ", tolerance %g", tolerance);
                if (k > 0) s.name += tolerance_text;
                if (merged) s.name += ", merged";
                // Lighter towards white, the more the tolerance; merged
                // media halfway to black.
                const float lighten = k == 0 ? 0.0f : std::min(0.75f, 0.2f + 0.15f * float(k));
                for (size_t c = 0; c < 3; ++c) {
                    s.colour[c] = mode.colour[c] + (1.0f - mode.colour[c]) * lighten;
                    if (merged) s.colour[c] *= 0.5f;
                }
                s.dashed = bits == 16;
                for (const auto& row : rows) {
                    if (row.at("thickness") != mode.thickness || row.at("endpoints") != mode.endpoints || row.at("bits") != bits ||
                        tolerance_of(row) != tolerance || merged_of(row) != merged)
                        continue;
                    const ChartPoint p{number(bytes ? row.at("lut_bytes") : row.at("bake_seconds")),
                                       number(row.at("lut").at("diagonal").at("mean"))};
                    s.points.push_back(p);
                    const double t = number(row.at("tsm").at("diagonal").at("mean"));
                    if (std::isfinite(t)) tsm.push_back(t);
                    if (paper) chart.marks.push_back({"N=" + std::to_string(row.at("resolution").get<uint32_t>()), p});
                }
                if (!s.points.empty()) chart.series.push_back(std::move(s));
            }
        if (!tsm.empty()) {
            std::nth_element(tsm.begin(), tsm.begin() + tsm.size() / 2, tsm.end());
            chart.lines.push_back({"TSM (no table)", tsm[tsm.size() / 2], {0.35f, 0.35f, 0.35f}});
        }
        write_image(draw_chart(chart), dir + "/error-vs-" + x_axis + ".png");
    }
}

int run_study(const Args& args) {
    const std::string dir = args.get("out", "study");
    if (args.has("plot-from")) {  // redraw the charts of an earlier study
        const std::vector<uint8_t> bytes = read_file_bytes(args.get("plot-from"), uint64_t(1) << 30);
        nlohmann::ordered_json study;
        try {
            study = nlohmann::ordered_json::parse(bytes.begin(), bytes.end());
            if (::mkdir(dir.c_str(), 0777) != 0 && errno != EEXIST) throw Error(Status::io, "cannot create '" + dir + "'");
            write_study_plots(study, dir);
        } catch (const nlohmann::json::exception& e) {
            throw Error(Status::invalid_input, "'" + args.get("plot-from") + "' is not a study.json: " + e.what());
        }
        std::printf("wrote %s/error-vs-bytes.png and %s/error-vs-time.png\n", dir.c_str(), dir.c_str());
        return 0;
    }
    if (args.positional.empty()) throw Error(Status::usage, "study needs an input file (or --plot-from study.json)");
    std::vector<uint32_t> resolutions;
    for (const std::string& r : split_list("resolutions", args.get("resolutions", "16,24,32,48,64,96,128"), {}))
        resolutions.push_back(parse_uint("resolutions", r, 4, max_resolution));
    const auto bits_list = split_list("bits", args.get("bits", "8,16"), {"8", "16"});
    const auto endpoints_list = split_list("endpoints", args.get("endpoints", "surface,center"), {"surface", "center"});
    const auto thickness_list = split_list("thickness", args.get("thickness", "exact,voxel"), {"exact", "voxel"});
    const auto media_list = split_list("media", args.get("media", "separate"), {"separate", "merged"});
    std::vector<double> tolerance_list;
    for (const std::string& t : split_list("code-tolerances", args.get("code-tolerances", "0.5"), {}))
        tolerance_list.push_back(parse_decimal("code-tolerances", t, 0.5, lut_max_code_tolerance));
    AccuracyJob accuracy_job;
    accuracy_job.light_directions = args.has("lights") ? parse_uint("lights", args.get("lights"), 1, 4096) : 16;
    const auto threads = thread_limit_from(args);
    if (::mkdir(dir.c_str(), 0777) != 0 && errno != EEXIST) throw Error(Status::io, "cannot create '" + dir + "'");

    const Scene scene = load_scene(args.positional[0]);
    CellsJob job = cells_job_from(args);
    nlohmann::ordered_json rows = nlohmann::ordered_json::array(), skipped = nlohmann::ordered_json::array();
    std::string csv =
        "resolution,cells,thickness,endpoints,bits,paper_config,bake_seconds,peak_rss_mib,lut_bytes,bits_per_value,"
        "lut_mean_voxels,lut_p95_voxels,lut_max_voxels,lut_mean_diagonal,lut_max_diagonal,lut_mean_transmittance,"
        "lut_max_transmittance,tsm_mean_voxels,tsm_p95_voxels,tsm_max_voxels,tsm_mean_diagonal,tsm_mean_transmittance,"
        "tsm_max_transmittance,samples,code_tolerance,media\n";
    // Written after every configuration (and the charts after every
    // resolution), so that a study stopped part-way keeps what it measured.
    auto save = [&](bool charts = true) {
        nlohmann::ordered_json j;
        j["lucent"] = LUCENT_VERSION_STRING;
        j["input"] = args.positional[0];
        j["light_directions"] = accuracy_job.light_directions;
        j["cell_points"] = job.cell_points == CellPoints::vertex ? "vertex" : "nearest";
        j["metric"] = "../shared/DESIGN.md section 4: back-lit vertices, entry by ray cast, exact thickness against the triangles";
        j["rows"] = rows;
        j["skipped"] = skipped;
        const std::string json_text = j.dump(1) + "\n";
        write_file_bytes(dir + "/study.json", std::vector<uint8_t>(json_text.begin(), json_text.end()));
        write_file_bytes(dir + "/study.csv", std::vector<uint8_t>(csv.begin(), csv.end()));
        if (charts) write_study_plots(j, dir);
    };
    for (uint32_t n : resolutions) {
        job.resolution = n;
        auto t0 = std::chrono::steady_clock::now();
        const CellsResult r = run_to_cells(scene, job);
        const double cells_seconds = seconds_since(t0);
        // Past the format's limits (more than 65535 cells) or the chord
        // table's memory cap, this resolution is skipped, not the study.
        try {
            (void)lut_cells(r.cells, Endpoints::surface);
            const uint64_t table_bytes = packed_count(r.cells.cells.size()) * 4 * std::max<size_t>(1, r.solids.size());
            if (table_bytes > (uint64_t(8) << 30))
                throw Error(Status::unsupported, "its float table would take " + std::to_string(table_bytes >> 20) + " MiB (limit 8 GiB)");
        } catch (const Error& e) {
            std::fprintf(stderr, "lucent: warning: resolution %u skipped: %s\n", n, e.what());
            skipped.push_back({{"resolution", n}, {"cells", r.cells.cells.size()}, {"reason", e.what()}});
            continue;
        }
        for (const std::string& media : media_list) {
            // One medium: merging changes nothing, so its rows would repeat.
            if (media == "merged" && r.solids.size() < 2 && std::find(media_list.begin(), media_list.end(), "separate") != media_list.end()) {
                std::fprintf(stderr, "lucent: note: resolution %u: one medium, so merged media are the separate rows\n", n);
                continue;
            }
            const bool merged = media == "merged";
            const std::vector<std::string> names = channel_names(r, merged);
            accuracy_job.sigma = media_sigma(scene, r, merged);
            for (const std::string& thickness : thickness_list)
                for (const std::string& ep_name : endpoints_list) {
                    ChordsJob cj;
                    cj.endpoints = ep_name == "surface" ? Endpoints::surface : Endpoints::centre;
                    cj.merge_media = merged;
                    t0 = std::chrono::steady_clock::now();
                    const ChordTable table = thickness == "exact" ? exact_chords(r.solid_ptrs, r.cells, cj) : voxel_chords(r.voxels, r.cells, cj);
                    const double chords_seconds = seconds_since(t0);
                    for (const std::string& bits_name : bits_list)
                    for (const double tolerance : tolerance_list) {
                        const uint32_t bits = bits_name == "8" ? 8 : 16;
                        t0 = std::chrono::steady_clock::now();
                        const std::vector<uint8_t> bytes = encode_lut(make_lut(r.cells, cj.endpoints, table, bits, names, tolerance));
                        const double lut_seconds = seconds_since(t0);
                        Lut lut;
                        if (lut_load(bytes.data(), bytes.size(), lut) != LutResult::ok) throw Error(Status::runtime, "a studied table does not decode");
                        const AccuracyReport a = measure_accuracy(r, lut, accuracy_job);
                        const double seconds = cells_seconds + chords_seconds + lut_seconds;
                        const uint64_t values = packed_count(lut.cell_count()) * lut.channel_count();
                        const bool paper = thickness == "voxel" && ep_name == "center" && bits == 8 && tolerance == 0.5 && !merged;
                        nlohmann::ordered_json row = {
                            {"resolution", n}, {"cells", lut.cell_count()}, {"thickness", thickness}, {"endpoints", ep_name},
                            {"bits", bits}, {"code_tolerance", tolerance}, {"media", media}, {"paper_config", paper}, {"bake_seconds", seconds}, {"peak_rss_mib", peak_rss_mib()},
                            {"lut_bytes", bytes.size()}, {"bits_per_value", 8.0 * double(bytes.size()) / double(values)},
                            {"samples", a.samples},
                            {"lut", {{"voxels", stats_json(a.lut.voxels)}, {"diagonal", stats_json(a.lut.diagonal)},
                                     {"transmittance", stats_json(a.lut.transmittance)}}},
                            {"tsm", {{"voxels", stats_json(a.tsm.voxels)}, {"diagonal", stats_json(a.tsm.diagonal)},
                                     {"transmittance", stats_json(a.tsm.transmittance)}}}};
                        rows.push_back(row);
                        char line[1024];
                        std::snprintf(line, sizeof line,
                                      "%u,%u,%s,%s,%u,%d,%.4f,%.1f,%zu,%.4f,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%zu,%g,%s\n",
                                      n, lut.cell_count(), thickness.c_str(), ep_name.c_str(), bits, paper ? 1 : 0, seconds, peak_rss_mib(),
                                      bytes.size(), 8.0 * double(bytes.size()) / double(values), a.lut.voxels.mean, a.lut.voxels.p95,
                                      a.lut.voxels.max, a.lut.diagonal.mean, a.lut.diagonal.max, a.lut.transmittance.mean,
                                      a.lut.transmittance.max, a.tsm.voxels.mean, a.tsm.voxels.p95, a.tsm.voxels.max, a.tsm.diagonal.mean,
                                      a.tsm.transmittance.mean, a.tsm.transmittance.max, a.samples, tolerance, media.c_str());
                        csv += line;
                        save(false);
                        char tolerance_text[32] = "";
                        if (tolerance != 0.5) std::snprintf(tolerance_text, sizeof tolerance_text, " tolerance %g", tolerance);
                        std::printf("N %3u %-5s %-7s %2u bits%s%s: %8.2f s, %10zu bytes, lut error mean %.4f max %.4f voxels (tsm %.4f)%s\n",
                                    n, thickness.c_str(), ep_name.c_str(), bits, tolerance_text, merged ? " merged" : "", seconds,
                                    bytes.size(), a.lut.voxels.mean,
                                    a.lut.voxels.max, a.tsm.voxels.mean, paper ? "  [paper]" : "");
                        std::fflush(stdout);
                    }
                }
        }
        save();  // the charts so far
    }
    save();
    std::printf("wrote %s/study.csv, study.json, error-vs-bytes.png and error-vs-time.png (%zu configurations)\n", dir.c_str(),
                rows.size());
    return 0;
}

}  // namespace

const Command study_command = {
    "study",
    "measure the speed/accuracy trade of resolution, bits, endpoints and thickness",
    "IN [--out DIR] [--resolutions 16,24,...] [--bits 8,16] [--endpoints surface,center]\n"
    "       [--thickness exact,voxel] [--code-tolerances 0.5,...] [--media separate,merged] [--lights N]\n"
    "       lucent study --plot-from STUDY.json [--out DIR]",
    "Bakes IN for every combination of the knobs and measures each table by the\n"
    "error metric of ../shared/DESIGN.md section 4: over N light directions and\n"
    "every back-lit vertex, the table's thickness between the cells of the\n"
    "entry point and the vertex against the exact thickness, in voxels, as a\n"
    "fraction of the bounding-box diagonal and in transmittance (sigma from\n"
    "KHR_materials_volume); translucent shadow maps on the same samples. Writes\n"
    "DIR/study.csv and DIR/study.json with bake time, peak RSS and LUT bytes,\n"
    "and two charts: DIR/error-vs-bytes.png and DIR/error-vs-time.png (mean\n"
    "error as a fraction of the diagonal; one curve per mode along resolution;\n"
    "the paper's configuration, voxel/center/8 bits, ringed; translucent\n"
    "shadow maps as a reference line). The files are rewritten after every\n"
    "configuration, so a study stopped part-way keeps what it measured.\n"
    "--plot-from redraws the charts of an earlier study.json without baking.",
    {
        {"out", 'o', "DIR", "output folder (default: study)"},
        {"resolutions", 0, "LIST", "voxels along the longest axis (default 16,24,32,48,64,96,128; the largest take longest, and those past 65535 cells or an 8 GiB float table are skipped with a warning)"},
        {"bits", 0, "LIST", "code bits (default 8,16)"},
        {"endpoints", 0, "LIST", "surface and/or center (default both)"},
        {"thickness", 0, "LIST", "exact and/or voxel (default both)"},
        {"code-tolerances", 0, "LIST", "code tolerances as in 'bake --code-tolerance' (default 0.5: the nearest code); each above 0.5 adds a curve to the charts"},
        {"media", 0, "LIST", "separate (one channel per medium, default) and/or merged (one channel for all, as 'bake --media merged'); merged adds a curve to the charts"},
        {"lights", 0, "N", "light directions of the metric (default 16)"},
        {"plot-from", 0, "STUDY.json", "only redraw the charts of an earlier study"},
        {"material", 'm', "NAME", "bake this material (repeatable); default: the translucent ones", true},
        {"mesh", 0, "INDEX", "the mesh to study when several have baked media"},
        {"cell-points", 0, "MODE", "surface endpoints: vertex (default: a mesh vertex in the cell when there is one, best for per-vertex shading) or nearest (the surface point nearest the voxel centre, best for per-fragment)"},
        {"no-self-intersections", 0, "", "skip the self-intersection test of the check (unchecked input)"},
        {"threads", 'j', "K", "worker threads (default: all cores)"},
    },
    0, 1, run_study};

}  // namespace lucent::cli
