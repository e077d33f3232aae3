// Bad input, empty results, determinism across runs and thread counts, and
// vertex updates of a stored mesh.

#include <gtest/gtest.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "core/error.h"
#include "core/log.h"
#include "renderer/benchmark_scene.h"
#include "renderer/primitive_meshes.h"
#include "renderer/raycaster.h"

namespace rbpsim::renderer {
namespace {

constexpr double kPi = 3.14159265358979323846;

RenderScene OneObject(MeshId mesh, const Vec3d& t) {
  RenderScene scene;
  ObjectInstance o;
  o.mesh = mesh;
  o.camera_from_object.t = t;
  scene.objects.push_back(o);
  return scene;
}

TEST(RaycasterApi, EmptySceneGivesAnEmptyFrame) {
  Raycaster raycaster;
  const Frame frame = raycaster.Render({}, Camera::Camera25());
  ASSERT_EQ(frame.depth.width, 640);
  for (float z : frame.depth.data) ASSERT_EQ(z, 0.0f);
  for (uint16_t id : frame.instance_ids.data) ASSERT_EQ(id, 0);
  EXPECT_TRUE(frame.objects.empty());
  EXPECT_EQ(raycaster.TraceBare({}, Camera::Camera25()), 0);
}

TEST(RaycasterApi, BadCameraAndSceneThrowInputError) {
  Raycaster raycaster;
  const MeshId sphere = raycaster.AddMesh(MakeUvSphere(0.05, 32, 16));
  Camera zero = Camera::Camera25();
  zero.width = 0;
  EXPECT_THROW(raycaster.Render({}, zero), InputError);
  Camera nan_focal = Camera::Camera25();
  nan_focal.fx = std::nan("");
  EXPECT_THROW(raycaster.Render({}, nan_focal), InputError);

  const Camera camera = Camera::Camera25();
  RenderScene scene = OneObject(sphere, Vec3d(0, 0, 0.5));
  scene.objects[0].camera_from_object.t.x() = std::numeric_limits<double>::infinity();
  EXPECT_THROW(raycaster.Render(scene, camera), InputError);
  scene = OneObject(sphere, Vec3d(0, 0, 0.5));
  scene.objects[0].camera_from_object.R(0, 0) = std::nan("");
  EXPECT_THROW(raycaster.Render(scene, camera), InputError);
  scene = OneObject(sphere, Vec3d(0, 0, 0.5));
  scene.objects[0].camera_from_object.R *= 2.0;  // not a rotation
  EXPECT_THROW(raycaster.Render(scene, camera), InputError);
  scene = OneObject(sphere + 1, Vec3d(0, 0, 0.5));
  EXPECT_THROW(raycaster.Render(scene, camera), InputError);
  scene = OneObject(sphere, Vec3d(0, 0, 0.5));
  scene.objects[0].scale = 0.0;
  EXPECT_THROW(raycaster.Render(scene, camera), InputError);
  scene = OneObject(sphere, Vec3d(0, 0, 0.5));
  scene.objects[0].instance_id = 0;
  EXPECT_THROW(raycaster.Render(scene, camera), InputError);
  scene = OneObject(sphere, Vec3d(0, 0, 0.5));
  scene.objects.push_back(scene.objects[0]);  // duplicate id 1
  EXPECT_THROW(raycaster.Render(scene, camera), InputError);
  scene = {};
  scene.supports.push_back(SupportPrimitive::Box(Pose(), Vec3d(0.1, -1.0, 0.1)));
  EXPECT_THROW(raycaster.Render(scene, camera), InputError);
  RenderOptions options;
  options.tile_size = 6;
  EXPECT_THROW(raycaster.Render({}, camera, options), InputError);
}

TEST(RaycasterApi, BadMeshesThrowAndDegenerateTrianglesNeverHit) {
  Raycaster raycaster;
  EXPECT_THROW(raycaster.AddMesh(TriangleMesh()), InputError);
  TriangleMesh nan_mesh = MakeUvSphere(0.05, 8, 4);
  nan_mesh.vertices[3].x() = std::nan("");
  EXPECT_THROW(raycaster.AddMesh(nan_mesh), InputError);
  TriangleMesh bad_index = MakeUvSphere(0.05, 8, 4);
  bad_index.faces[0][1] = 10000;
  EXPECT_THROW(raycaster.AddMesh(bad_index), InputError);
  EXPECT_THROW(raycaster.AddMesh(MakeUvSphere(0.05, 8, 4), {1, 2}), InputError);

  // Zero-area triangles (collinear and repeated vertices) are stored but never hit.
  TriangleMesh flat;
  flat.vertices = {Vec3f(-0.1f, 0, 0), Vec3f(0, 0, 0), Vec3f(0.1f, 0, 0), Vec3f(0, 0.1f, 0)};
  flat.faces = {Vec3i(0, 1, 2), Vec3i(3, 3, 3), Vec3i(1, 1, 3)};
  const MeshId id = raycaster.AddMesh(flat);
  const Frame frame = raycaster.Render(OneObject(id, Vec3d(0, 0, 0.5)), Camera::Camera25());
  for (float z : frame.depth.data) ASSERT_EQ(z, 0.0f);
  ASSERT_EQ(frame.objects.size(), 1u);
  EXPECT_EQ(frame.objects[0].px_count_all, 0);
  EXPECT_EQ(frame.objects[0].visib_fract, 0.0);
  EXPECT_TRUE(frame.objects[0].bbox_obj.empty());
}

TEST(RaycasterApi, ObjectBehindTheCameraIsEmpty) {
  Raycaster raycaster;
  const MeshId sphere = raycaster.AddMesh(MakeUvSphere(0.05, 32, 16));
  const Frame frame = raycaster.Render(OneObject(sphere, Vec3d(0, 0, -0.5)), Camera::Camera25());
  EXPECT_EQ(frame.objects[0].px_count_all, 0);
  EXPECT_EQ(frame.objects[0].px_count_visib, 0);
  // Straddling the camera plane: the amodal region is the enlarged image, no crash.
  const Frame straddle = raycaster.Render(OneObject(sphere, Vec3d(0, 0, 0.02)), Camera::Camera25());
  EXPECT_GT(straddle.objects[0].px_count_visib, 0);
  EXPECT_GE(straddle.objects[0].px_count_all, straddle.objects[0].px_count_visib);
}

template <typename T>
bool SameBytes(const Image<T>& a, const Image<T>& b) {
  // An image left empty (e.g. no normals asked for) has a null data(): memcmp
  // on it is undefined even for 0 bytes (UBSan, sanitized build).
  return a.width == b.width && a.height == b.height && a.data.size() == b.data.size() &&
         (a.data.empty() ||
          std::memcmp(a.data.data(), b.data.data(), a.data.size() * sizeof(T)) == 0);
}

// Pixels with depth: what TraceBare counts as hits.
int64_t TraceBareHits(const Frame& f) {
  int64_t n = 0;
  for (float z : f.depth.data) n += z > 0.0f;
  return n;
}

void ExpectIdentical(const Frame& a, const Frame& b) {
  EXPECT_TRUE(SameBytes(a.depth, b.depth));
  EXPECT_TRUE(SameBytes(a.instance_ids, b.instance_ids));
  EXPECT_TRUE(SameBytes(a.category_ids, b.category_ids));
  EXPECT_TRUE(SameBytes(a.nocs, b.nocs));
  EXPECT_TRUE(SameBytes(a.normals, b.normals));
  EXPECT_TRUE(SameBytes(a.incidence, b.incidence));
  ASSERT_EQ(a.objects.size(), b.objects.size());
  for (size_t k = 0; k < a.objects.size(); ++k) {
    EXPECT_EQ(a.objects[k].px_count_all, b.objects[k].px_count_all);
    EXPECT_EQ(a.objects[k].px_count_visib, b.objects[k].px_count_visib);
    EXPECT_TRUE(SameBytes(a.objects[k].amodal_mask, b.objects[k].amodal_mask));
  }
}

TEST(RaycasterApi, BitIdenticalAcrossRunsAndThreadCounts) {
  std::vector<Frame> frames;
  for (int threads : {1, 2, 3, 1}) {
    ThreadLimit limit(threads);
    Raycaster raycaster;  // built under the limit too
    const BenchmarkScene bench = MakeBenchmarkScene(&raycaster);
    frames.push_back(raycaster.Render(bench.scene, bench.camera));
    frames.push_back(raycaster.Render(bench.scene, bench.camera));
  }
  int64_t visible = 0;
  for (const ObjectStats& s : frames[0].objects) visible += s.px_count_visib;
  EXPECT_GT(visible, 20000);
  for (size_t i = 1; i < frames.size(); ++i) {
    SCOPED_TRACE(i);
    ExpectIdentical(frames[0], frames[i]);
  }
}

TEST(RaycasterApi, ConcurrentRendersEqualSerialOnes) {
  Raycaster raycaster;
  const BenchmarkScene bench = MakeBenchmarkScene(&raycaster);
  std::vector<RenderScene> scenes(4, bench.scene);
  for (size_t k = 0; k < scenes.size(); ++k) {
    for (ObjectInstance& o : scenes[k].objects) o.camera_from_object.t.y() += 0.01 * k;
  }
  std::vector<Frame> serial, parallel(scenes.size());
  for (const RenderScene& s : scenes) serial.push_back(raycaster.Render(s, bench.camera));
  tbb::parallel_for(size_t{0}, scenes.size(),
                    [&](size_t k) { parallel[k] = raycaster.Render(scenes[k], bench.camera); });
  for (size_t k = 0; k < scenes.size(); ++k) {
    SCOPED_TRACE(k);
    ExpectIdentical(serial[k], parallel[k]);
  }
}

// As in render's frame loop when another frame's write throws: TBB cancels
// the enclosing loop's task group while this render runs. The render must
// still fill every pixel and count every object (before its loops ran in
// their own task group, they stopped early and the frame kept stale or
// unset pixels, and the amodal sums read tile counts that never ran).
TEST(RaycasterApi, RenderInsideACancelledTaskGroupIsWhole) {
  ThreadLimit limit(2);
  Raycaster raycaster;
  BenchmarkScene bench = MakeBenchmarkScene(&raycaster);
  const Frame reference = raycaster.Render(bench.scene, bench.camera);
  Frame reused = reference;
  for (ObjectInstance& o : bench.scene.objects) o.camera_from_object.t.x() += 0.05;
  const Frame moved = raycaster.Render(bench.scene, bench.camera);
  Frame fresh, built_inside;
  tbb::task_group_context outer;
  tbb::parallel_for(
      0, 1,
      [&](int) {
        outer.cancel_group_execution();
        fresh = raycaster.Render(bench.scene, bench.camera);
        raycaster.RenderInto(bench.scene, bench.camera, {}, &reused);
        // Meshes uploaded (BVHs built) inside the cancelled group too.
        Raycaster inner;
        const BenchmarkScene inner_bench = MakeBenchmarkScene(&inner);
        built_inside = inner.Render(inner_bench.scene, inner_bench.camera);
      },
      outer);
  ExpectIdentical(moved, fresh);
  ExpectIdentical(moved, reused);
  ExpectIdentical(reference, built_inside);
}

// Every packet width (16, 8, 4, single rays) and Embree's AVX2 kernels give
// the same bits: depth and NOCS come from the hit triangle by one fixed
// formula (hit_geometry.h), ties at shared edges and vertices by one rule.
// (Embree's SSE4.2 kernels, a BVH4 of other leaves, decide a few silhouette
// pixels differently: not checked.) The benchmark scene with part labels
// on one object, a box occluder and a frame cropped so that objects are cut
// by the border. Before the fixed formula, 8- and 16-wide packets agreed
// on ids only up to 10 pixels and depth was not compared.
TEST(RaycasterApi, PacketWidthsAndEmbreeIsasGiveTheSameBits) {
  std::vector<RaycasterOptions> paths(5);
  paths[0].packet_width = 16;
  paths[1].packet_width = 8;
  paths[2].packet_width = 4;
  paths[3].packet_width = 1;
  paths[4].packet_width = 8;
  paths[4].embree_isa = "avx2";
  std::vector<Frame> frames;
  for (const RaycasterOptions& options : paths) {
    SCOPED_TRACE(options.packet_width);
    Raycaster raycaster(options);
    EXPECT_EQ(raycaster.PacketWidth(), options.packet_width);
    BenchmarkScene bench = MakeBenchmarkScene(&raycaster);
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
    frames.push_back(raycaster.Render(bench.scene, bench.camera));
    frames.push_back(raycaster.Render(bench.scene, cropped));
    frames.push_back(raycaster.Render(bench.scene, bench.camera, RenderOptions::DepthOnly()));
    EXPECT_EQ(raycaster.TraceBare(bench.scene, bench.camera), TraceBareHits(frames.back()));
  }
  for (size_t i = 3; i < frames.size(); ++i) {
    SCOPED_TRACE(i);
    ExpectIdentical(frames[i % 3], frames[i]);
    EXPECT_TRUE(SameBytes(frames[i % 3].part_ids, frames[i].part_ids));
    EXPECT_EQ(FrameDigest(frames[i % 3]), FrameDigest(frames[i]));
  }
}

// A vector path's packet code (AVX-512: 16-wide set-up, shading and amodal
// selection; AVX2: the same on 8 lanes) must give the same bits as the
// portable SSE code: part labels, a box occluder,
// objects cut by the image border (amodal pixels outside it), an image
// size that leaves ragged packets and tiles, and an image too wide for
// whole-row bands. `simd` runs the vector path, `portable` the portable code
// at the same width.
void ExpectVectorPathEqualsPortablePath(const RaycasterOptions& simd,
                                        const RaycasterOptions& portable) {
  std::vector<Frame> frames;
  for (int run = 0; run < 2; ++run) {
    Raycaster raycaster(run == 0 ? simd : portable);
    // Else the test would compare the portable path with itself.
    EXPECT_EQ(raycaster.UsesAvx512Shading() || raycaster.UsesAvx2Shading(), run == 0);
    BenchmarkScene bench = MakeBenchmarkScene(&raycaster);
    TriangleMesh sphere = MakeBumpySphere(1.0, 0.05, 5, 60, 30);
    NormalizeToNocsFrame(&sphere);
    std::vector<uint16_t> parts(sphere.NumFaces());
    for (size_t f = 0; f < parts.size(); ++f) parts[f] = static_cast<uint16_t>(f % 3);
    ObjectInstance with_parts = bench.scene.objects[0];
    with_parts.mesh = raycaster.AddMesh(sphere, parts);
    with_parts.instance_id = 40;
    with_parts.camera_from_object.t += Vec3d(0.05, -0.02, -0.1);
    bench.scene.objects.push_back(with_parts);
    // Many part labels (20): the amodal counts take the label-by-label path.
    for (size_t f = 0; f < parts.size(); ++f) parts[f] = static_cast<uint16_t>(f % 20);
    ObjectInstance many_parts = with_parts;
    many_parts.mesh = raycaster.AddMesh(sphere, parts);
    many_parts.instance_id = 41;
    many_parts.camera_from_object.t += Vec3d(-0.12, 0.0, 0.05);
    bench.scene.objects.push_back(many_parts);
    Pose box_pose = bench.scene.objects[1].camera_from_object;
    box_pose.t += Vec3d(0.03, 0.0, -0.08);
    bench.scene.supports.push_back(SupportPrimitive::Box(box_pose, Vec3d(0.08, 0.1, 0.04)));
    Camera camera = bench.camera;
    camera.width = 250;  // crops the frame: objects cut by the border
    camera.height = 170;
    camera.cx = 100.3;
    camera.cy = 60.7;
    frames.push_back(raycaster.Render(bench.scene, camera));
    frames.push_back(raycaster.Render(bench.scene, bench.camera));
    EXPECT_EQ(raycaster.TraceBare(bench.scene, camera), TraceBareHits(frames.end()[-2]));
    // Subsets of the outputs take other branches of the packet code.
    RenderOptions no_normals, nocs_only, labels_only;
    no_normals.normals = false;
    nocs_only.labels = nocs_only.normals = nocs_only.object_stats = false;
    labels_only.nocs = labels_only.normals = false;
    labels_only.tile_size = 32;
    for (const RenderOptions& o : {no_normals, nocs_only, labels_only}) {
      frames.push_back(raycaster.Render(bench.scene, camera, o));
    }
    // Wider than the whole-row bands allow (kMaxBandWidth, 1024 pixels): the
    // AVX-512 full pass then works in 128-pixel tiles.
    Camera wide = camera;
    wide.width = 1030;
    wide.height = 52;
    wide.cx = 0.5 * wide.width + 0.2;
    frames.push_back(raycaster.Render(bench.scene, wide));
  }
  int64_t outside = 0, part_pixels = 0;
  for (const ObjectStats& s : frames[0].objects) outside += s.px_count_all - s.px_count_visib;
  for (int64_t n : frames[1].objects.back().part_px_all) part_pixels += n;
  EXPECT_EQ(frames[1].objects.back().part_px_all.size(), 20u);
  EXPECT_GT(outside, 1000);  // amodal pixels hidden or outside the image
  EXPECT_GT(part_pixels, 100);
  ASSERT_EQ(frames.size(), 12u);
  EXPECT_FALSE(frames[2].nocs.empty());  // no normals
  EXPECT_TRUE(frames[2].normals.empty());
  EXPECT_TRUE(frames[3].instance_ids.empty());  // NOCS only
  EXPECT_FALSE(frames[3].nocs.empty());
  EXPECT_FALSE(frames[4].instance_ids.empty());  // labels only
  EXPECT_TRUE(frames[4].nocs.empty());
  EXPECT_GT(frames[5].objects.size(), 0u);
  for (size_t i = 0; i < 6; ++i) {
    SCOPED_TRACE(i);
    ExpectIdentical(frames[i], frames[i + 6]);
    EXPECT_TRUE(SameBytes(frames[i].part_ids, frames[i + 6].part_ids));
    EXPECT_EQ(FrameDigest(frames[i]), FrameDigest(frames[i + 6]));
  }
}

TEST(RaycasterApi, Avx512PathEqualsPortablePath) {
  // The condition Raycaster uses to take the AVX-512 path: without it both
  // runs would take the portable path and compare it with itself.
  if (!(__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
        __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl")))
    GTEST_SKIP() << "this CPU lacks AVX-512 F/BW/DQ/VL: only the portable path can run";
  RaycasterOptions simd, portable;
  simd.packet_width = portable.packet_width = 16;
  portable.avx512 = false;
  ExpectVectorPathEqualsPortablePath(simd, portable);
}

// The AVX2 packet code (8-wide set-up, shading, amodal selection and
// packing), the path of CPUs without AVX-512, against the portable code.
TEST(RaycasterApi, Avx2PathEqualsPortablePath) {
  if (!__builtin_cpu_supports("avx2"))
    GTEST_SKIP() << "this CPU lacks AVX2: only the portable path can run";
  RaycasterOptions simd, portable;
  simd.packet_width = portable.packet_width = 8;
  portable.avx2 = false;
  ExpectVectorPathEqualsPortablePath(simd, portable);
}

TEST(RaycasterApi, UpdatedVerticesAreRendered) {
  Raycaster raycaster;
  TriangleMesh sphere = MakeUvSphere(0.03, 128, 64);
  const MeshId id = raycaster.AddMesh(sphere);
  const Camera camera = Camera::Camera25();
  const Vec3d centre(0, 0, 0.6);
  auto area = [&](double r) {
    const double R = camera.fx * r / std::sqrt(centre.squaredNorm() - r * r);
    return kPi * R * R;
  };
  const RenderScene scene = OneObject(id, centre);
  const Frame before = raycaster.Render(scene, camera);
  EXPECT_NEAR(before.objects[0].px_count_visib, area(0.03), 0.01 * area(0.03));
  for (Vec3f& v : sphere.vertices) v *= 2.0f;
  raycaster.UpdateMeshVertices(id, sphere.vertices);
  const Frame after = raycaster.Render(scene, camera);
  EXPECT_NEAR(after.objects[0].px_count_visib, area(0.06), 0.01 * area(0.06));
  EXPECT_NEAR(after.depth.at(319, 239), 0.6 - 0.06, 1e-4);
  EXPECT_EQ(after.objects[0].px_count_all, after.objects[0].px_count_visib);
  EXPECT_THROW(raycaster.UpdateMeshVertices(id, {Vec3f::Zero()}), InputError);
  EXPECT_THROW(raycaster.UpdateMeshVertices(id + 5, sphere.vertices), InputError);
}

TEST(RaycasterApi, RenderIntoReusedFrameEqualsFreshRender) {
  Raycaster raycaster;
  BenchmarkScene bench = MakeBenchmarkScene(&raycaster);
  Frame reused;
  raycaster.RenderInto(bench.scene, bench.camera, {}, &reused);
  // Move everything and drop an object: every stale pixel must be overwritten.
  for (ObjectInstance& o : bench.scene.objects) o.camera_from_object.t.x() += 0.05;
  bench.scene.objects.pop_back();
  raycaster.RenderInto(bench.scene, bench.camera, {}, &reused);
  ExpectIdentical(reused, raycaster.Render(bench.scene, bench.camera));
  EXPECT_EQ(reused.objects.size(), 5u);
  // Switching options drops the outputs not asked for.
  raycaster.RenderInto(bench.scene, bench.camera, RenderOptions::DepthOnly(), &reused);
  EXPECT_TRUE(reused.nocs.empty());
  EXPECT_TRUE(reused.objects.empty());
}

TEST(RaycasterApi, OddImageSizesCoverEveryPixel) {
  // 37 x 23 is not a multiple of the 4x4 packet or the 16x16 tile.
  Raycaster raycaster;
  Camera camera{40.0, 41.0, 18.3, 11.7, 37, 23};
  RenderScene scene;
  scene.supports.push_back(SupportPrimitive::Background(2.0, 1.0, 1.0));
  for (int tile : {4, 16, 32}) {
    RenderOptions options;
    options.tile_size = tile;
    const Frame frame = raycaster.Render(scene, camera, options);
    ASSERT_EQ(frame.depth.width, 37);
    for (float z : frame.depth.data) ASSERT_NEAR(z, 2.0f, 1e-5f);
  }
}

TEST(RaycasterApi, DepthOnlyMatchesFullRenderDepth) {
  Raycaster raycaster;
  const BenchmarkScene bench = MakeBenchmarkScene(&raycaster);
  const Frame depth = raycaster.Render(bench.scene, bench.camera, RenderOptions::DepthOnly());
  const Frame all = raycaster.Render(bench.scene, bench.camera);
  EXPECT_TRUE(SameBytes(depth.depth, all.depth));
  EXPECT_TRUE(depth.instance_ids.empty());
  EXPECT_TRUE(depth.objects.empty());
  int64_t hits = 0;
  for (float z : depth.depth.data) hits += z > 0;
  EXPECT_EQ(hits, raycaster.TraceBare(bench.scene, bench.camera));
}

// A camera cropped to a pixel box (principal point moved by whole pixels)
// casts the full camera's rays there: the window of the full render, bit for
// bit (the occluder search renders its candidates this way).
TEST(RaycasterApi, CroppedCameraRendersTheFullFramesWindow) {
  Raycaster raycaster;
  const BenchmarkScene bench = MakeBenchmarkScene(&raycaster);
  const Frame full = raycaster.Render(bench.scene, bench.camera);
  int checked = 0;
  for (const ObjectStats& s : full.objects) {
    const PixelBox& b = s.bbox_visib;
    if (b.empty()) continue;
    Camera crop = bench.camera;
    crop.cx -= b.x;
    crop.cy -= b.y;
    crop.width = b.w;
    crop.height = b.h;
    const Frame window = raycaster.Render(bench.scene, crop);
    int64_t own = 0;
    for (int v = 0; v < b.h; ++v) {
      for (int u = 0; u < b.w; ++u) {
        const float a = full.depth.at(b.x + u, b.y + v), c = window.depth.at(u, v);
        ASSERT_EQ(std::memcmp(&a, &c, sizeof a), 0) << u << "," << v;
        ASSERT_EQ(full.instance_ids.at(b.x + u, b.y + v), window.instance_ids.at(u, v));
        for (int k = 0; k < 3; ++k)
          ASSERT_EQ(full.nocs.at(b.x + u, b.y + v, k), window.nocs.at(u, v, k));
        own += window.instance_ids.at(u, v) == s.instance_id;
      }
    }
    EXPECT_EQ(own, s.px_count_visib);  // every visible pixel of the object is in its box
    ++checked;
  }
  EXPECT_EQ(checked, 6);
}

}  // namespace
}  // namespace rbpsim::renderer
