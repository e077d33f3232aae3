#include "scene/segmentation.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/rng.h"
#include "scene/distance_transform.h"

namespace rbpsim::scene {
namespace {

// A 40x30 square of instance 1 at (50..89, 40..69) in a 160x120 frame.
struct Frame {
  LabelImage labels{160, 120, 1, 0};
  DepthImage depth{160, 120, 1, 2.0f};
  Frame() {
    for (int v = 40; v < 70; ++v)
      for (int u = 50; u < 90; ++u) {
        labels.at(u, v) = 1;
        depth.at(u, v) = 1.0f;
      }
  }
};

DetectedMask Detect(const Frame& f, const MaskErrorOptions& o, double level = 1.0,
                    uint64_t seed = 1, uint64_t frame = 0) {
  return SegmentationModel(o).Apply(f.labels, f.depth, {1}, level, seed, frame)[0];
}

TEST(DistanceTransform, MatchesBruteForce) {
  // Sparse to full grids, and the shapes where one pass has a single cell.
  struct Case {
    int w, h;
    double density;
  };
  Rng rng(5);
  for (const Case& c :
       {Case{37, 23, 0.03}, Case{37, 23, 0.001}, Case{37, 23, 0.3}, Case{37, 23, 1.0},
        Case{1, 29, 0.1}, Case{31, 1, 0.1}, Case{16, 16, 0.02}, Case{64, 3, 0.05}}) {
    std::vector<uint8_t> feature(c.w * c.h);
    for (auto& x : feature) x = rng.Bernoulli(c.density);
    const std::vector<float> d2 = SquaredDistanceTransform(feature, c.w, c.h);
    for (int y = 0; y < c.h; ++y) {
      for (int x = 0; x < c.w; ++x) {
        float best = 1e20f;
        for (int j = 0; j < c.h; ++j)
          for (int i = 0; i < c.w; ++i)
            if (feature[j * c.w + i])
              best = std::min<float>(best, (x - i) * (x - i) + (y - j) * (y - j));
        ASSERT_EQ(d2[y * c.w + x], best) << c.w << "x" << c.h << " at " << x << "," << y;
      }
    }
  }
  const std::vector<float> none =
      SquaredDistanceTransform(std::vector<uint8_t>(37 * 23, 0), 37, 23);
  for (float d : none) EXPECT_EQ(d, 1e20f);
}

TEST(Segmentation, LevelZeroOrIdentityPassesThrough) {
  Frame f;
  MaskErrorOptions o;
  o.dilate_min_px = o.dilate_max_px = 3;
  for (const DetectedMask& d :
       std::vector<DetectedMask>{Detect(f, o, 0.0), Detect(f, MaskErrorOptions{})}) {
    ASSERT_TRUE(d.detected);
    EXPECT_EQ(d.pixel_count, 40 * 30);
    for (size_t i = 0; i < f.labels.data.size(); ++i) ASSERT_EQ(d.mask.data[i], f.labels.data[i]);
  }
}

// Euclidean dilation of an a x b rectangle by k adds 2k(a+b) edge pixels plus
// the corner pixels within the quarter discs: k=1 -> none, k=2 -> (1,1) at each corner.
TEST(Segmentation, DilationAndErosionMatchClosedForm) {
  Frame f;
  MaskErrorOptions o;
  o.bleed_background_px = 0;
  o.dilate_min_px = o.dilate_max_px = 1;
  EXPECT_EQ(Detect(f, o).pixel_count, 40 * 30 + 2 * (40 + 30));
  o.dilate_min_px = o.dilate_max_px = 2;
  EXPECT_EQ(Detect(f, o).pixel_count, 40 * 30 + 4 * (40 + 30) + 4);
  o.dilate_min_px = o.dilate_max_px = 1;
  EXPECT_EQ(Detect(f, o, /*level=*/2.0).pixel_count,
            40 * 30 + 4 * (40 + 30) + 4);  // level scales k
  o.dilate_min_px = o.dilate_max_px = -1;
  EXPECT_EQ(Detect(f, o).pixel_count, 38 * 28);
  o.dilate_min_px = o.dilate_max_px = -3;
  EXPECT_EQ(Detect(f, o).pixel_count, 34 * 24);
  o.dilate_min_px = o.dilate_max_px = -20;  // eroded away: a missed detection
  EXPECT_FALSE(Detect(f, o).detected);
}

TEST(Segmentation, BleedsIntoObjectsBehindNotInFront) {
  Frame f;
  // Instance 2 behind (right neighbour), instance 3 in front (left neighbour).
  for (int v = 40; v < 70; ++v) {
    for (int u = 90; u < 110; ++u) {
      f.labels.at(u, v) = 2;
      f.depth.at(u, v) = 1.5f;
    }
    for (int u = 30; u < 50; ++u) {
      f.labels.at(u, v) = 3;
      f.depth.at(u, v) = 0.8f;
    }
  }
  MaskErrorOptions o;
  o.bleed_behind_px = 4;
  const DetectedMask d = Detect(f, o);
  int into_behind = 0, into_front = 0, into_background = 0;
  for (int v = 0; v < 120; ++v) {
    for (int u = 0; u < 160; ++u) {
      if (!d.mask.at(u, v) || f.labels.at(u, v) == 1) continue;
      const int label = f.labels.at(u, v);
      into_behind += label == 2;
      into_front += label == 3;
      into_background += label == 0;
    }
  }
  EXPECT_EQ(into_behind, 4 * 30);
  EXPECT_EQ(into_front, 0);
  EXPECT_EQ(into_background, 0);
  o = {};
  o.bleed_background_px = 2;
  const DetectedMask b = Detect(f, o);
  // Two background rows above and below over the 40 columns, plus the four
  // diagonal corner pixels at distance sqrt(2) (the sides are other objects).
  const int grown = b.pixel_count - 40 * 30;
  EXPECT_EQ(grown, 2 * 2 * 40 + 4);
}

TEST(Segmentation, MissRateMatchesProbability) {
  Frame f;
  MaskErrorOptions o;
  o.miss_prob = 0.25;
  int missed = 0;
  const int n = 4000;
  for (int i = 0; i < n; ++i) missed += !Detect(f, o, 1.0, 3, i).detected;
  EXPECT_NEAR(missed / double(n), 0.25, 5 * std::sqrt(0.25 * 0.75 / n));
  o.miss_prob = 0;
  o.min_visible_px = 40 * 30 + 1;
  EXPECT_FALSE(Detect(f, o).detected);
}

TEST(Segmentation, JitterWobblesTheBoundaryDeterministically) {
  Frame f;
  MaskErrorOptions o;
  o.jitter_px = 2.0;
  o.jitter_scale_px = 6;
  const DetectedMask a = Detect(f, o, 1.0, 4, 0), b = Detect(f, o, 1.0, 4, 0),
                     c = Detect(f, o, 1.0, 4, 1);
  EXPECT_EQ(a.mask.data, b.mask.data);
  EXPECT_NE(a.mask.data, c.mask.data);
  int inter = 0, uni = 0;
  for (size_t i = 0; i < f.labels.data.size(); ++i) {
    const bool gt = f.labels.data[i] == 1, pred = a.mask.data[i];
    inter += gt && pred;
    uni += gt || pred;
  }
  const double iou = double(inter) / uni;
  EXPECT_LT(iou, 0.97);  // visibly wrong boundary ...
  EXPECT_GT(iou, 0.6);   // ... on a mostly right mask
  // Zero-mean offsets: the area stays within 15% of the truth.
  EXPECT_NEAR(a.pixel_count, 1200, 180);
}

// The boundary wobble at a pixel does not depend on the box it is drawn
// over: one more pixel of the object at its box's corner (the box grows by
// one) leaves the detected mask as it was away from that pixel (issue 19:
// the noise field's nodes are anchored to the image and drawn per node).
TEST(Segmentation, OneMorePixelChangesTheMaskOnlyNearIt) {
  MaskErrorOptions o;
  o.dilate_min_px = -1;
  o.dilate_max_px = 1;
  o.jitter_px = 2;
  o.jitter_scale_px = 6;
  o.bleed_background_px = 1;
  Frame f, g;
  g.labels.at(49, 39) = 1;  // outside the 50..89 x 40..69 square: the box grows
  g.depth.at(49, 39) = 1.0f;
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    const DetectedMask a = Detect(f, o, 1.0, seed), b = Detect(g, o, 1.0, seed);
    ASSERT_TRUE(a.detected && b.detected);
    int far_differing = 0;
    for (int v = 0; v < 120; ++v) {
      for (int u = 0; u < 160; ++u) {
        if (std::abs(u - 49) <= 10 && std::abs(v - 39) <= 10) continue;
        far_differing += a.mask.at(u, v) != b.mask.at(u, v);
      }
    }
    EXPECT_EQ(far_differing, 0) << "seed " << seed;
  }
}

TEST(Segmentation, BadOptionsAreInputErrors) {
  MaskErrorOptions o;
  o.miss_prob = 1.5;
  EXPECT_THROW(SegmentationModel{o}, InputError);
  o = {};
  o.dilate_min_px = 3;
  o.dilate_max_px = 1;
  EXPECT_THROW(SegmentationModel{o}, InputError);
}

}  // namespace
}  // namespace rbpsim::scene
