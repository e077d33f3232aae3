# CI accuracy suite: a fixed, modest set of REAL275-like frames on which the
# regression gate compares metrics with reports/baseline/. Changing anything
# here changes the baseline.
name: ci
seed: 20221023
frames: 48
camera:
  preset: real275
objects:
  count: [3, 6]
  categories: all
  family: train
  deformation:
    type: none
  triangles: 6000
table:
  size: [1.4, 1.0]
  spread: 0.25
camera_pose:
  distance: [0.55, 0.95]
  elevation_deg: [25, 65]
  roll_deg: [-5, 5]
occluders:
  probability: 0.3
  visib_fract: [0.5, 0.8]
sensor:
  preset: kinect_v1
segmentation:
  miss_prob: 0.0
  min_visible_px: 64
  dilate_px: [-1, 1]
  jitter_px: 0.8
