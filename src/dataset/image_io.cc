#include "dataset/image_io.h"

#include <Iex.h>
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIO.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <map>
#include <set>

#include "core/error.h"
#include "dataset/bop_png.h"
#include "dataset/png_read.h"

namespace rbpsim::dataset {
namespace {

// OpenEXR streams over a std::string, so files go through WriteFileAtomic
// and are parsed from memory (no half-written file, one read syscall).
class StringOStream : public Imf::OStream {
 public:
  StringOStream() : Imf::OStream("memory") {}
  void write(const char c[], int n) override {
    if (pos_ + n > bytes_.size()) bytes_.resize(pos_ + n);
    std::memcpy(&bytes_[pos_], c, n);
    pos_ += n;
  }
  uint64_t tellp() override { return pos_; }
  void seekp(uint64_t pos) override { pos_ = pos; }
  const std::string& bytes() const { return bytes_; }

 private:
  std::string bytes_;
  uint64_t pos_ = 0;
};

class StringIStream : public Imf::IStream {
 public:
  StringIStream(const std::string& bytes, const std::string& name)
      : Imf::IStream(name.c_str()), bytes_(bytes) {}
  bool read(char c[], int n) override {
    // OpenEXR passes sizes read from the file: a negative n wrapped pos_ + n
    // below the size and memcpy'd ~2^64 bytes (UBSan pointer overflow, found by
    // fuzz_exr: fuzz/regression/exr/negative_read_size).
    if (n < 0 || pos_ > bytes_.size() || static_cast<uint64_t>(n) > bytes_.size() - pos_)
      throw Iex::InputExc("unexpected end of file");
    std::memcpy(c, bytes_.data() + pos_, n);
    pos_ += n;
    return pos_ < bytes_.size();
  }
  uint64_t tellg() override { return pos_; }
  void seekg(uint64_t pos) override { pos_ = pos; }
  void clear() override {}

 private:
  const std::string& bytes_;
  uint64_t pos_ = 0;
};

void CheckChannels(const fs::path& path, const std::vector<std::string>& channels,
                   int image_channels) {
  if (channels.empty()) ThrowInputError("{}: no EXR channel names given", path.string());
  if (static_cast<int>(channels.size()) != image_channels) {
    ThrowInputError("{}: {} channel names for an image of {} channels", path.string(),
                    channels.size(), image_channels);
  }
  std::set<std::string> unique(channels.begin(), channels.end());
  if (unique.size() != channels.size() || unique.count("")) {
    ThrowInputError("{}: EXR channel names must be non-empty and distinct", path.string());
  }
}

}  // namespace

void WriteExr(const fs::path& path, const Image<float>& image,
              const std::vector<std::string>& channels) {
  CheckChannels(path, channels, image.channels);
  if (image.width <= 0 || image.height <= 0) {
    ThrowInputError("{}: cannot write an empty {}x{} EXR", path.string(), image.width,
                    image.height);
  }
  StringOStream stream;
  try {
    Imf::Header header(image.width, image.height);
    header.compression() = Imf::ZIP_COMPRESSION;
    Imf::FrameBuffer buffer;
    const size_t xs = sizeof(float) * image.channels;
    const size_t ys = xs * image.width;
    for (size_t c = 0; c < channels.size(); ++c) {
      header.channels().insert(channels[c], Imf::Channel(Imf::FLOAT));
      // OpenEXR takes a non-const base pointer; it only reads on output.
      char* base = reinterpret_cast<char*>(const_cast<float*>(image.data.data() + c));
      buffer.insert(channels[c], Imf::Slice(Imf::FLOAT, base, xs, ys));
    }
    Imf::OutputFile file(stream, header);
    file.setFrameBuffer(buffer);
    file.writePixels(image.height);
  } catch (const Iex::BaseExc& e) {
    ThrowInputError("{}: OpenEXR write failed: {}", path.string(), e.what());
  }
  WriteFileAtomic(path, stream.bytes());
}

namespace {

// OpenEXR reads a channel list and a preview image by their content, not by the
// attribute's declared size, so the walk below would lose step with it (and
// take later bytes for attributes OpenEXR never sees: fuzz_exr found a 798-byte
// file whose short channel list hid a 1.75 GB opaque attribute,
// fuzz/regression/exr/channel_list_shorter_than_its_size). Both must end exactly
// at the declared size.
void CheckChannelList(const std::string& bytes, size_t pos, size_t end, const fs::path& path) {
  for (;;) {
    const size_t name_end = bytes.find('\0', pos);
    if (name_end == std::string::npos || name_end >= end)
      ThrowInputError("{}: EXR channel list runs past its declared size", path.string());
    if (name_end == pos) {  // the empty name ends the list
      if (name_end + 1 != end)
        ThrowInputError("{}: EXR channel list is shorter than its declared size", path.string());
      return;
    }
    pos = name_end + 1 + 16;  // pixel type, pLinear + reserved, x and y sampling
    if (pos > end)
      ThrowInputError("{}: EXR channel list runs past its declared size", path.string());
  }
}

void CheckPreview(const std::string& bytes, size_t pos, size_t end, const fs::path& path) {
  uint32_t w = 0, h = 0;
  if (end - pos < 8) ThrowInputError("{}: EXR preview attribute is truncated", path.string());
  std::memcpy(&w, bytes.data() + pos, 4);
  std::memcpy(&h, bytes.data() + pos + 4, 4);
  if (uint64_t{w} * h * 4 != end - pos - 8)
    ThrowInputError("{}: EXR preview of {} x {} pixels does not match its declared size",
                    path.string(), w, h);
}

// OpenEXR reads these types by their content too (found by fuzz_exr: a box2i
// declaring 272 bytes; OpenEXR read 16 and went on inside its value), so their
// declared size must be the size of their value.
int FixedAttributeSize(const std::string& type) {
  static const std::map<std::string, int> kSizes = {{"box2i", 16},
                                                    {"box2f", 16},
                                                    {"v2i", 8},
                                                    {"v2f", 8},
                                                    {"v2d", 16},
                                                    {"v3i", 12},
                                                    {"v3f", 12},
                                                    {"v3d", 24},
                                                    {"m33f", 36},
                                                    {"m33d", 72},
                                                    {"m44f", 64},
                                                    {"m44d", 128},
                                                    {"float", 4},
                                                    {"double", 8},
                                                    {"int", 4},
                                                    {"compression", 1},
                                                    {"lineOrder", 1},
                                                    {"envmap", 1},
                                                    {"deepImageState", 1},
                                                    {"chromaticities", 32},
                                                    {"keycode", 28},
                                                    {"timecode", 8},
                                                    {"rational", 8},
                                                    {"tiledesc", 9}};
  const auto it = kSizes.find(type);
  return it == kSizes.end() ? 0 : it->second;
}

// A string vector is (int32 length, chars)... up to its size; OpenEXR sizes
// each string from its length before reading it.
void CheckStringVector(const std::string& bytes, size_t pos, size_t end, const fs::path& path) {
  while (pos < end) {
    int32_t n = 0;
    if (end - pos < 4) ThrowInputError("{}: EXR string vector is truncated", path.string());
    std::memcpy(&n, bytes.data() + pos, 4);
    pos += 4;
    if (n < 0 || static_cast<size_t>(n) > end - pos)
      ThrowInputError("{}: EXR string vector entry runs past its attribute", path.string());
    pos += static_cast<size_t>(n);
  }
}

// Walks the header attributes of a single-part EXR (name, type, int32 size,
// value; an empty name ends it) and refuses a size past the end of the file:
// OpenEXR allocates an unknown attribute's declared size before reading it, so
// 59 bytes asked for 1.6 GB (fuzz/regression/exr/attribute_size_past_end).
void CheckExrHeader(const std::string& bytes, const fs::path& path) {
  if (bytes.size() < 8 || bytes.compare(0, 4, "\x76\x2f\x31\x01", 4) != 0)
    ThrowInputError("{}: not an OpenEXR file", path.string());
  const uint8_t flags = static_cast<uint8_t>(bytes[5]);
  if (flags & 0x18)  // bit 11 non-image (deep), bit 12 multi-part
    ThrowInputError("{}: deep or multi-part EXR files are not read here", path.string());
  size_t pos = 8;
  auto cstring = [&](const char* what) {
    const size_t end = bytes.find('\0', pos);
    if (end == std::string::npos || end - pos > 255)
      ThrowInputError("{}: truncated EXR header ({})", path.string(), what);
    pos = end + 1;
    return end;
  };
  for (;;) {
    if (pos >= bytes.size()) ThrowInputError("{}: truncated EXR header", path.string());
    if (bytes[pos] == '\0') return;  // end of the header
    cstring("attribute name");
    const size_t type_begin = pos;
    const std::string type = bytes.substr(type_begin, cstring("attribute type") - type_begin);
    if (bytes.size() - pos < 4) ThrowInputError("{}: truncated EXR header", path.string());
    int32_t size = 0;
    std::memcpy(&size, bytes.data() + pos, 4);  // little-endian, like the file
    pos += 4;
    if (size < 0 || static_cast<size_t>(size) > bytes.size() - pos)
      ThrowInputError("{}: EXR header attribute of {} bytes past the end of the file",
                      path.string(), size);
    const size_t value_end = pos + static_cast<size_t>(size);
    if (type == "chlist") CheckChannelList(bytes, pos, value_end, path);
    if (type == "preview") CheckPreview(bytes, pos, value_end, path);
    if (type == "stringvector") CheckStringVector(bytes, pos, value_end, path);
    const int fixed = FixedAttributeSize(type);
    if (fixed > 0 && size != fixed)
      ThrowInputError("{}: EXR {} attribute of {} bytes (a {} is {})", path.string(), type, size,
                      type, fixed);
    pos = value_end;
  }
}

}  // namespace

Image<float> ReadExr(const fs::path& path, const std::vector<std::string>& channels) {
  CheckChannels(path, channels, static_cast<int>(channels.size()));
  const std::string bytes = ReadFile(path);
  CheckExrHeader(bytes, path);
  // OpenEXR sizes its line-offset table and buffers from the header's data
  // window: bound it (Header::sanityCheck, called when a file is opened) so a
  // small file declaring a huge window is refused before anything is allocated.
  static const bool limits_set = [] {
    Imf::Header::setMaxImageSize(kMaxImageSide, kMaxImageSide);
    Imf::Header::setMaxTileSize(kMaxImageSide, kMaxImageSide);
    return true;
  }();
  (void)limits_set;
  try {
    StringIStream stream(bytes, path.string());
    Imf::InputFile file(stream);
    const Imath::Box2i window = file.header().dataWindow();
    const int64_t w64 = int64_t{window.max.x} - window.min.x + 1;
    const int64_t h64 = int64_t{window.max.y} - window.min.y + 1;
    if (w64 <= 0 || h64 <= 0) ThrowInputError("{}: EXR has an empty data window", path.string());
    if (w64 > kMaxImageSide || h64 > kMaxImageSide)
      ThrowInputError("{}: EXR data window of {} x {} pixels (at most {} per side)", path.string(),
                      w64, h64, kMaxImageSide);
    const int w = static_cast<int>(w64), h = static_cast<int>(h64);
    for (const std::string& name : channels) {
      if (!file.header().channels().findChannel(name)) {
        std::string have;
        for (auto it = file.header().channels().begin(); it != file.header().channels().end();
             ++it) {
          have += (have.empty() ? "" : ", ") + std::string(it.name());
        }
        ThrowInputError("{}: EXR has no channel \"{}\" (channels: {})", path.string(), name,
                        have.empty() ? "none" : have);
      }
    }
    Image<float> image(w, h, static_cast<int>(channels.size()), 0.0f);
    Imf::FrameBuffer buffer;
    const size_t xs = sizeof(float) * image.channels;
    const size_t ys = xs * w;
    for (size_t c = 0; c < channels.size(); ++c) {
      // Slices address absolute pixel coordinates: offset by the window origin.
      // In integers: the offset pointer lies outside the image (before it for a
      // positive origin), and forming it by pointer arithmetic is undefined
      // behaviour (UBSan pointer-overflow, found by fuzz_exr with min.x < 0:
      // fuzz/regression/exr/negative_window_origin).
      const uintptr_t origin =
          static_cast<uintptr_t>(static_cast<int64_t>(window.min.x) * static_cast<int64_t>(xs) +
                                 static_cast<int64_t>(window.min.y) * static_cast<int64_t>(ys));
      char* base =
          reinterpret_cast<char*>(reinterpret_cast<uintptr_t>(image.data.data() + c) - origin);
      buffer.insert(channels[c], Imf::Slice(Imf::FLOAT, base, xs, ys));
    }
    file.setFrameBuffer(buffer);
    file.readPixels(window.min.y, window.max.y);
    return image;
  } catch (const Iex::BaseExc& e) {
    ThrowInputError("{}: not a readable OpenEXR file: {}", path.string(), e.what());
  }
}

void WriteDepthExr(const fs::path& path, const DepthImage& depth) { WriteExr(path, depth, {"Z"}); }
DepthImage ReadDepthExr(const fs::path& path) { return ReadExr(path, {"Z"}); }

void WriteNocsExr(const fs::path& path, const Image<float>& nocs) {
  WriteExr(path, nocs, {"R", "G", "B"});
}
Image<float> ReadNocsExr(const fs::path& path) { return ReadExr(path, {"R", "G", "B"}); }

void WriteLabelPng16(const fs::path& path, const LabelImage& labels, int level) {
  if (labels.channels != 1 || labels.width <= 0 || labels.height <= 0) {
    ThrowInputError("{}: label PNG needs a non-empty 1-channel image ({}x{}x{})", path.string(),
                    labels.width, labels.height, labels.channels);
  }
  if (level < 0 || level > 9)
    ThrowInputError("{}: PNG level must be 0-9 (got {})", path.string(), level);
  WriteFileAtomic(path, EncodePng16(labels, level));
}

void CheckPngHeader(const std::string& bytes, const std::string& what) {
  // Signature, then the IHDR chunk: length, "IHDR", width, height (big-endian).
  if (bytes.size() < 24 || bytes.compare(0, 8, "\x89PNG\r\n\x1a\n", 8) != 0 ||
      bytes.compare(12, 4, "IHDR") != 0)
    ThrowInputError("{}: not a PNG file", what);
  auto be32 = [&](size_t at) {
    uint32_t v = 0;
    for (size_t k = 0; k < 4; ++k) v = (v << 8) | static_cast<uint8_t>(bytes[at + k]);
    return v;
  };
  const uint32_t w = be32(16), h = be32(20);
  if (w == 0 || h == 0 || w > kMaxImageSide || h > kMaxImageSide)
    ThrowInputError("{}: PNG of {} x {} pixels (at most {} per side)", what, w, h, kMaxImageSide);
}

LabelImage ReadLabelPng16(const fs::path& path) {
  const PngPixels png = ReadPngPixels(ReadFile(path), path.string());
  if (png.bit_depth != 16 || png.channels != 1) {
    ThrowInputError("{}: expected a 16-bit single-channel PNG (got {}-bit with {} channels)",
                    path.string(), png.bit_depth, png.channels);
  }
  LabelImage labels(png.width, png.height, 1, 0);
  std::memcpy(labels.data.data(), png.samples.data(), png.samples.size());
  return labels;
}

}  // namespace rbpsim::dataset
