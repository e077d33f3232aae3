# Issue 14 ablation: meshes loaded from files under scenes/ci.yaml's conditions.
# The 30 held-out-family meshes are not committed; write them next to this file with
#   rbpsim shapes --family heldout --count 5 --seed 5 --out reports/ablation/meshes
# (instances 0-1 are the 12 meshes of MODEL.md's "meshes loaded from files" figure).
# Only the name, objects.meshes and frames (96) differ from ci.yaml.
name: meshes
seed: 20221023
frames: 96
camera:
  preset: real275
objects:
  meshes:
    - {category: bottle, file: meshes/bottle_heldout_0000.glb}
    - {category: bottle, file: meshes/bottle_heldout_0001.glb}
    - {category: bottle, file: meshes/bottle_heldout_0002.glb}
    - {category: bottle, file: meshes/bottle_heldout_0003.glb}
    - {category: bottle, file: meshes/bottle_heldout_0004.glb}
    - {category: bowl, file: meshes/bowl_heldout_0000.glb}
    - {category: bowl, file: meshes/bowl_heldout_0001.glb}
    - {category: bowl, file: meshes/bowl_heldout_0002.glb}
    - {category: bowl, file: meshes/bowl_heldout_0003.glb}
    - {category: bowl, file: meshes/bowl_heldout_0004.glb}
    - {category: camera, file: meshes/camera_heldout_0000.glb}
    - {category: camera, file: meshes/camera_heldout_0001.glb}
    - {category: camera, file: meshes/camera_heldout_0002.glb}
    - {category: camera, file: meshes/camera_heldout_0003.glb}
    - {category: camera, file: meshes/camera_heldout_0004.glb}
    - {category: can, file: meshes/can_heldout_0000.glb}
    - {category: can, file: meshes/can_heldout_0001.glb}
    - {category: can, file: meshes/can_heldout_0002.glb}
    - {category: can, file: meshes/can_heldout_0003.glb}
    - {category: can, file: meshes/can_heldout_0004.glb}
    - {category: laptop, file: meshes/laptop_heldout_0000.glb}
    - {category: laptop, file: meshes/laptop_heldout_0001.glb}
    - {category: laptop, file: meshes/laptop_heldout_0002.glb}
    - {category: laptop, file: meshes/laptop_heldout_0003.glb}
    - {category: laptop, file: meshes/laptop_heldout_0004.glb}
    - {category: mug, file: meshes/mug_heldout_0000.glb}
    - {category: mug, file: meshes/mug_heldout_0001.glb}
    - {category: mug, file: meshes/mug_heldout_0002.glb}
    - {category: mug, file: meshes/mug_heldout_0003.glb}
    - {category: mug, file: meshes/mug_heldout_0004.glb}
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
