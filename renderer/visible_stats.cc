// Merging and reporting of the full pass's visible-pixel statistics.

#include "renderer/visible_stats.h"

namespace rbpsim::renderer {

void VisibleStats::Merge(const VisibleStats& o) {
  for (size_t k = 0; k < count.size(); ++k) {
    count[k] += o.count[k];
    x0[k] = std::min(x0[k], o.x0[k]);
    y0[k] = std::min(y0[k], o.y0[k]);
    x1[k] = std::max(x1[k], o.x1[k]);
    y1[k] = std::max(y1[k], o.y1[k]);
  }
  for (size_t i = 0; i < parts.size(); ++i) parts[i] += o.parts[i];
}

void VisibleStats::WriteTo(const RenderScene& scene, const std::vector<size_t>& part_offset,
                           std::vector<ObjectStats>* objects) const {
  const size_t num_objects = scene.objects.size();
  objects->resize(num_objects);
  for (size_t k = 0; k < num_objects; ++k) {
    ObjectStats& s = (*objects)[k];
    s.instance_id = scene.objects[k].instance_id;
    s.px_count_visib = count[k];
    if (s.px_count_visib > 0) {
      s.bbox_visib = {x0[k], y0[k], x1[k] - x0[k] + 1, y1[k] - y0[k] + 1};
    }
    s.part_px_visib.assign(parts.begin() + part_offset[k], parts.begin() + part_offset[k + 1]);
    s.part_px_all.assign(part_offset[k + 1] - part_offset[k], 0);
  }
}

}  // namespace rbpsim::renderer
