name: bad
segmentation:
  miss_prob: 1.5
