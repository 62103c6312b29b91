// What both chord engines share: the table's allocation, with its memory
// check, and the parallel loop over its columns with progress reports.
#pragma once

#include "lucent/baker/chords.hpp"
#include "lucent/baker/error.hpp"
#include "lucent/packed.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <string>
#include <vector>

namespace lucent::chords_detail {

// A zeroed table of m cells and `channels` channels of floats. Throws
// Error(Status::usage) when it would take more than max_bytes.
inline ChordTable new_table(uint32_t m, size_t channels, uint64_t max_bytes) {
    const uint64_t entries = packed_count(m);
    if (channels != 0 && entries > max_bytes / 4 / channels)
        throw Error(Status::usage, "the chord table of " + std::to_string(m) + " cells needs more than " +
                                       std::to_string(max_bytes >> 20) + " MiB");
    ChordTable table;
    table.cell_count = m;
    // One channel at a time: a temporary vector copied into each would
    // briefly hold the table once more.
    table.thickness.resize(channels);
    for (std::vector<float>& t : table.thickness) t.assign(entries, 0.0f);
    return table;
}

// Calls column(j) for every column j < m, in parallel. Column j holds the
// chords (i, j), i < j, so columns are handed out one at a time (grain 1)
// for balance; job.on_progress hears the fraction of entries done.
template <class Column>
void for_each_column(uint32_t m, const ChordsJob& job, Column&& column) {
    const uint64_t entries = packed_count(m);
    std::atomic<uint64_t> done{0};
    tbb::parallel_for(tbb::blocked_range<uint32_t>(0, m, 1), [&](const tbb::blocked_range<uint32_t>& range) {
        for (uint32_t j = range.begin(); j != range.end(); ++j) {
            column(j);
            if (job.on_progress) {
                const uint64_t d = done.fetch_add(j + 1) + j + 1;
                if (j % 64 == 0) job.on_progress(double(d) / double(entries));
            }
        }
    });
    if (job.on_progress) job.on_progress(1.0);
}

}  // namespace lucent::chords_detail
