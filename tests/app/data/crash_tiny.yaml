# A small, fast suite for tests/app/crash_safety_test.cc: 2 cells x 3 frames of
# 160 x 120 images (render, eval and train are killed and rerun on it).
name: crash_tiny
seed: 5
frames: 3
camera:
  K: [150, 150, 80, 60]
  width: 160
  height: 120
objects:
  count: [2, 3]
  categories: [mug, bottle, bowl]
  triangles: 800
camera_pose:
  distance: [0.55, 0.7]
occluders:
  probability: 0.5
sensor:
  preset: kinect_v1
sweep:
  axes:
    noise_level: [0.5, 1]
