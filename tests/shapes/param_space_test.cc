// The parameter tables read by name (param_space.h): every generator field
// is bound to its table row by name, and the shapes are the same bit for bit
// as when the generators read p[0] ... p[9] by position.

#include "shapes/param_space.h"

#include <gtest/gtest.h>

#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <string>

#include "shapes/generate.h"

namespace rbpsim::shapes {
namespace {

TEST(ParamSpace, EveryRowIsFoundByItsName) {
  for (Category c : kAllCategories) {
    const auto& specs = ParamSpecs(c);
    std::set<std::string> names;
    for (size_t i = 0; i < specs.size(); ++i) {
      EXPECT_TRUE(names.insert(specs[i].name).second) << CategoryName(c) << " " << specs[i].name;
      EXPECT_EQ(ParamIndex(c, specs[i].name), static_cast<int>(i));
    }
    EXPECT_EQ(ParamIndex(c, "no_such_parameter"), -1);
  }
}

// A vector whose entry i is 100 + i: a field read from the wrong row shows.
std::vector<double> Ramp(Category c) {
  std::vector<double> v;
  for (size_t i = 0; i < ParamSpecs(c).size(); ++i) v.push_back(100.0 + i);
  return v;
}

double At(Category c, const char* name) { return 100.0 + ParamIndex(c, name); }

TEST(ParamSpace, StructFieldsComeFromTheirNamedRows) {
  // Read*Params reads every row exactly once (else RBPSIM_CHECK aborts), so
  // one field per struct, first and last rows among them, pins the binding.
  EXPECT_EQ(ReadBottleParams(Ramp(Category::kBottle)).neck_radius,
            At(Category::kBottle, "neck_radius"));
  EXPECT_EQ(ReadBottleParams(Ramp(Category::kBottle)).cap_radius,
            At(Category::kBottle, "cap_radius"));
  EXPECT_EQ(ReadBowlParams(Ramp(Category::kBowl)).wall_exponent,
            At(Category::kBowl, "wall_exponent"));
  EXPECT_EQ(ReadCameraParams(Ramp(Category::kCamera)).lens_front_ratio,
            At(Category::kCamera, "lens_front_ratio"));
  EXPECT_EQ(ReadCanParams(Ramp(Category::kCan)).radius, At(Category::kCan, "radius"));
  EXPECT_EQ(ReadLaptopParams(Ramp(Category::kLaptop)).opening_angle_deg,
            At(Category::kLaptop, "opening_angle_deg"));
  EXPECT_EQ(ReadMugParams(Ramp(Category::kMug)).handle_center_y,
            At(Category::kMug, "handle_center_y"));
}

TEST(ParamSpaceDeathTest, WrongLengthIsAProgrammingError) {
  EXPECT_DEATH(ReadMugParams({0.5, 0.9}), "");
}

// 64-bit FNV-1a over the vertices, faces and face parts of a mesh.
uint64_t MeshDigest(const ShapeInstance& inst) {
  uint64_t h = 1469598103934665603ULL;
  auto add = [&h](const void* data, size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ULL;
  };
  for (const Vec3f& v : inst.mesh.vertices) add(v.data(), 3 * sizeof(float));
  for (const Vec3i& f : inst.mesh.faces) add(f.data(), 3 * sizeof(int));
  add(inst.face_part.data(), inst.face_part.size() * sizeof(inst.face_part[0]));
  return h;
}

// Instance 0 of each category and family at the default options. Measured
// on an AMD EPYC (Zen 5) when the generators moved from p[i] to the named
// structs, and equal to what the p[i] code (main e263d41) gives. A change that alters shapes on
// purpose prints the new values with
//   RBPSIM_PRINT_GOLDEN=1 build/tests/shapes/shapes_param_space_test
// and says so in its commit (it changes priors, datasets and the gate too).
struct GoldenShape {
  Category category;
  Family family;
  uint64_t digest;
};
const GoldenShape kGolden[] = {
    {Category::kBottle, Family::kTrain, 0xf37d229818dff278ULL},
    {Category::kBottle, Family::kHeldOut, 0xcb62a44674b39716ULL},
    {Category::kBowl, Family::kTrain, 0x17319ad8ccaf64e5ULL},
    {Category::kBowl, Family::kHeldOut, 0x943259db3b35d039ULL},
    {Category::kCamera, Family::kTrain, 0x8f1ef7aeb269046cULL},
    {Category::kCamera, Family::kHeldOut, 0xfdd36d4f0fd4f616ULL},
    {Category::kCan, Family::kTrain, 0x5dd2e032fc2d87a5ULL},
    {Category::kCan, Family::kHeldOut, 0xa2f3b2615ebd21f0ULL},
    {Category::kLaptop, Family::kTrain, 0x5ce247167b30c381ULL},
    {Category::kLaptop, Family::kHeldOut, 0x1bb56c483759d62fULL},
    {Category::kMug, Family::kTrain, 0x620e7c3004576f99ULL},
    {Category::kMug, Family::kHeldOut, 0x64350dc9aea4267aULL},
};

TEST(ParamSpace, GeneratedShapesMatchTheirGoldenDigests) {
  const bool print = std::getenv("RBPSIM_PRINT_GOLDEN") != nullptr;
  int checked = 0;
  for (Category c : kAllCategories) {
    for (Family f : {Family::kTrain, Family::kHeldOut}) {
      Rng rng = Rng::Derive(2026, {static_cast<uint64_t>(CategoryId(c)), static_cast<uint64_t>(f)});
      const uint64_t digest = MeshDigest(Generate(c, f, rng));
      if (print) {
        std::string name(CategoryName(c));
        name[0] = static_cast<char>(std::toupper(name[0]));
        std::printf("    {Category::k%s, Family::%s, 0x%016llxULL},\n", name.c_str(),
                    f == Family::kTrain ? "kTrain" : "kHeldOut",
                    static_cast<unsigned long long>(digest));
        continue;
      }
      for (const GoldenShape& g : kGolden) {
        if (g.category != c || g.family != f) continue;
        EXPECT_EQ(digest, g.digest) << CategoryName(c) << " " << FamilyName(f);
        ++checked;
      }
    }
  }
  if (!print) {
    EXPECT_EQ(checked, 2 * kNumCategories);
  }
}

}  // namespace
}  // namespace rbpsim::shapes
