#include "coverage/preview.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/rng.h"
#include "shapes/generate.h"

namespace rbpsim::coverage {
namespace {

TEST(Base64, Rfc4648TestVectors) {
  EXPECT_EQ(Base64(""), "");
  EXPECT_EQ(Base64("f"), "Zg==");
  EXPECT_EQ(Base64("fo"), "Zm8=");
  EXPECT_EQ(Base64("foo"), "Zm9v");
  EXPECT_EQ(Base64("foob"), "Zm9vYg==");
  EXPECT_EQ(Base64("fooba"), "Zm9vYmE=");
  EXPECT_EQ(Base64("foobar"), "Zm9vYmFy");
  EXPECT_EQ(Base64(std::string("\xff\x00\x10", 3)), "/wAQ");
}

shapes::ShapeInstance Mug() {
  Rng rng(4);
  shapes::GeneratorOptions g;
  g.target_triangles = 2000;
  return shapes::Generate(Category::kMug, shapes::Family::kTrain, rng, g);
}

TEST(RenderPreview, ShapeIsCentredOnWhiteAndDeterministic) {
  const shapes::ShapeInstance mug = Mug();
  PreviewOptions o;
  o.size = 96;
  const Image<uint8_t> a = RenderPreview(mug.mesh, o);
  ASSERT_EQ(a.width, 96);
  ASSERT_EQ(a.channels, 3);
  // Corners are background (white); the centre pixel is the shape.
  for (const auto& [u, v] :
       {std::pair{0, 0}, std::pair{95, 0}, std::pair{0, 95}, std::pair{95, 95}})
    for (int c = 0; c < 3; ++c) EXPECT_EQ(a.at(u, v, c), 255);
  EXPECT_NE(a.at(48, 48, 0) + a.at(48, 48, 1) + a.at(48, 48, 2), 3 * 255);
  // The shape covers a sizeable share of the image but not all of it.
  int object = 0;
  for (int v = 0; v < 96; ++v)
    for (int u = 0; u < 96; ++u)
      object += a.at(u, v, 0) != 255 || a.at(u, v, 1) != 255 || a.at(u, v, 2) != 255;
  EXPECT_GT(object, 96 * 96 / 10);
  EXPECT_LT(object, 96 * 96 * 3 / 4);
  EXPECT_EQ(RenderPreview(mug.mesh, o).data, a.data);
  // Another view differs.
  o.azimuth_deg += 90;
  EXPECT_NE(RenderPreview(mug.mesh, o).data, a.data);
}

TEST(RenderPreview, PngDataUriDecodesToAPng) {
  PreviewOptions o;
  o.size = 32;
  const std::string uri = PngDataUri(RenderPreview(Mug().mesh, o));
  ASSERT_EQ(uri.rfind("data:image/png;base64,", 0), 0u);
  // "\x89PNG\r\n\x1a\n" in base64.
  EXPECT_EQ(uri.substr(22, 11), "iVBORw0KGgo");
}

TEST(RenderPreview, RejectsBadInput) {
  PreviewOptions o;
  o.size = 4;
  EXPECT_THROW(RenderPreview(Mug().mesh, o), InputError);
  EXPECT_THROW(RenderPreview(TriangleMesh{}), InputError);
}

}  // namespace
}  // namespace rbpsim::coverage
