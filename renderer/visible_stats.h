#pragma once
// Internal to rbpsim_renderer: the visible-pixel statistics of the full pass
// (ObjectStats' px_count_visib, bbox_visib, part_px_visib), gathered per TBB
// task from the shaded packets and merged. Integer sums, minima and maxima,
// so the result does not depend on the thread count.

#include <algorithm>
#include <cstdint>
#include <limits>
#include <vector>

#include "renderer/frame.h"
#include "renderer/render_scene.h"

namespace rbpsim::renderer {

// Per-task visible-pixel statistics, merged under a lock at the end of each
// task. Sums, minima and maxima do not depend on the merge order, so the
// result is the same whatever the thread count.
struct VisibleStats {
  std::vector<int64_t> count;
  std::vector<int> x0, y0, x1, y1;
  std::vector<int64_t> parts;  // flattened: part_offset[k] + label

  VisibleStats(size_t objects, size_t total_parts)
      : count(objects, 0),
        x0(objects, std::numeric_limits<int>::max()),
        y0(objects, std::numeric_limits<int>::max()),
        x1(objects, -1),
        y1(objects, -1),
        parts(total_parts, 0) {}
  void Add(int k, int u, int v) {
    ++count[k];
    x0[k] = std::min(x0[k], u);
    y0[k] = std::min(y0[k], v);
    x1[k] = std::max(x1[k], u);
    y1[k] = std::max(y1[k], v);
  }
  // n pixels whose bbox is [u0, u1] x [v0, v1] (a packet wholly on object k).
  void AddBox(int k, int n, int u0, int v0, int u1, int v1) {
    count[k] += n;
    x0[k] = std::min(x0[k], u0);
    y0[k] = std::min(y0[k], v0);
    x1[k] = std::max(x1[k], u1);
    y1[k] = std::max(y1[k], v1);
  }
  void Merge(const VisibleStats& o);
  // Fills, per object k of the scene, instance_id, px_count_visib,
  // bbox_visib and part_px_visib, and sizes part_px_all (zeros) for the
  // amodal pass. part_offset[k] is object k's first entry in `parts`.
  void WriteTo(const RenderScene& scene, const std::vector<size_t>& part_offset,
               std::vector<ObjectStats>* objects) const;
};

}  // namespace rbpsim::renderer
