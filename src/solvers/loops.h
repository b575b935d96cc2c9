// parallel_for_chunks that runs inline when the range is a single chunk: tiny
// problems (tests, thumbnails) then skip the thread team and its barrier, which
// cost more than the work on a loaded machine.
#pragma once

#include <cstdint>

#include "core/parallel.h"

namespace compdisp::solvers {

template <class Body>
void for_chunks(std::int64_t begin, std::int64_t end, std::int64_t grain, Body&& body) {
    if (end <= begin) return;
    if (end - begin <= grain || thread_count() <= 1) {
        body(begin, end);
        return;
    }
    parallel_for_chunks(begin, end, grain, body);
}

// Rows of `row_size` values: chunks of about `rows_per_chunk` rows, inline when
// the whole range holds fewer than ~64k values.
template <class Body>
void for_rows(std::int64_t rows, std::int64_t row_size, std::int64_t rows_per_chunk, Body&& body) {
    if (rows <= 0) return;
    if (rows * row_size < (1 << 16) || thread_count() <= 1) {
        body(std::int64_t(0), rows);
        return;
    }
    parallel_for_chunks(0, rows, rows_per_chunk, body);
}

}  // namespace compdisp::solvers
