// Parallel loops that run every iteration. Include only where TBB is linked.
#pragma once

#include <tbb/parallel_for.h>
#include <tbb/task_group.h>

namespace rbpsim {

// tbb::parallel_for in an isolated task group. By default a nested
// parallel_for joins its caller's task group, and when any task of that group
// throws (another frame's failed write in render's frame loop), TBB cancels
// the whole group: the nested loop then returns early and without an
// exception, some iterations never run, and the caller goes on with a partly
// filled result (a frame with stale pixels, written as if whole). In its own
// group a loop runs to the end unless one of its own iterations throws, in
// which case that exception comes out of ParallelFor, as with parallel_for.
template <typename Index, typename Function>
void ParallelFor(Index first, Index last, const Function& f) {
  tbb::task_group_context group(tbb::task_group_context::isolated);
  tbb::parallel_for(first, last, f, group);
}

template <typename Range, typename Body>
void ParallelFor(const Range& range, const Body& body) {
  tbb::task_group_context group(tbb::task_group_context::isolated);
  tbb::parallel_for(range, body, group);
}

}  // namespace rbpsim
