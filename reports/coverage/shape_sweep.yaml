# Accuracy against shape coverage (rbpsim coverage --estimator): the shape
# axes of scenes/robustness.yaml only (held-out family, A1/A2 strength beyond
# the training range, laptop lid angles), 8 frames per cell, on its base.
name: shape_sweep
seed: 7
frames: 8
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
  probability: 0.0
  visib_fract: [0.4, 0.7]
sensor:
  level: 1.0
  preset: kinect_v1
segmentation:
  level: 1.0
  miss_prob: 0.0
  min_visible_px: 64
  dilate_px: [-1, 2]
  jitter_px: 1.0
  bleed_background_px: 1.0
  bleed_behind_px: 2.0
sweep:
  mode: each
  axes:
    family: [train, heldout]
    deform_strength: [0, 1, 2, 3]
    lid_angle_deg: [[30, 60], [60, 120], [120, 160]]
