name: bad
camera_pose:
  elevation_deg: [60, 20]
