// ReadPngPixels (dataset/png_read.h) on PNGs of every colour type, bit depth
// and interlace that the readers may meet, built here byte by byte with zlib
// (independently of the project's encoder), and on broken files.

#include "dataset/png_read.h"

#include <gtest/gtest.h>
#include <zlib.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/error.h"

namespace rbpsim::dataset {
namespace {

void PutU32(std::string* out, uint32_t x) {
  for (int shift = 24; shift >= 0; shift -= 8) out->push_back(static_cast<char>(x >> shift));
}

void PutChunk(std::string* out, const char* type, const std::string& data) {
  PutU32(out, static_cast<uint32_t>(data.size()));
  const std::string body = std::string(type, 4) + data;
  out->append(body);
  PutU32(out,
         static_cast<uint32_t>(crc32(0, reinterpret_cast<const Bytef*>(body.data()), body.size())));
}

std::string Deflate(const std::string& raw) {
  uLongf size = compressBound(raw.size());
  std::string out(size, '\0');
  EXPECT_EQ(compress2(reinterpret_cast<Bytef*>(out.data()), &size,
                      reinterpret_cast<const Bytef*>(raw.data()), raw.size(), 6),
            Z_OK);
  out.resize(size);
  return out;
}

struct PngSpec {
  PngSpec(int w, int h, int bits, int colour, bool adam7 = false)
      : width(w), height(h), bit_depth(bits), colour_type(colour), interlaced(adam7) {}
  int width, height, bit_depth, colour_type;
  bool interlaced;
  std::string palette;  ///< PLTE bytes (colour type 3)
  std::string trns;     ///< tRNS bytes, if any
};

int SamplesPerPixel(int colour_type) {
  switch (colour_type) {
    case 0:
      return 1;
    case 2:
      return 3;
    case 3:
      return 1;
    case 4:
      return 2;
    default:
      return 4;
  }
}

// The filtered scanlines (filter 0) of a w x h (sub)image whose samples
// sample(u, v, c) gives, packed at the spec's bit depth (PNG spec §7.2).
std::string Scanlines(const PngSpec& s, int w, int h,
                      const std::function<uint32_t(int, int, int)>& sample,
                      const std::function<std::pair<int, int>(int, int)>& where) {
  std::string raw;
  const int spp = SamplesPerPixel(s.colour_type);
  for (int v = 0; v < h; ++v) {
    raw.push_back('\0');
    uint32_t acc = 0;
    int bits = 0;
    for (int u = 0; u < w; ++u) {
      for (int c = 0; c < spp; ++c) {
        const auto [x, y] = where(u, v);
        const uint32_t value = sample(x, y, c);
        if (s.bit_depth == 16) {
          raw.push_back(static_cast<char>(value >> 8));
          raw.push_back(static_cast<char>(value & 0xff));
        } else if (s.bit_depth == 8) {
          raw.push_back(static_cast<char>(value));
        } else {
          acc = (acc << s.bit_depth) | value;
          bits += s.bit_depth;
          if (bits >= 8) {  // 8 at bit depths 1, 2, 4; the invalid depth 3 gets bytes too
            bits -= 8;
            raw.push_back(static_cast<char>(acc >> bits));
            acc &= (1u << bits) - 1;
          }
        }
      }
    }
    if (bits > 0) raw.push_back(static_cast<char>(acc << (8 - bits)));  // the row's last byte
  }
  return raw;
}

std::string BuildPng(const PngSpec& s, const std::function<uint32_t(int, int, int)>& sample) {
  std::string out("\x89PNG\r\n\x1a\n", 8);
  std::string ihdr;
  PutU32(&ihdr, s.width);
  PutU32(&ihdr, s.height);
  ihdr += {static_cast<char>(s.bit_depth), static_cast<char>(s.colour_type), 0, 0,
           static_cast<char>(s.interlaced ? 1 : 0)};
  PutChunk(&out, "IHDR", ihdr);
  if (!s.palette.empty()) PutChunk(&out, "PLTE", s.palette);
  if (!s.trns.empty()) PutChunk(&out, "tRNS", s.trns);
  std::string raw;
  if (!s.interlaced) {
    raw = Scanlines(s, s.width, s.height, sample, [](int u, int v) { return std::pair{u, v}; });
  } else {
    // Adam7: pass p covers x = x0 + k dx, y = y0 + l dy.
    const int x0[] = {0, 4, 0, 2, 0, 1, 0}, y0[] = {0, 0, 4, 0, 2, 0, 1};
    const int dx[] = {8, 8, 4, 4, 2, 2, 1}, dy[] = {8, 8, 8, 4, 4, 2, 2};
    for (int p = 0; p < 7; ++p) {
      const int w = (s.width - x0[p] + dx[p] - 1) / dx[p];
      const int h = (s.height - y0[p] + dy[p] - 1) / dy[p];
      if (w <= 0 || h <= 0) continue;
      raw += Scanlines(s, w, h, sample, [&](int u, int v) {
        return std::pair{x0[p] + u * dx[p], y0[p] + v * dy[p]};
      });
    }
  }
  PutChunk(&out, "IDAT", Deflate(raw));
  PutChunk(&out, "IEND", "");
  return out;
}

uint32_t Pattern(int u, int v, int c) { return static_cast<uint32_t>(u * 7 + v * 13 + c * 5); }

TEST(PngRead, GreyAndColourAtEightAndSixteenBits) {
  for (int bits : {8, 16}) {
    for (int colour : {0, 2}) {
      for (bool interlaced : {false, true}) {
        const PngSpec spec(11, 9, bits, colour, interlaced);
        const uint32_t scale = bits == 16 ? 257 : 1;
        const PngPixels png = ReadPngPixels(
            BuildPng(spec, [&](int u, int v, int c) { return Pattern(u, v, c) * scale; }), "t.png");
        ASSERT_EQ(png.width, 11);
        ASSERT_EQ(png.height, 9);
        ASSERT_EQ(png.bit_depth, bits);
        const int channels = colour == 2 ? 3 : 1;
        ASSERT_EQ(png.channels, channels);
        ASSERT_EQ(png.samples.size(), size_t{11} * 9 * channels * bits / 8);
        for (int v = 0; v < 9; ++v) {
          for (int u = 0; u < 11; ++u) {
            for (int c = 0; c < channels; ++c) {
              const size_t i = (size_t{11} * v + u) * channels + c;
              const uint32_t got = bits == 16
                                       ? reinterpret_cast<const uint16_t*>(png.samples.data())[i]
                                       : png.samples[i];
              ASSERT_EQ(got, Pattern(u, v, c) * scale)
                  << bits << " bits, colour " << colour << ", interlaced " << interlaced;
            }
          }
        }
      }
    }
  }
}

TEST(PngRead, PalettesLowBitGreyAndAlphaBecomeGreyOrRgb) {
  // A palette of 3 colours, with transparency (dropped).
  PngSpec spec(5, 2, 8, 3);
  spec.palette = std::string("\x10\x20\x30\x40\x50\x60\x70\x80\x90", 9);
  spec.trns = std::string("\x00\xff", 2);
  PngPixels png = ReadPngPixels(BuildPng(spec, [](int u, int, int) { return u % 3; }), "p.png");
  ASSERT_EQ(png.channels, 3);
  ASSERT_EQ(png.bit_depth, 8);
  for (int u = 0; u < 5; ++u)
    for (int c = 0; c < 3; ++c)
      EXPECT_EQ(png.samples[3 * u + c], 0x10 * (3 * (u % 3) + c + 1)) << u << c;
  // 1-bit grey: 0 and 255.
  png = ReadPngPixels(BuildPng(PngSpec(9, 3, 1, 0), [](int u, int v, int) { return (u + v) % 2; }),
                      "g1.png");
  ASSERT_EQ(png.channels, 1);
  ASSERT_EQ(png.bit_depth, 8);
  for (int v = 0; v < 3; ++v)
    for (int u = 0; u < 9; ++u) EXPECT_EQ(png.samples[9 * v + u], (u + v) % 2 ? 255 : 0);
  // Grey + alpha and RGBA at 16 bits: the colour stays, the alpha goes.
  png = ReadPngPixels(BuildPng(PngSpec(4, 4, 8, 4),
                               [](int u, int v, int c) { return c == 1 ? 77u : Pattern(u, v, 0); }),
                      "ga.png");
  ASSERT_EQ(png.channels, 1);
  for (int v = 0; v < 4; ++v)
    for (int u = 0; u < 4; ++u) EXPECT_EQ(png.samples[4 * v + u], Pattern(u, v, 0));
  png = ReadPngPixels(
      BuildPng(PngSpec(3, 2, 16, 6),
               [](int u, int v, int c) { return c == 3 ? 1u : 1000u * c + Pattern(u, v, c); }),
      "rgba.png");
  ASSERT_EQ(png.channels, 3);
  ASSERT_EQ(png.bit_depth, 16);
  const auto* s16 = reinterpret_cast<const uint16_t*>(png.samples.data());
  for (int v = 0; v < 2; ++v)
    for (int u = 0; u < 3; ++u)
      for (int c = 0; c < 3; ++c) EXPECT_EQ(s16[(3 * v + u) * 3 + c], 1000u * c + Pattern(u, v, c));
}

void ExpectUnreadable(const std::string& bytes, const std::string& why) {
  try {
    ReadPngPixels(bytes, "bad.png");
    ADD_FAILURE() << why << ": no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.png"), std::string::npos) << e.what();
  }
}

TEST(PngRead, BrokenFilesAreInputErrorsNamingTheFile) {
  const std::string good = BuildPng(PngSpec(16, 16, 8, 0), Pattern);
  ASSERT_NO_THROW(ReadPngPixels(good, "good.png"));
  // Cut inside IDAT, inside IEND, and before it.
  for (size_t keep : {good.size() / 2, good.size() - 6, good.size() - 12})
    ExpectUnreadable(good.substr(0, keep), "cut at " + std::to_string(keep));
  std::string bad_crc = good;
  bad_crc[29] ^= 1;  // the IHDR's CRC
  ExpectUnreadable(bad_crc, "IHDR CRC");
  std::string bad_zlib = good;
  bad_zlib[41 + 4] ^= 0x55;  // inside the IDAT's deflate stream (IDAT data starts at 41)
  ExpectUnreadable(bad_zlib, "zlib stream");
  ExpectUnreadable(BuildPng(PngSpec(4, 4, 3, 0), Pattern), "bit depth 3");
  ExpectUnreadable("\x89PNG\r\n\x1a\n", "signature only");
  ExpectUnreadable("GIF89a", "not a PNG");
}

}  // namespace
}  // namespace rbpsim::dataset
