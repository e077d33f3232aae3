name: tiny
seed: 3
frames: 2
camera:
  K: [22, 22, 12, 9]
  width: 24
  height: 18
objects:
  count: [2, 2]
  categories: [mug, bottle]
  triangles: 500
camera_pose:
  distance: [0.7, 0.8]
