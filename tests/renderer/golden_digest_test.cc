// Golden frames: digests (FrameDigest, FNV-1a over every output) of a few
// frames of the procedural benchmark scene, committed here, that every host
// must reproduce for this Embree version (3.13), whatever its ISA, packet
// width or shading path (depth and NOCS come from the hit triangle by one
// fixed double formula, ties by one rule: renderer/hit_geometry.h).
// Measured on an AMD EPYC with AVX-512 (16-wide packets, AVX-512 shading) and
// checked there on every forced path. If a change to the renderer changes
// frames on purpose, print the new values with
//   RBPSIM_PRINT_GOLDEN=1 build/tests/renderer/renderer_golden_digest_test
// and say so in the commit.

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <vector>

#include "renderer/benchmark_scene.h"
#include "renderer/primitive_meshes.h"
#include "renderer/raycaster.h"

namespace rbpsim::renderer {
namespace {

struct Golden {
  const char* name;
  uint64_t digest;
};

// The frames: the benchmark frame with all outputs and depth only, and a
// 250 x 170 crop with a part-labelled object and a box occluder.
std::vector<Frame> GoldenFrames(const RaycasterOptions& options) {
  Raycaster raycaster(options);
  BenchmarkScene bench = MakeBenchmarkScene(&raycaster);
  std::vector<Frame> frames;
  frames.push_back(raycaster.Render(bench.scene, bench.camera));
  frames.push_back(raycaster.Render(bench.scene, bench.camera, RenderOptions::DepthOnly()));
  TriangleMesh sphere = MakeBumpySphere(1.0, 0.05, 5, 60, 30);
  NormalizeToNocsFrame(&sphere);
  std::vector<uint16_t> parts(sphere.NumFaces());
  for (size_t f = 0; f < parts.size(); ++f) parts[f] = static_cast<uint16_t>(f % 3);
  ObjectInstance with_parts = bench.scene.objects[0];
  with_parts.mesh = raycaster.AddMesh(sphere, parts);
  with_parts.instance_id = 40;
  with_parts.camera_from_object.t += Vec3d(0.05, -0.02, -0.1);
  bench.scene.objects.push_back(with_parts);
  Pose box_pose = bench.scene.objects[1].camera_from_object;
  box_pose.t += Vec3d(0.03, 0.0, -0.08);
  bench.scene.supports.push_back(SupportPrimitive::Box(box_pose, Vec3d(0.08, 0.1, 0.04)));
  Camera cropped = bench.camera;
  cropped.width = 250;
  cropped.height = 170;
  cropped.cx = 100.3;
  cropped.cy = 60.7;
  frames.push_back(raycaster.Render(bench.scene, cropped));
  return frames;
}

const Golden kGolden[] = {
    {"benchmark frame, all outputs", 0xc8729202cc872fdbull},
    {"benchmark frame, depth only", 0x8b58679f69f3b2d2ull},
    {"crop with parts and a box", 0xcfd3b4b6e424a62full},
};

TEST(GoldenDigest, FramesMatchTheCommittedDigestsOnEveryPath) {
  const bool print = std::getenv("RBPSIM_PRINT_GOLDEN") != nullptr;
  std::vector<RaycasterOptions> paths(3);  // the host's default, 8-wide portable, single rays
  paths[1].packet_width = 8;
  paths[2].packet_width = 1;
  for (const RaycasterOptions& options : paths) {
    SCOPED_TRACE(options.packet_width);
    const std::vector<Frame> frames = GoldenFrames(options);
    ASSERT_EQ(frames.size(), std::size(kGolden));
    for (size_t i = 0; i < frames.size(); ++i) {
      const uint64_t digest = FrameDigest(frames[i]);
      if (print)
        std::printf("{\"%s\", 0x%016llxull},\n", kGolden[i].name,
                    static_cast<unsigned long long>(digest));
      EXPECT_EQ(digest, kGolden[i].digest) << kGolden[i].name;
    }
  }
}

}  // namespace
}  // namespace rbpsim::renderer
