#include "pose/sample_source.h"

#include <string>

#include "core/error.h"

namespace rbpsim::pose {

VectorSampleSource::VectorSampleSource(std::vector<TrainSample> samples)
    : samples_(std::move(samples)) {
  if (samples_.empty()) ThrowInputError("a sample list source needs at least one sample");
}

std::string VectorSampleSource::Describe() const {
  return fmt::format("{} fixed samples", samples_.size());
}

std::vector<TrainSample> VectorSampleSource::Next(int count) {
  std::vector<TrainSample> out;
  for (int i = 0; i < count; ++i)
    out.push_back(samples_[(cursor_++) % static_cast<int64_t>(samples_.size())]);
  return out;
}

std::string VectorSampleSource::State() const { return std::to_string(cursor_); }

void VectorSampleSource::Restore(const std::string& state) {
  try {
    size_t used = 0;
    const long long v = std::stoll(state, &used);
    if (used != state.size() || v < 0) throw std::invalid_argument(state);
    cursor_ = v;
  } catch (const std::exception&) {
    ThrowInputError("bad sample-source state \"{}\" (expected a non-negative integer)", state);
  }
}

}  // namespace rbpsim::pose
