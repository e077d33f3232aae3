#include "dataset/bop_png.h"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/error.h"
#include "dataset/image_io.h"

namespace rbpsim::dataset {
namespace {

template <typename T>
std::string Encode(const Image<T>& image, int depth, int level) {
  RBPSIM_CHECK(image.channels == 1 || image.channels == 3);
  RBPSIM_CHECK(level >= 0 && level <= 9);
  cv::Mat mat(image.height, image.width, CV_MAKETYPE(depth, image.channels),
              const_cast<T*>(image.data.data()));
  cv::Mat bgr = mat;
  if (image.channels == 3) cv::cvtColor(mat, bgr, cv::COLOR_RGB2BGR);
  std::vector<uchar> buffer;
  const std::vector<int> params = {cv::IMWRITE_PNG_COMPRESSION, level};
  RBPSIM_CHECK(cv::imencode(".png", bgr, buffer, params));
  return std::string(buffer.begin(), buffer.end());
}

template <typename T>
Image<T> Decode(const std::string& bytes, int depth, const std::string& what) {
  CheckPngHeader(bytes, what);
  const cv::Mat raw(1, static_cast<int>(bytes.size()), CV_8U, const_cast<char*>(bytes.data()));
  cv::Mat mat;
  try {
    mat = cv::imdecode(raw, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    ThrowInputError("{}: not a readable PNG: {}", what, e.what());
  }
  if (mat.empty()) ThrowInputError("{}: not a readable PNG", what);
  if (mat.depth() != depth)
    ThrowInputError("{}: expected a {}-bit PNG", what, depth == CV_8U ? 8 : 16);
  if (mat.channels() == 4) cv::cvtColor(mat, mat, cv::COLOR_BGRA2BGR);
  if (mat.channels() == 3) cv::cvtColor(mat, mat, cv::COLOR_BGR2RGB);
  Image<T> image(mat.cols, mat.rows, mat.channels());
  for (int v = 0; v < mat.rows; ++v) {
    std::memcpy(&image.at(0, v), mat.ptr(v), sizeof(T) * mat.cols * mat.channels());
  }
  return image;
}

void PutU32(std::string* out, uint32_t x) {
  for (int shift = 24; shift >= 0; shift -= 8)
    out->push_back(static_cast<char>((x >> shift) & 0xff));
}

void PutChunk(std::string* out, const char type[4], const std::string& data) {
  PutU32(out, static_cast<uint32_t>(data.size()));
  const size_t start = out->size();
  out->append(type, 4);
  out->append(data);
  const uLong crc =
      crc32(0, reinterpret_cast<const Bytef*>(out->data() + start), out->size() - start);
  PutU32(out, static_cast<uint32_t>(crc));
}

// 8-bit greyscale PNG with filter type 0 on every row and zlib's run-length
// strategy: masks are long runs of 0 and 255, which RLE deflate captures at a
// fraction of the cost of libpng's adaptive filter search (the largest cost of
// BOP writing, measured with perf). Any PNG reader decodes it.
std::string EncodeGrayPng(const Image<uint8_t>& image, int level) {
  const int w = image.width, h = image.height;
  std::string raw(static_cast<size_t>(w + 1) * h, '\0');
  for (int v = 0; v < h; ++v) {
    std::memcpy(&raw[static_cast<size_t>(v) * (w + 1) + 1], &image.data[static_cast<size_t>(v) * w],
                w);
  }
  z_stream zs{};
  RBPSIM_CHECK_EQ(
      deflateInit2(&zs, level, Z_DEFLATED, 15, 8, level == 0 ? Z_DEFAULT_STRATEGY : Z_RLE), Z_OK);
  std::string compressed(deflateBound(&zs, raw.size()), '\0');
  zs.next_in = reinterpret_cast<Bytef*>(raw.data());
  zs.avail_in = static_cast<uInt>(raw.size());
  zs.next_out = reinterpret_cast<Bytef*>(compressed.data());
  zs.avail_out = static_cast<uInt>(compressed.size());
  RBPSIM_CHECK_EQ(deflate(&zs, Z_FINISH), Z_STREAM_END);
  compressed.resize(zs.total_out);
  deflateEnd(&zs);
  std::string out("\x89PNG\r\n\x1a\n", 8);
  std::string ihdr;
  PutU32(&ihdr, w);
  PutU32(&ihdr, h);
  ihdr.append("\x08\x00\x00\x00\x00", 5);  // 8-bit greyscale, deflate, no filter, no interlace
  PutChunk(&out, "IHDR", ihdr);
  PutChunk(&out, "IDAT", compressed);
  PutChunk(&out, "IEND", "");
  return out;
}

}  // namespace

std::string EncodePng8(const Image<uint8_t>& image, int level) {
  if (image.channels == 1 && image.width > 0 && image.height > 0) {
    RBPSIM_CHECK(level >= 0 && level <= 9);
    return EncodeGrayPng(image, level);
  }
  return Encode(image, CV_8U, level);
}
std::string EncodePng16(const Image<uint16_t>& image, int level) {
  return Encode(image, CV_16U, level);
}
Image<uint8_t> DecodePng8(const std::string& bytes, const std::string& what) {
  return Decode<uint8_t>(bytes, CV_8U, what);
}
Image<uint16_t> DecodePng16(const std::string& bytes, const std::string& what) {
  return Decode<uint16_t>(bytes, CV_16U, what);
}

Image<uint16_t> DepthToU16(const DepthImage& depth, double depth_scale_mm) {
  Image<uint16_t> out(depth.width, depth.height, 1, 0);
  for (size_t i = 0; i < depth.data.size(); ++i) {
    const double units = std::round(depth.data[i] * 1000.0 / depth_scale_mm);
    out.data[i] = static_cast<uint16_t>(std::clamp(units, 0.0, 65535.0));
  }
  return out;
}

DepthImage U16ToDepth(const Image<uint16_t>& image, double depth_scale_mm) {
  RBPSIM_CHECK_EQ(image.channels, 1);
  DepthImage out(image.width, image.height, 1, 0.0f);
  for (size_t i = 0; i < image.data.size(); ++i) {
    out.data[i] = static_cast<float>(image.data[i] * depth_scale_mm / 1000.0);
  }
  return out;
}

}  // namespace rbpsim::dataset
