name: meshes
objects:
  meshes:
    - category: mug
      file: meshes/tetra.obj
