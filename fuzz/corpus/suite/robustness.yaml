# The default robustness report: one factor at a time (sweep mode `each`)
# around a REAL275-like base, 16 frames per cell. Every object carries the
# cell's factor values, so the report plots accuracy against each factor.
name: robustness
seed: 7
frames: 16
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
    noise_level: [0, 0.5, 1, 2, 4]
    occlusion: [none, [0.7, 0.9], [0.5, 0.7], [0.3, 0.5], [0.1, 0.3]]
    family: [train, heldout]
    deform_strength: [0, 1, 2, 3]
    lid_angle_deg: [[30, 60], [60, 120], [120, 160]]
    mask_error: [0, 1, 2, 4]
