#include "dataset/bop_png.h"

#include <libdeflate.h>
#include <zlib.h>

#ifdef __SSE2__
#include <emmintrin.h>
#endif

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <memory>
#include <tuple>
#include <vector>

#include "core/error.h"
#include "dataset/image_io.h"
#include "dataset/png_read.h"

namespace rbpsim::dataset {
namespace {

// The decoded pixels of an 8- or 16-bit PNG as an image of T.
template <typename T>
Image<T> Decode(const std::string& bytes, const std::string& what) {
  const PngPixels png = ReadPngPixels(bytes, what);
  constexpr int kBits = 8 * sizeof(T);
  if (png.bit_depth != kBits) ThrowInputError("{}: expected a {}-bit PNG", what, kBits);
  Image<T> image(png.width, png.height, png.channels);
  std::memcpy(image.data.data(), png.samples.data(), png.samples.size());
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
  PutU32(out, libdeflate_crc32(0, out->data() + start, out->size() - start));
}

// PNG scanline filters (PNG spec §9.2) this encoder uses.
enum class Filter : uint8_t { kNone = 0, kSub = 1, kUp = 2 };

// What a kind of image is filtered and deflated with, chosen by measurement
// at level 1 on robustness.yaml frames (CPU time per image; a scratch driver,
// not rbpsim bench, whose "write BOP" and "write NOCS" rows time the whole):
// masks (runs of 0 and 255, or ids) need no filter and deflate best as runs;
// noisy depth with Sub: libdeflate 212 kB in 2.8 ms, zlib run-length 223 kB
// in 5.1 ms, zlib default 221 kB in 5.8 ms (8 frames); NOCS colour maps with
// Up + run-length 43.8 kB in 2.3 ms, where libpng's adaptive filters wrote
// 48.9 kB (Sub 51.8 kB, no filter 105 kB). At levels 2-9 (asking for size,
// not speed) zlib uses its default strategy.
struct Codec {
  Filter filter;
  bool smooth;  ///< depth and colour: libdeflate when deflated whole, zlib's default at levels > 1
};
constexpr Codec kMaskCodec{Filter::kNone, false};
constexpr Codec kDepthCodec{Filter::kSub, true};
constexpr Codec kColourCodec{Filter::kUp, true};

int ZlibStrategy(const Codec& codec, int level) {
  return level == 0 || (codec.smooth && level > 1) ? Z_DEFAULT_STRATEGY : Z_RLE;
}

// A row equal to the one above it is written with the Up filter, which makes
// it all zeros; runs of such rows (everything outside the objects' boxes in
// masks and NOCS maps) are then deflated once per length and reused (below),
// instead of being scanned again in every file. Shorter runs are deflated
// with their neighbours.
constexpr int kMinRepeatRun = 8;

// The scanlines of `h` rows of `row_bytes` bytes each (samples already in
// file order: R, G, B; 16-bit big-endian), each led by its filter byte.
// repeats[v] is 1 where row v repeats row v - 1 (and is written as zeros).
std::string FilterRows(const uint8_t* samples, int h, size_t row_bytes, size_t bpp, Filter filter,
                       std::vector<uint8_t>* repeats) {
  std::string raw((row_bytes + 1) * h, '\0');
  repeats->assign(h, 0);
  for (int v = 0; v < h; ++v) {
    uint8_t* out = reinterpret_cast<uint8_t*>(&raw[(row_bytes + 1) * v]);
    const uint8_t* cur = samples + row_bytes * v;
    if (v > 0 && std::memcmp(cur, cur - row_bytes, row_bytes) == 0) {
      out[0] = static_cast<uint8_t>(Filter::kUp);  // the rest stays zero
      (*repeats)[v] = 1;
      continue;
    }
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
  return raw;
}

// Raw deflate pieces that end on a byte boundary and are not final
// (Z_SYNC_FLUSH) and refer to nothing before themselves: pieces appended one
// after another form one valid deflate stream (what pigz does to deflate in
// parallel).
class PieceDeflater {
 public:
  PieceDeflater(int level, int strategy) {
    RBPSIM_CHECK_EQ(deflateInit2(&zs_, level, Z_DEFLATED, -15, 8, strategy), Z_OK);
  }
  ~PieceDeflater() { deflateEnd(&zs_); }
  PieceDeflater(const PieceDeflater&) = delete;
  PieceDeflater& operator=(const PieceDeflater&) = delete;

  void Append(const char* data, size_t n, std::string* out) {
    RBPSIM_CHECK_EQ(deflateReset(&zs_), Z_OK);
    zs_.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data));
    zs_.avail_in = static_cast<uInt>(n);
    size_t room = deflateBound(&zs_, n) + 16;
    do {  // a sync flush is complete once deflate leaves output space unused
      const size_t have = out->size();
      out->resize(have + room);
      zs_.next_out = reinterpret_cast<Bytef*>(out->data() + have);
      zs_.avail_out = static_cast<uInt>(room);
      const int ret = deflate(&zs_, Z_SYNC_FLUSH);
      RBPSIM_CHECK(ret == Z_OK || ret == Z_BUF_ERROR);
      out->resize(have + room - zs_.avail_out);
      room = 64;
    } while (zs_.avail_out == 0);
    RBPSIM_CHECK_EQ(zs_.avail_in, 0u);
  }

 private:
  z_stream zs_{};
};

// The deflated piece of 2^k all-zero Up rows of `row_bytes` bytes, made once
// per thread and kept: a 640-pixel mask needs at most ~9 of them.
const std::string& RepeatRowsPiece(size_t row_bytes, int k, int level, int strategy) {
  thread_local std::map<std::tuple<size_t, int, int, int>, std::string> pieces;
  std::string& piece = pieces[{row_bytes, k, level, strategy}];
  if (piece.empty()) {
    const size_t rows = size_t{1} << k;
    std::string raw((row_bytes + 1) * rows, '\0');
    for (size_t r = 0; r < rows; ++r) raw[(row_bytes + 1) * r] = static_cast<char>(Filter::kUp);
    PieceDeflater(level, strategy).Append(raw.data(), raw.size(), &piece);
  }
  return piece;
}

std::string ZlibHeader(int level) {
  const int cmf = 0x78;                                                 // deflate, 32 kB window
  int flg = (level < 2 ? 0 : level < 6 ? 1 : level == 6 ? 2 : 3) << 6;  // FLEVEL, informative
  flg += 31 - (cmf * 256 + flg) % 31;                                   // FCHECK
  return {static_cast<char>(cmf), static_cast<char>(flg)};
}

// libdeflate deflates a whole buffer about twice as fast as zlib at level 1
// and smaller (depth: above); its compressors are large, so each thread keeps
// one per level.
std::string LibdeflateZlib(const std::string& raw, int level) {
  struct Free {
    void operator()(libdeflate_compressor* c) const { libdeflate_free_compressor(c); }
  };
  thread_local std::unique_ptr<libdeflate_compressor, Free> compressors[10];
  auto& c = compressors[level];
  if (!c) c.reset(libdeflate_alloc_compressor(level));
  RBPSIM_CHECK(c != nullptr);
  std::string out(libdeflate_zlib_compress_bound(c.get(), raw.size()), '\0');
  const size_t n =
      libdeflate_zlib_compress(c.get(), raw.data(), raw.size(), out.data(), out.size());
  RBPSIM_CHECK_GT(n, 0u);
  out.resize(n);
  return out;
}

// The zlib stream (RFC 1950) of filtered scanlines `raw`.
std::string DeflateScanlines(const std::string& raw, const std::vector<uint8_t>& repeats,
                             size_t row_bytes, const Codec& codec, int level) {
  const int h = static_cast<int>(repeats.size());
  std::vector<std::pair<int, int>> runs;  // [first, end) rows of long repeat runs
  int run_rows = 0;
  for (int v = 0; v < h;) {
    int end = v;
    while (end < h && repeats[end]) ++end;
    if (end - v >= kMinRepeatRun) {
      runs.emplace_back(v, end);
      run_rows += end - v;
    }
    v = std::max(end, v + 1);
  }
  // Few repeated rows (noisy depth): deflate it whole.
  if (level == 0 || 4 * run_rows < h) {
    if (codec.smooth) return LibdeflateZlib(raw, level);
    runs.clear();
  }
  const int strategy = ZlibStrategy(codec, level);
  const size_t stride = row_bytes + 1;
  PieceDeflater deflater(level, strategy);
  std::string out = ZlibHeader(level);
  int row = 0;
  for (const auto& [first, end] : runs) {
    if (first > row) deflater.Append(raw.data() + stride * row, stride * (first - row), &out);
    for (int k = 0, n = end - first; n > 0; ++k, n >>= 1)
      if (n & 1) out += RepeatRowsPiece(row_bytes, k, level, strategy);
    row = end;
  }
  if (row < h) deflater.Append(raw.data() + stride * row, stride * (h - row), &out);
  out.append("\x03\x00", 2);  // final empty block (fixed Huffman: BFINAL, BTYPE 01, end code)
  PutU32(&out, libdeflate_adler32(1, raw.data(), raw.size()));
  return out;
}

// A PNG of `h` rows of `w` pixels (samples in file order), every row but the
// repeated ones filtered with the codec's filter. libpng's adaptive search
// tries all five filters on every row and was the largest cost of writing a
// frame (perf); one fixed filter per kind of image gives smaller files at a
// fraction of the time.
std::string EncodeRows(const uint8_t* samples, int w, int h, int channels, int bit_depth,
                       const Codec& codec, int level) {
  const size_t bpp = static_cast<size_t>(channels) * bit_depth / 8;  // bytes per pixel
  const size_t row_bytes = bpp * w;
  std::vector<uint8_t> repeats;
  const std::string raw = FilterRows(samples, h, row_bytes, bpp, codec.filter, &repeats);
  std::string out("\x89PNG\r\n\x1a\n", 8);
  std::string ihdr;
  PutU32(&ihdr, w);
  PutU32(&ihdr, h);
  ihdr.push_back(static_cast<char>(bit_depth));
  ihdr.push_back(channels == 3 ? 2 : 0);  // colour type: truecolour or greyscale
  ihdr.append("\x00\x00\x00", 3);         // deflate, adaptive filtering (per row), no interlace
  PutChunk(&out, "IHDR", ihdr);
  PutChunk(&out, "IDAT", DeflateScanlines(raw, repeats, row_bytes, codec, level));
  PutChunk(&out, "IEND", "");
  return out;
}

}  // namespace

std::string EncodePng8(const Image<uint8_t>& image, int level) {
  RBPSIM_CHECK(image.channels == 1 || image.channels == 3);
  RBPSIM_CHECK(level >= 0 && level <= 9);
  RBPSIM_CHECK(image.width > 0 && image.height > 0);  // PNG has no empty images
  return EncodeRows(image.data.data(), image.width, image.height, image.channels, 8,
                    image.channels == 1 ? kMaskCodec : kColourCodec, level);
}
std::string EncodePng16(const Image<uint16_t>& image, int level) {
  RBPSIM_CHECK(image.channels == 1 || image.channels == 3);
  RBPSIM_CHECK(level >= 0 && level <= 9);
  RBPSIM_CHECK(image.width > 0 && image.height > 0);  // PNG has no empty images
  std::vector<uint8_t> big_endian(image.data.size() * 2);
  for (size_t i = 0; i < image.data.size(); ++i) {
    big_endian[2 * i] = static_cast<uint8_t>(image.data[i] >> 8);
    big_endian[2 * i + 1] = static_cast<uint8_t>(image.data[i] & 0xff);
  }
  // Depth and ids; 3-channel 16-bit images are written by tests only.
  return EncodeRows(big_endian.data(), image.width, image.height, image.channels, 16, kDepthCodec,
                    level);
}
Image<uint8_t> DecodePng8(const std::string& bytes, const std::string& what) {
  return Decode<uint8_t>(bytes, what);
}
Image<uint16_t> DecodePng16(const std::string& bytes, const std::string& what) {
  return Decode<uint16_t>(bytes, what);
}

Image<uint16_t> DepthToU16(const DepthImage& depth, double depth_scale_mm) {
  Image<uint16_t> out(depth.width, depth.height, 1, 0);
  const size_t n = depth.data.size();
  const float* in = depth.data.data();
  size_t i = 0;
#ifdef __SSE2__
  // Two pixels per step, bit for bit the scalar loop below (checked on every
  // float bit pattern at two scales): minpd/maxpd pass NaN through exactly as
  // the scalar min and !(x > 0) do; 4x faster, the scalar loop's branches
  // mispredict on noisy depth with holes.
  const __m128d k1000 = _mm_set1_pd(1000.0), scale = _mm_set1_pd(depth_scale_mm);
  const __m128d max = _mm_set1_pd(65535.0), zero = _mm_setzero_pd();
  const __m128d half = _mm_set1_pd(0.5), one = _mm_set1_pd(1.0);
  for (; i + 2 <= n; i += 2) {
    const __m128 z = _mm_castsi128_ps(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(in + i)));
    __m128d x = _mm_div_pd(_mm_mul_pd(_mm_cvtps_pd(z), k1000), scale);
    x = _mm_max_pd(_mm_min_pd(max, x), zero);  // min(x, 65535); NaN and x <= 0 -> 0
    const __m128d whole = _mm_cvtepi32_pd(_mm_cvttpd_epi32(x));
    const __m128d up = _mm_and_pd(_mm_cmpge_pd(_mm_sub_pd(x, whole), half), one);
    const __m128i rounded = _mm_cvttpd_epi32(_mm_add_pd(whole, up));
    out.data[i] = static_cast<uint16_t>(_mm_cvtsi128_si32(rounded));
    out.data[i + 1] = static_cast<uint16_t>(_mm_cvtsi128_si32(_mm_srli_si128(rounded, 4)));
  }
#endif
  // round(x) clipped to [0, 65535] without the libm call: for 0 < x <= 65535,
  // x - trunc(x) is exact, so this is round-half-away-from-zero bit for bit.
  for (; i < n; ++i) {
    const double x = std::min(in[i] * 1000.0 / depth_scale_mm, 65535.0);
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
