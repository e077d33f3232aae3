#include "dataset/png_read.h"

#include <png.h>

#include <csetjmp>
#include <cstdio>
#include <cstring>

#include "core/error.h"
#include "dataset/image_io.h"

namespace rbpsim::dataset {
namespace {

// What the libpng callbacks share with ReadPngPixels. libpng reports errors
// by longjmp to the setjmp in DecodeInto; nothing between the two has a
// destructor (all C++ objects live in ReadPngPixels), so no destructor is skipped.
struct ReadState {
  const std::string* bytes = nullptr;
  size_t at = 0;
  char error[256] = "";
};

void ReadBytes(png_structp png, png_bytep out, png_size_t n) {
  auto* s = static_cast<ReadState*>(png_get_io_ptr(png));
  if (n > s->bytes->size() - s->at) png_error(png, "the file ends early");
  std::memcpy(out, s->bytes->data() + s->at, n);
  s->at += n;
}

void OnError(png_structp png, png_const_charp message) {
  auto* s = static_cast<ReadState*>(png_get_error_ptr(png));
  std::snprintf(s->error, sizeof s->error, "%s", message);
  png_longjmp(png, 1);
}

void OnWarning(png_structp, png_const_charp) {}  // e.g. unknown ancillary chunks: harmless

// The transformations that give PngPixels' layout; then the header's
// numbers as they come out of them.
void SetUpTransforms(png_structp png, png_infop info, PngPixels* out) {
  const int colour = png_get_color_type(png, info);
  const int depth = png_get_bit_depth(png, info);
  if (colour == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (colour == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  // Alpha, and the alpha that expanding a palette makes of its tRNS chunk.
  if ((colour & PNG_COLOR_MASK_ALPHA) || png_get_valid(png, info, PNG_INFO_tRNS))
    png_set_strip_alpha(png);
  if (depth == 16) png_set_swap(png);  // the file's big-endian samples in host order
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  out->width = static_cast<int>(png_get_image_width(png, info));
  out->height = static_cast<int>(png_get_image_height(png, info));
  out->channels = png_get_channels(png, info);
  out->bit_depth = png_get_bit_depth(png, info);
}

// 0 when the pixels were read, else libpng's error is in state->error.
// `rows` and `out` are sized here, between libpng calls that may longjmp:
// both belong to the caller, which destroys them whichever way this returns.
int DecodeInto(png_structp png, png_infop info, PngPixels* out, std::vector<png_bytep>* rows) {
  if (setjmp(png_jmpbuf(png))) return 1;
  png_read_info(png, info);
  SetUpTransforms(png, info, out);
  if ((out->channels != 1 && out->channels != 3) || (out->bit_depth != 8 && out->bit_depth != 16))
    png_error(png, "unsupported sample layout");
  const size_t row_bytes = png_get_rowbytes(png, info);
  out->samples.resize(row_bytes * static_cast<size_t>(out->height));
  rows->resize(out->height);
  for (int v = 0; v < out->height; ++v) (*rows)[v] = out->samples.data() + row_bytes * v;
  png_read_image(png, rows->data());
  png_read_end(png, nullptr);
  return 0;
}

}  // namespace

PngPixels ReadPngPixels(const std::string& bytes, const std::string& what) {
  CheckPngHeader(bytes, what);
  ReadState state;
  state.bytes = &bytes;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &state, OnError, OnWarning);
  if (png == nullptr) ThrowInputError("{}: cannot start the PNG decoder", what);
  png_infop info = png_create_info_struct(png);
  struct Destroy {
    png_structp* png;
    png_infop* info;
    ~Destroy() { png_destroy_read_struct(png, info, nullptr); }
  } destroy{&png, &info};
  if (info == nullptr) ThrowInputError("{}: cannot start the PNG decoder", what);
  png_set_read_fn(png, &state, ReadBytes);
  png_set_user_limits(png, kMaxImageSide, kMaxImageSide);
  PngPixels out;
  std::vector<png_bytep> rows;
  if (DecodeInto(png, info, &out, &rows) != 0)
    ThrowInputError("{}: not a readable PNG: {}", what, state.error);
  return out;
}

}  // namespace rbpsim::dataset
