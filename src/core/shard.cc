#include "core/shard.h"

#include <fmt/format.h>

#include <cstdio>

#include "core/error.h"

namespace rbpsim {

std::vector<int> Shard::Frames(int total) const {
  std::vector<int> frames;
  for (int k = index; k < total; k += count) frames.push_back(k);
  return frames;
}

std::string Shard::ToString() const { return fmt::format("{}/{}", index + 1, count); }

void Shard::Check() const {
  if (count < 1 || index < 0 || index >= count)
    ThrowInputError("bad shard {}/{} (expected I/N with 1 <= I <= N)", index + 1, count);
}

Shard ParseShard(std::string_view text) {
  const std::string s(text);
  int i = 0, n = 0;
  char slash = 0, extra = 0;
  if (std::sscanf(s.c_str(), "%d%c%d%c", &i, &slash, &n, &extra) != 3 || slash != '/' || n < 1 ||
      i < 1 || i > n)
    ThrowInputError("shard \"{}\": expected I/N with 1 <= I <= N", s);
  return {i - 1, n};
}

}  // namespace rbpsim
