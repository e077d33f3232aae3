name: bad
objects:
  meshes:
    - category: mug
      file: meshes/does_not_exist.obj
