# Issue 14 ablation, row E5: scenes/train.yaml with its scene-level shape
# deformation off (objects.deformation.type none), so that, as in rbpsim coverage
# --aug none, the train-family shapes are the only shapes stage 2 sees.
name: train_none
seed: 1000
frames: 1000000
camera:
  preset: real275
objects:
  count: [2, 6]
  categories: all
  family: train
  deformation:
    type: none
    strength: 1.0
  triangles: 5000
table:
  size: [1.4, 1.0]
  spread: 0.28
camera_pose:
  distance: [0.5, 1.0]
  elevation_deg: [20, 70]
  roll_deg: [-8, 8]
occluders:
  probability: 0.3
  visib_fract: [0.4, 0.9]
sensor:
  preset: kinect_v1
segmentation:
  miss_prob: 0.0
  min_visible_px: 64
  dilate_px: [-2, 3]
  jitter_px: 1.5
  bleed_background_px: 2.0
  bleed_behind_px: 3.0
