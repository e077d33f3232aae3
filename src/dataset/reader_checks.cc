#include "dataset/reader_checks.h"

#include <charconv>
#include <cmath>

#include "core/error.h"

namespace rbpsim::dataset {

int ParseIndex(std::string_view text, const std::string& what) {
  int value = -1;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (text.empty() || text[0] == '-' || text[0] == '+' || ec != std::errc() || ptr != end)
    ThrowInputError("{}: \"{}\" is not a non-negative integer", what, text);
  return value;
}

template <typename T>
void CheckImageMatchesCamera(const Image<T>& image, const Camera& camera, int channels,
                             const std::string& path) {
  if (image.width != camera.width || image.height != camera.height)
    ThrowInputError("{}: image is {}x{}, the frame's camera is {}x{}", path, image.width,
                    image.height, camera.width, camera.height);
  if (channels > 0 && image.channels != channels)
    ThrowInputError("{}: expected {} channel(s), the PNG has {}", path, channels, image.channels);
}
template void CheckImageMatchesCamera(const Image<uint8_t>&, const Camera&, int,
                                      const std::string&);
template void CheckImageMatchesCamera(const Image<uint16_t>&, const Camera&, int,
                                      const std::string&);
template void CheckImageMatchesCamera(const Image<float>&, const Camera&, int, const std::string&);

void CheckCamera(const Camera& camera, const std::string& where) {
  try {
    camera.Check();
  } catch (const InputError& e) {
    ThrowInputError("{}: {}", where, e.what());
  }
}

std::vector<double> Numbers(const nlohmann::json& v, size_t n, const std::string& what) {
  if (!v.is_array() || v.size() != n) ThrowInputError("{}: expected {} numbers", what, n);
  std::vector<double> out;
  for (const nlohmann::json& x : v) {
    if (!x.is_number() || !std::isfinite(x.get<double>()))
      ThrowInputError("{}: expected {} finite numbers, got {}", what, n, v.dump());
    out.push_back(x.get<double>());
  }
  return out;
}

Mat3d Mat3RowMajor(const nlohmann::json& v, const std::string& what) {
  const std::vector<double> x = Numbers(v, 9, what);
  Mat3d m;
  for (int i = 0; i < 9; ++i) m(i / 3, i % 3) = x[i];
  return m;
}

Vec3d Vec3(const nlohmann::json& v, const std::string& what) {
  const std::vector<double> x = Numbers(v, 3, what);
  return {x[0], x[1], x[2]};
}

Vec3d PositiveSize(const Vec3d& size, const std::string& what) {
  if (!(size.allFinite() && size.minCoeff() > 0))
    ThrowInputError("{}: a box size must be three positive numbers, got [{}, {}, {}]", what,
                    size.x(), size.y(), size.z());
  return size;
}

Category CategoryAt(int id, const std::string& what) {
  if (id < 0 || id >= kNumCategories)
    ThrowInputError("{}: category id {} out of range (0-{})", what, id, kNumCategories - 1);
  return CategoryFromId(id);
}

}  // namespace rbpsim::dataset
