# Smoke suite: a handful of frames that exercise every stage in seconds.
# `rbpsim render --scene scenes/smoke.yaml --out /tmp/smoke`
name: smoke
seed: 1
frames: 4
camera:
  preset: real275
objects:
  count: [3, 5]
  categories: all
  family: train
  deformation:
    type: nonlinear
  triangles: 4000
table:
  size: [1.4, 1.0]
  spread: 0.22
camera_pose:
  distance: [0.6, 0.9]
  elevation_deg: [30, 60]
  roll_deg: [-5, 5]
occluders:
  probability: 0.5
  visib_fract: [0.4, 0.7]
sensor:
  preset: kinect_v1
segmentation:
  miss_prob: 0.02
  min_visible_px: 64
  dilate_px: [-1, 2]
  jitter_px: 1.0
  bleed_background_px: 1.0
  bleed_behind_px: 2.0
