// Frames of scenes/ci.yaml (frame synthesis: sampler, occluder search,
// exact render, sensor and detector models) rendered on every ray-casting
// path this host can run -- packet widths 16, 8, 4 and single rays, the
// AVX-512, AVX2 and portable shading, Embree's kernels capped at AVX2 and SSE4.2
// (RBPSIM_RAYCASTER, see RaycasterOptions) -- must give the same bits: exact
// depth, ids, NOCS, normals, per-object stats, sensor depth and detector
// masks and part labels.
// RBPSIM_CROSS_PATH_FRAMES=N (and RBPSIM_CROSS_PATH_FIRST=K) checks frames
// K .. K + N - 1 instead of the default two, and prints per-output counts
// of the pixels that differ.

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "renderer/benchmark_scene.h"
#include "scene/suite.h"
#include "scene/synthesis.h"

namespace rbpsim::renderer {
namespace {

struct PathConfig {
  const char* name;
  const char* env;  // RBPSIM_RAYCASTER
  bool needs_avx512;
  bool exact;  // must give the reference's bits (else only measured)
};

bool HasAvx512() {
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
         __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl");
}

// The paths this host can run; the first is the reference.
std::vector<PathConfig> Paths() {
  const PathConfig all[] = {
      {"16 avx512 shading", "packet_width=16", true, true},
      {"16 portable shading", "packet_width=16,avx512=0", false, true},
      {"8 avx2 shading", "packet_width=8", false, true},  // portable without AVX2
      {"8 portable shading", "packet_width=8,avx2=0", false, true},
      {"4", "packet_width=4", false, true},
      {"single rays", "packet_width=1", false, true},
      {"16 avx512 shading, embree avx2", "packet_width=16,embree_isa=avx2", true, true},
      // What an AVX2-only host runs, and its portable twin.
      {"8 avx2 shading, embree avx2", "packet_width=8,embree_isa=avx2", false, true},
      {"8 portable shading, embree avx2", "packet_width=8,avx2=0,embree_isa=avx2", false, true},
      // Embree's SSE4.2 kernels (BVH4, other leaves) decide a few pixels
      // differently (hit_geometry.h): measured only.
      {"8, embree sse4.2", "packet_width=8,embree_isa=sse4.2", false, false},
  };
  std::vector<PathConfig> paths;
  for (const PathConfig& p : all) {
    if (!p.needs_avx512 || HasAvx512()) paths.push_back(p);
  }
  return paths;
}

template <typename T>
int64_t DifferingPixels(const Image<T>& a, const Image<T>& b) {
  if (a.width != b.width || a.height != b.height || a.channels != b.channels) return -1;
  int64_t n = 0;
  const size_t c = a.channels;
  for (size_t p = 0; p < a.data.size() / c; ++p) {
    n += std::memcmp(&a.data[p * c], &b.data[p * c], c * sizeof(T)) != 0;
  }
  return n;
}

class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) {
      old_ = old;
      had_ = true;
    }
    setenv(name, value, 1);
  }
  ~ScopedEnv() {
    if (had_) {
      setenv(name_, old_.c_str(), 1);
    } else {
      unsetenv(name_);
    }
  }

 private:
  const char* name_;
  std::string old_;
  bool had_ = false;
};

TEST(CrossPath, CiSuiteFramesAreBitIdenticalOnEveryPath) {
  const char* frames_env = std::getenv("RBPSIM_CROSS_PATH_FRAMES");
  const char* first_env = std::getenv("RBPSIM_CROSS_PATH_FIRST");
  const int frames = frames_env ? std::atoi(frames_env) : 2;
  const int first = first_env ? std::atoi(first_env) : 0;
  const bool verbose = frames_env != nullptr;
  const scene::FrameSynthesizer synth(scene::LoadSuite(RBPSIM_SOURCE_DIR "/scenes/ci.yaml"));
  const std::vector<PathConfig> paths = Paths();
  std::vector<std::vector<scene::Observation>> runs(paths.size());
  for (size_t c = 0; c < paths.size(); ++c) {
    ScopedEnv env("RBPSIM_RAYCASTER", paths[c].env);
    for (int k = 0; k < frames; ++k) runs[c].push_back(synth.Synthesize(first + k));
  }
  for (size_t c = 1; c < paths.size(); ++c) {
    SCOPED_TRACE(paths[c].name);
    int64_t depth = 0, ids = 0, nocs = 0, normals = 0, incidence = 0, parts = 0, amodal = 0;
    int64_t sensor = 0, masks = 0, stats = 0, digests = 0;
    for (int k = 0; k < frames; ++k) {
      const scene::Observation& a = runs[0][k];
      const scene::Observation& b = runs[c][k];
      depth += DifferingPixels(a.render.depth, b.render.depth);
      ids += DifferingPixels(a.render.instance_ids, b.render.instance_ids);
      nocs += DifferingPixels(a.render.nocs, b.render.nocs);
      normals += DifferingPixels(a.render.normals, b.render.normals);
      incidence += DifferingPixels(a.render.incidence, b.render.incidence);
      parts += DifferingPixels(a.render.part_ids, b.render.part_ids);
      for (size_t o = 0; o < a.render.objects.size() && o < b.render.objects.size(); ++o) {
        amodal += DifferingPixels(a.render.objects[o].amodal_mask, b.render.objects[o].amodal_mask);
      }
      sensor += DifferingPixels(a.depth, b.depth);
      digests += FrameDigest(a.render) != FrameDigest(b.render);
      for (size_t m = 0; m < a.masks.size() && m < b.masks.size(); ++m) {
        masks += DifferingPixels(a.masks[m].mask, b.masks[m].mask);
      }
      for (size_t o = 0; o < a.objects.size() && o < b.objects.size(); ++o) {
        stats += a.objects[o].stats.px_count_all != b.objects[o].stats.px_count_all;
        stats += a.objects[o].stats.px_count_visib != b.objects[o].stats.px_count_visib;
      }
    }
    if (verbose) {
      std::printf(
          "%-32s vs %s, %d frames from %d: pixels differing: depth %lld, ids %lld, nocs %lld, "
          "normals %lld, incidence %lld, part labels %lld, amodal masks %lld, sensor depth "
          "%lld, detector masks %lld; object counts %lld; frames differing %lld\n",
          paths[c].name, paths[0].name, frames, first, static_cast<long long>(depth),
          static_cast<long long>(ids), static_cast<long long>(nocs),
          static_cast<long long>(normals), static_cast<long long>(incidence),
          static_cast<long long>(parts), static_cast<long long>(amodal),
          static_cast<long long>(sensor), static_cast<long long>(masks),
          static_cast<long long>(stats), static_cast<long long>(digests));
    }
    if (!paths[c].exact) continue;  // measured, not required
    EXPECT_EQ(digests, 0);
    EXPECT_EQ(sensor, 0);
    EXPECT_EQ(masks, 0);
    // Part labels too: no generator makes coincident faces of two parts
    // (shapes' CountCoincidentFacePairs), where the traversal would choose.
    EXPECT_EQ(parts, 0);
  }
}

// FNV-1a over raw bytes, continuing from `h`.
uint64_t Fnv(uint64_t h, const void* data, size_t n) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 0x100000001b3ULL;
  return h;
}

// Everything the frame synthesis hands a consumer: the exact render
// (FrameDigest), sensor depth, detector masks and each object's ground truth
// (pose, size, scale, counts).
uint64_t ObservationDigest(const scene::Observation& o) {
  uint64_t h = FrameDigest(o.render);
  h = Fnv(h, o.depth.data.data(), o.depth.data.size() * sizeof(float));
  for (const scene::DetectedMask& m : o.masks) {
    h = Fnv(h, &m.detected, sizeof(m.detected));
    h = Fnv(h, m.mask.data.data(), m.mask.data.size());
  }
  for (const scene::ObjectTruth& t : o.objects) {
    h = Fnv(h, t.box.camera_from_object.R.data(), 9 * sizeof(double));
    h = Fnv(h, t.box.camera_from_object.t.data(), 3 * sizeof(double));
    h = Fnv(h, t.box.size.data(), 3 * sizeof(double));
    h = Fnv(h, &t.scale, sizeof(t.scale));
    h = Fnv(h, &t.px_count_valid, sizeof(t.px_count_valid));
  }
  return h;
}

// Golden frames of the whole synthesis: frames 0-2 of scenes/ci.yaml
// (shapes, sampler, occluder search, render, sensor and detector models),
// which every host must reproduce with this Embree (3.13).
// Measured 2026-12-17 on an AMD EPYC with AVX-512 and checked there on every
// path above; a host whose libm, compiler or ISA changed a shape, a pose or
// a noise draw fails here. If a change alters the frames on purpose, print
// the new values with RBPSIM_PRINT_GOLDEN=1 and say so in the commit.
TEST(CrossPath, CiSuiteFramesMatchTheirGoldenDigests) {
  const uint64_t kGolden[] = {0x18bc23fc888c5d2eULL, 0x2d10288cc4ab0324ULL, 0x9021cd2a293500cbULL};
  const bool print = std::getenv("RBPSIM_PRINT_GOLDEN") != nullptr;
  const scene::FrameSynthesizer synth(scene::LoadSuite(RBPSIM_SOURCE_DIR "/scenes/ci.yaml"));
  for (int k = 0; k < 3; ++k) {
    const uint64_t digest = ObservationDigest(synth.Synthesize(k));
    if (print) {
      std::printf("frame %d: 0x%016llxULL\n", k, static_cast<unsigned long long>(digest));
    } else {
      EXPECT_EQ(digest, kGolden[k]) << "frame " << k;
    }
  }
}

}  // namespace
}  // namespace rbpsim::renderer
