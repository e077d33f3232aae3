name: bad
frames: many
