# Issue 14 ablation: the held-out shape family under scenes/ci.yaml's conditions
# (REAL275-like poses, Kinect-like depth, detector-like masks). Only the name,
# objects.family (heldout) and frames (144, for tighter paired intervals) differ.
name: heldout
seed: 20221023
frames: 144
camera:
  preset: real275
objects:
  count: [3, 6]
  categories: all
  family: heldout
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
