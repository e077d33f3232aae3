name: bad
camera_pose:
  distance: [0.5, 0.9]
  radus: 0.3
