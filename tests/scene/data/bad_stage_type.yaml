name: bad
sensor:
  stages:
    - type: kinect
    - type: salt_and_pepper
