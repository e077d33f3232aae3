#include "dataset/bop_models.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstring>
#include <sstream>
#include <vector>

#ifdef __SSE2__
#include <xmmintrin.h>
#endif

#include "core/error.h"

namespace rbpsim::dataset {

std::string EncodePly(const TriangleMesh& mesh, double scale_to_mm) {
  std::string out = fmt::format(
      "ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty float x\n"
      "property float y\nproperty float z\nelement face {}\n"
      "property list uchar int vertex_indices\nend_header\n",
      mesh.NumVertices(), mesh.NumFaces());
  const size_t header = out.size();
  out.resize(header + mesh.NumVertices() * 12 + mesh.NumFaces() * 13);
  char* p = out.data() + header;
  for (const Vec3f& v : mesh.vertices) {
    for (int k = 0; k < 3; ++k) {
      const float x = static_cast<float>(v[k] * scale_to_mm);
      std::memcpy(p, &x, 4);
      p += 4;
    }
  }
  for (const Vec3i& f : mesh.faces) {
    *p++ = 3;
    for (int k = 0; k < 3; ++k) {
      const int32_t i = f[k];
      std::memcpy(p, &i, 4);
      p += 4;
    }
  }
  return out;
}

TriangleMesh DecodePly(const std::string& bytes, const std::string& what) {
  const size_t end = bytes.find("end_header\n");
  if (bytes.rfind("ply", 0) != 0 || end == std::string::npos)
    ThrowInputError("{}: not a PLY file", what);
  std::istringstream header(bytes.substr(0, end));
  std::string line, format;
  size_t num_vertices = 0, num_faces = 0, vertex_props = 0;
  bool in_vertex = false;
  while (std::getline(header, line)) {
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "format") ls >> format;
    if (word == "element") {
      std::string name;
      size_t n;
      ls >> name >> n;
      in_vertex = name == "vertex";
      if (name == "vertex") num_vertices = n;
      if (name == "face") num_faces = n;
    }
    if (word == "property" && in_vertex) ++vertex_props;
  }
  TriangleMesh mesh;
  const char* p = bytes.data() + end + 11;
  const char* limit = bytes.data() + bytes.size();
  if (format == "binary_little_endian") {
    if (vertex_props != 3) ThrowInputError("{}: expected vertices with x, y, z float only", what);
    if (static_cast<size_t>(limit - p) < num_vertices * 12 + num_faces * 13)
      ThrowInputError("{}: truncated PLY", what);
    for (size_t i = 0; i < num_vertices; ++i, p += 12) {
      float xyz[3];
      std::memcpy(xyz, p, 12);
      mesh.vertices.emplace_back(xyz[0], xyz[1], xyz[2]);
    }
    for (size_t i = 0; i < num_faces; ++i) {
      if (*p != 3) ThrowInputError("{}: only triangle faces are supported", what);
      int32_t idx[3];
      std::memcpy(idx, p + 1, 12);
      mesh.faces.emplace_back(idx[0], idx[1], idx[2]);
      p += 13;
    }
  } else if (format == "ascii") {
    std::istringstream body(std::string(p, limit));
    for (size_t i = 0; i < num_vertices; ++i) {
      std::getline(body, line);
      std::istringstream ls(line);
      float x, y, z;
      if (!(ls >> x >> y >> z)) ThrowInputError("{}: bad vertex line {}", what, i);
      mesh.vertices.emplace_back(x, y, z);
    }
    for (size_t i = 0; i < num_faces; ++i) {
      int n, a, b, c;
      if (!(body >> n >> a >> b >> c) || n != 3) ThrowInputError("{}: bad face {}", what, i);
      mesh.faces.emplace_back(a, b, c);
    }
  } else {
    ThrowInputError("{}: unsupported PLY format \"{}\"", what, format);
  }
  mesh.Validate(what);
  return mesh;
}

namespace {

// The largest squared distance between two of `pts`, each computed as Eigen's
// squaredNorm of the float difference does (x² + (y² + z²)), so the result is
// bit for bit the scalar double loop's; squared distances are never NaN or
// -0 for finite points, so maxps and max order-free agree. 4 pairs per step:
// the scalar loop was most of ModelInfo and ~1.5 ms of a BOP frame.
float MaxSquaredDistance(const std::vector<Vec3f>& pts) {
  const size_t n = pts.size();
  std::vector<float> x(n), y(n), z(n);
  for (size_t i = 0; i < n; ++i) {
    x[i] = pts[i].x();
    y[i] = pts[i].y();
    z[i] = pts[i].z();
  }
  float best = 0;
  for (size_t i = 0; i < n; ++i) {
    size_t j = i + 1;
#ifdef __SSE2__
    const __m128 xi = _mm_set1_ps(x[i]), yi = _mm_set1_ps(y[i]), zi = _mm_set1_ps(z[i]);
    __m128 lanes = _mm_setzero_ps();
    for (; j + 4 <= n; j += 4) {
      const __m128 dx = _mm_sub_ps(xi, _mm_loadu_ps(&x[j]));
      const __m128 dy = _mm_sub_ps(yi, _mm_loadu_ps(&y[j]));
      const __m128 dz = _mm_sub_ps(zi, _mm_loadu_ps(&z[j]));
      const __m128 d =
          _mm_add_ps(_mm_mul_ps(dx, dx), _mm_add_ps(_mm_mul_ps(dy, dy), _mm_mul_ps(dz, dz)));
      lanes = _mm_max_ps(lanes, d);
    }
    alignas(16) float lane[4];
    _mm_store_ps(lane, lanes);
    for (float l : lane) best = std::max(best, l);
#endif
    for (; j < n; ++j) best = std::max(best, (pts[i] - pts[j]).squaredNorm());
  }
  return best;
}

}  // namespace

nlohmann::json ModelInfo(const TriangleMesh& mesh, Category category) {
  Vec3f lo, hi;
  mesh.Bounds(&lo, &hi);
  std::vector<Vec3f> pts;
  const size_t n = mesh.NumVertices();
  const size_t stride = std::max<size_t>(1, n / 400);
  for (size_t i = 0; i < n; i += stride) pts.push_back(mesh.vertices[i]);
  // The extreme vertices along each axis carry the diameter of box-like shapes.
  for (int k = 0; k < 3; ++k) {
    auto [mn, mx] =
        std::minmax_element(mesh.vertices.begin(), mesh.vertices.end(),
                            [k](const Vec3f& a, const Vec3f& b) { return a[k] < b[k]; });
    pts.push_back(*mn);
    pts.push_back(*mx);
  }
  const float d2 = MaxSquaredDistance(pts);
  nlohmann::json info = {
      {"diameter", std::sqrt(static_cast<double>(d2))},
      {"min_x", lo.x()},
      {"min_y", lo.y()},
      {"min_z", lo.z()},
      {"size_x", hi.x() - lo.x()},
      {"size_y", hi.y() - lo.y()},
      {"size_z", hi.z() - lo.z()},
  };
  const nlohmann::json y_axis = {{"axis", {0, 1, 0}}, {"offset", {0, 0, 0}}};
  if (IsYSymmetric(category)) info["symmetries_continuous"] = nlohmann::json::array({y_axis});
  if (category == Category::kCan) {
    info["symmetries_discrete"] =
        nlohmann::json::array({{1, 0, 0, 0, 0, -1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1}});
  }
  return info;
}

}  // namespace rbpsim::dataset
