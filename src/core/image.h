#pragma once
// A plain row-major image: pixel (u, v) = (column, row), channels interleaved.

#include <cstdint>
#include <vector>

#include "core/error.h"

namespace rbpsim {

template <typename T>
struct Image {
  int width = 0;
  int height = 0;
  int channels = 1;
  std::vector<T> data;  ///< size width * height * channels

  Image() = default;
  Image(int w, int h, int c = 1, T fill = T()) : width(w), height(h), channels(c) {
    RBPSIM_CHECK(w >= 0 && h >= 0 && c > 0);
    data.assign(static_cast<size_t>(w) * h * c, fill);
  }

  bool empty() const { return data.empty(); }
  size_t PixelCount() const { return static_cast<size_t>(width) * height; }
  size_t Index(int u, int v, int c = 0) const {
    return (static_cast<size_t>(v) * width + u) * channels + c;
  }
  T& at(int u, int v, int c = 0) { return data[Index(u, v, c)]; }
  const T& at(int u, int v, int c = 0) const { return data[Index(u, v, c)]; }
  bool Contains(int u, int v) const { return u >= 0 && v >= 0 && u < width && v < height; }
};

using DepthImage = Image<float>;     ///< z in metres, 0 = no measurement
using LabelImage = Image<uint16_t>;  ///< instance or category ids, 0 = background
using MaskImage = Image<uint8_t>;    ///< 0 / 1 (or 0 / 255 in files)

}  // namespace rbpsim
