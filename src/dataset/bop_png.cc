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

// PNG scanline filters (PNG spec §9.2) this encoder uses on every row.
enum class Filter : uint8_t { kNone = 0, kSub = 1, kUp = 2 };

// A PNG of `h` rows of `row_bytes` bytes each (samples already in file
// order: R, G, B; 16-bit big-endian), every row filtered with `filter`,
// deflated at `level` with `strategy`. libpng's adaptive search tries all
// five filters on every row and was the largest cost of writing a frame
// (perf); one fixed filter per kind of image, chosen by measurement (below),
// gives smaller files at a fraction of the time.
std::string EncodeRows(const uint8_t* samples, int w, int h, int channels, int bit_depth,
                       Filter filter, int level, int strategy) {
  const size_t bpp = static_cast<size_t>(channels) * bit_depth / 8;  // bytes per pixel
  const size_t row_bytes = bpp * w;
  std::string raw((row_bytes + 1) * h, '\0');
  for (int v = 0; v < h; ++v) {
    uint8_t* out = reinterpret_cast<uint8_t*>(&raw[(row_bytes + 1) * v]);
    const uint8_t* cur = samples + row_bytes * v;
    out[0] = static_cast<uint8_t>(filter);
    ++out;
    if (filter == Filter::kSub) {
      for (size_t i = 0; i < bpp && i < row_bytes; ++i) out[i] = cur[i];
      for (size_t i = bpp; i < row_bytes; ++i) out[i] = static_cast<uint8_t>(cur[i] - cur[i - bpp]);
    } else if (filter == Filter::kUp && v > 0) {
      const uint8_t* prev = cur - row_bytes;
      for (size_t i = 0; i < row_bytes; ++i) out[i] = static_cast<uint8_t>(cur[i] - prev[i]);
    } else {
      std::memcpy(out, cur, row_bytes);
    }
  }
  z_stream zs{};
  RBPSIM_CHECK_EQ(
      deflateInit2(&zs, level, Z_DEFLATED, 15, 8, level == 0 ? Z_DEFAULT_STRATEGY : strategy),
      Z_OK);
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
  ihdr.push_back(static_cast<char>(bit_depth));
  ihdr.push_back(channels == 3 ? 2 : 0);  // colour type: truecolour or greyscale
  ihdr.append("\x00\x00\x00", 3);         // deflate, adaptive filtering (per row), no interlace
  PutChunk(&out, "IHDR", ihdr);
  PutChunk(&out, "IDAT", compressed);
  PutChunk(&out, "IEND", "");
  return out;
}

// Filter and strategy per kind of image, chosen by measurement on a
// robustness.yaml frame at level 1 (zlib CPU time; the file libpng's adaptive
// filters wrote, at level 1, in brackets): masks (runs of 0 and 255, or ids)
// need no filter; depth (16-bit, smooth along rows) 33.3 kB in 1.5 ms with
// Sub + run-length (39.4 kB; Up 39.8 kB, Sub with the default strategy
// 36.9 kB in 1.7 ms); NOCS colour maps 43.8 kB in 2.3 ms with Up + run-length
// (48.9 kB; Sub 51.8 kB, no filter 105 kB). Run-length deflate finds only
// repeats of the previous byte, which filtered smooth images are mostly made
// of; at levels 2-9 (asking for size, not speed) depth and NOCS maps use the
// default strategy (depth 25.4 kB at level 6, 5.6 ms).
int SmoothStrategy(int level) { return level <= 1 ? Z_RLE : Z_DEFAULT_STRATEGY; }

}  // namespace

std::string EncodePng8(const Image<uint8_t>& image, int level) {
  RBPSIM_CHECK(image.channels == 1 || image.channels == 3);
  RBPSIM_CHECK(level >= 0 && level <= 9);
  if (image.width == 0 || image.height == 0) return Encode(image, CV_8U, level);
  if (image.channels == 1) {
    return EncodeRows(image.data.data(), image.width, image.height, 1, 8, Filter::kNone, level,
                      Z_RLE);
  }
  return EncodeRows(image.data.data(), image.width, image.height, 3, 8, Filter::kUp, level,
                    SmoothStrategy(level));
}
std::string EncodePng16(const Image<uint16_t>& image, int level) {
  RBPSIM_CHECK(level >= 0 && level <= 9);
  // 3-channel 16-bit PNGs (only tests write them) and empty images go through OpenCV.
  if (image.channels != 1 || image.width == 0 || image.height == 0)
    return Encode(image, CV_16U, level);
  std::vector<uint8_t> big_endian(image.data.size() * 2);
  for (size_t i = 0; i < image.data.size(); ++i) {
    big_endian[2 * i] = static_cast<uint8_t>(image.data[i] >> 8);
    big_endian[2 * i + 1] = static_cast<uint8_t>(image.data[i] & 0xff);
  }
  return EncodeRows(big_endian.data(), image.width, image.height, 1, 16, Filter::kSub, level,
                    SmoothStrategy(level));
}
Image<uint8_t> DecodePng8(const std::string& bytes, const std::string& what) {
  return Decode<uint8_t>(bytes, CV_8U, what);
}
Image<uint16_t> DecodePng16(const std::string& bytes, const std::string& what) {
  return Decode<uint16_t>(bytes, CV_16U, what);
}

Image<uint16_t> DepthToU16(const DepthImage& depth, double depth_scale_mm) {
  Image<uint16_t> out(depth.width, depth.height, 1, 0);
  // round(x) clipped to [0, 65535] without the libm call: for 0 < x <= 65535,
  // x - trunc(x) is exact, so this is round-half-away-from-zero bit for bit.
  for (size_t i = 0; i < depth.data.size(); ++i) {
    const double x = std::min(depth.data[i] * 1000.0 / depth_scale_mm, 65535.0);
    if (!(x > 0)) {
      out.data[i] = 0;
      continue;
    }
    const int whole = static_cast<int>(x);
    out.data[i] = static_cast<uint16_t>(whole + (x - whole >= 0.5 ? 1 : 0));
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
