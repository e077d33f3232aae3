#include "shapes/mesh_import.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#include <cmath>

#include "core/error.h"
#include "shapes/mesh_topology.h"

namespace rbpsim::shapes {

void ImportOptions::Check() const {
  if (!(metres_per_unit > 0) || !std::isfinite(metres_per_unit)) {
    ThrowInputError("metres per unit {} must be > 0", metres_per_unit);
  }
}

ImportedMesh ImportMesh(const fs::path& path, const ImportOptions& options) {
  options.Check();
  const std::string what = path.string();
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) ThrowInputError("{}: no such file", what);
  Assimp::Importer importer;
  // Drop point and line primitives; keep degenerate triangles out.
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                              aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const aiScene* scene =
      importer.ReadFile(path.string(), aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                           aiProcess_PreTransformVertices | aiProcess_SortByPType);
  if (scene == nullptr) {
    ThrowInputError("{}: cannot import: {}", what, importer.GetErrorString());
  }
  ImportedMesh out;
  TriangleMesh& mesh = out.mesh;
  // PreTransformVertices has baked every node transform into the meshes.
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* am = scene->mMeshes[m];
    const int offset = static_cast<int>(mesh.vertices.size());
    for (unsigned i = 0; i < am->mNumVertices; ++i) {
      mesh.vertices.emplace_back(am->mVertices[i].x, am->mVertices[i].y, am->mVertices[i].z);
    }
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& face = am->mFaces[f];
      if (face.mNumIndices != 3) continue;
      mesh.faces.emplace_back(face.mIndices[0] + offset, face.mIndices[1] + offset,
                              face.mIndices[2] + offset);
    }
  }
  // Keep only vertices that triangles use (points/lines may have left others).
  std::vector<int> remap(mesh.vertices.size(), -1);
  std::vector<Vec3f> used;
  for (Vec3i& f : mesh.faces) {
    for (int k = 0; k < 3; ++k) {
      int& r = remap[f[k]];
      if (r < 0) {
        r = static_cast<int>(used.size());
        used.push_back(mesh.vertices[f[k]]);
      }
      f[k] = r;
    }
  }
  mesh.vertices = std::move(used);
  NormalizeToNocs(&mesh, what, &out.source_centre, &out.source_diag);
  Vec3d lo, hi;
  BoundsD(mesh.vertices, &lo, &hi);
  out.size = (hi - lo) * out.source_diag * options.metres_per_unit;
  return out;
}

ShapeInstance InstanceFromImport(const ImportedMesh& imported, Category category) {
  ShapeInstance inst;
  inst.category = category;
  inst.mesh = imported.mesh;
  inst.face_part.assign(inst.mesh.NumFaces(), kPartBody);
  inst.size = imported.size;
  inst.scale = imported.size.norm();
  return inst;
}

}  // namespace rbpsim::shapes
