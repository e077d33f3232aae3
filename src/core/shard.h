#pragma once
// One shard of a frame set: shard I of N (1-based on the command line) owns
// the frames k with k mod N = I-1. Render and eval split a run the same way,
// so a Slurm array task I renders and evaluates the same frames, and every
// frame keeps its index (and with it its Rng::Derive stream) whatever the split.

#include <string>
#include <string_view>
#include <vector>

namespace rbpsim {

struct Shard {
  int index = 0;  ///< 0-based
  int count = 1;

  bool Owns(int frame) const { return frame % count == index; }
  /// The frames of [0, total) this shard owns, ascending.
  std::vector<int> Frames(int total) const;
  /// "I/N", 1-based as on the command line.
  std::string ToString() const;
  /// Throws InputError unless 0 <= index < count.
  void Check() const;
};

/// Parses "I/N" with 1 <= I <= N; throws InputError quoting `text` otherwise.
Shard ParseShard(std::string_view text);

}  // namespace rbpsim
