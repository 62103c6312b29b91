// What both chord engines share: the table's allocation, with its memory
// check, and the parallel loop over its columns with progress reports.
#pragma once

#include "lucent/baker/chords.hpp"
#include "lucent/baker/error.hpp"
#include "lucent/packed.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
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

// Calls columns(j0, j1) for consecutive blocks [j0, j1) of `block` columns
// (at least 1; the last one shorter) covering every column j < m, in
// parallel. Column j
// holds the chords (i, j), i < j, so blocks are handed out one at a time
// (grain 1) for balance; job.on_progress hears the fraction of entries done.
template <class Columns>
void for_each_column_block(uint32_t m, uint32_t block, const ChordsJob& job, Columns&& columns) {
    block = std::max<uint32_t>(block, 1);
    const uint64_t entries = packed_count(m);
    const uint32_t blocks = m / block + (m % block != 0);
    // About one report every 64 columns.
    const uint32_t report_every = std::max<uint32_t>(1, 64 / block);
    std::atomic<uint64_t> done{0};
    tbb::parallel_for(tbb::blocked_range<uint32_t>(0, blocks, 1), [&](const tbb::blocked_range<uint32_t>& range) {
        for (uint32_t b = range.begin(); b != range.end(); ++b) {
            const uint32_t j0 = b * block, j1 = std::min(m, j0 + block);
            columns(j0, j1);
            if (job.on_progress) {
                const uint64_t size = packed_count(j1) - packed_count(j0);
                const uint64_t d = done.fetch_add(size) + size;
                if (b % report_every == 0) job.on_progress(double(d) / double(entries));
            }
        }
    });
    if (job.on_progress) job.on_progress(1.0);
}

// Calls column(j) for every column j < m, in parallel (blocks of one).
template <class Column>
void for_each_column(uint32_t m, const ChordsJob& job, Column&& column) {
    for_each_column_block(m, 1, job, [&](uint32_t j0, uint32_t) { column(j0); });
}

}  // namespace lucent::chords_detail
