#pragma once
// Input checks shared by the BOP and NOCS-layout readers. Everything a reader
// later indexes with (image sizes, array lengths, ids) is checked here first,
// so a hostile or broken file is an InputError naming it (exit 2), never a
// read past a buffer.

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "core/camera.h"
#include "core/category.h"
#include "core/image.h"
#include "core/types.h"

namespace rbpsim::dataset {

/// A whole non-negative decimal integer (no sign, spaces or trailing text) that
/// fits an int; throws InputError "`what`: \"text\" is not ...".
int ParseIndex(std::string_view text, const std::string& what);

/// Throws InputError naming `path` unless the image is camera.width x
/// camera.height and (channels > 0) has that many channels.
template <typename T>
void CheckImageMatchesCamera(const Image<T>& image, const Camera& camera, int channels,
                             const std::string& path);

/// camera.Check() with the file named in the message.
void CheckCamera(const Camera& camera, const std::string& where);

/// A JSON array of exactly `n` finite numbers, as doubles; InputError otherwise.
std::vector<double> Numbers(const nlohmann::json& v, size_t n, const std::string& what);
Mat3d Mat3RowMajor(const nlohmann::json& v, const std::string& what);
Vec3d Vec3(const nlohmann::json& v, const std::string& what);
/// A box size: three finite numbers > 0.
Vec3d PositiveSize(const Vec3d& size, const std::string& what);

/// 0-based category id (0-5) to Category; InputError naming `what` otherwise.
Category CategoryAt(int id, const std::string& what);

}  // namespace rbpsim::dataset
