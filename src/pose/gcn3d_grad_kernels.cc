#include "pose/gcn3d_grad_kernels.h"

#include <algorithm>
#include <limits>
#include <vector>

namespace rbpsim::pose {
namespace {

// max_k over the K neighbours of ReLU(<dir_k, u_c>) (· rows[k][c] when rows is
// given), with the first winning k. Loops run over c (restrict, vectorised).
template <typename T>
void SupportArgmax(int K, int C, const T* dirs, const T* __restrict ux, const T* __restrict uy,
                   const T* __restrict uz, const T* const* rows, T* __restrict best,
                   int32_t* __restrict arg) {
  for (int c = 0; c < C; ++c) {
    best[c] = -std::numeric_limits<T>::infinity();
    arg[c] = 0;
  }
  for (int k = 0; k < K; ++k) {
    const T dx = dirs[3 * k], dy = dirs[3 * k + 1], dz = dirs[3 * k + 2];
    const T* __restrict f = rows ? rows[k] : nullptr;
    for (int c = 0; c < C; ++c) {
      const T theta = std::max(dx * ux[c] + dy * uy[c] + dz * uz[c], T(0));
      const T value = f ? theta * f[c] : theta;
      const bool wins = value > best[c];  // strict: ties keep the first k
      best[c] = wins ? value : best[c];
      arg[c] = wins ? k : arg[c];
    }
  }
}

// Everything one row's backward needs about its neighbourhood.
template <typename T>
struct RowGeometry {
  std::vector<T> dirs, norms, grad_dirs;
  explicit RowGeometry(int K) : dirs(3 * K), norms(K), grad_dirs(3 * K) {}
};

// F.normalize backward: d = o / max(|o|, eps), o = q - p; grad_o =
// (g - d (d·g)) / |o| when |o| > eps, else g / eps (clamp_min passes no
// gradient to the norm). Scatters +grad_o to the neighbour and -grad_o to the centre.
template <typename T>
void DirectionsToVertices(const GcnShape& shape, const int64_t* neighbors, int64_t row,
                          const RowGeometry<T>& g, T* grad_vertices) {
  const int64_t batch_row0 = (row / shape.vertices) * shape.vertices;
  const int64_t* nbr = neighbors + row * shape.neighbors;
  T* gp = grad_vertices + row * 3;
  for (int k = 0; k < shape.neighbors; ++k) {
    const T* d = &g.dirs[3 * k];
    const T* gd = &g.grad_dirs[3 * k];
    T go[3];
    if (g.norms[k] > T(1e-12)) {
      const T dot = d[0] * gd[0] + d[1] * gd[1] + d[2] * gd[2];
      for (int i = 0; i < 3; ++i) go[i] = (gd[i] - d[i] * dot) / g.norms[k];
    } else {
      for (int i = 0; i < 3; ++i) go[i] = gd[i] / T(1e-12);
    }
    T* gq = grad_vertices + (batch_row0 + nbr[k]) * 3;
    for (int i = 0; i < 3; ++i) {
      gq[i] += go[i];
      gp[i] -= go[i];
    }
  }
}

// One row's backward through Σ_s max_k ReLU(cos_{k,s,c}) · f_{k,s,c} (f = 1 for
// Conv_surface: features == nullptr). Only the winning k of each (s, c) gets a
// gradient, and only where cos > 0 (ReLU's gradient at 0 is 0, as in torch).
template <typename T>
void RowBackward(const GcnShape& shape, const int64_t* neighbors, const T* directions,
                 const T* features, int64_t stride, int64_t batch_row0, const uint8_t* argmax,
                 const T* grad_out, int64_t row, RowGeometry<T>& geo, T* grad_directions,
                 T* grad_features) {
  const int K = shape.neighbors, S = shape.supports, C = shape.channels;
  const int64_t SC = static_cast<int64_t>(S) * C;
  const int64_t* nbr = neighbors + row * K;
  const uint8_t* arg = argmax + row * SC;
  const T* g = grad_out + row * C;
  std::fill(geo.grad_dirs.begin(), geo.grad_dirs.end(), T(0));
  for (int s = 0; s < S; ++s) {
    for (int c = 0; c < C; ++c) {
      const int64_t sc = static_cast<int64_t>(s) * C + c;
      const int k = arg[sc];
      const T* d = &geo.dirs[3 * k];
      const T ux = directions[sc], uy = directions[SC + sc], uz = directions[2 * SC + sc];
      const T cosine = d[0] * ux + d[1] * uy + d[2] * uz;
      if (!(cosine > T(0)) || g[c] == T(0)) continue;
      T weight = g[c];  // d out / d cos
      if (features) {
        const int64_t at = (batch_row0 + nbr[k]) * stride + C + sc;
        grad_features[at] += g[c] * cosine;
        weight *= features[at];
      }
      grad_directions[sc] += weight * d[0];
      grad_directions[SC + sc] += weight * d[1];
      grad_directions[2 * SC + sc] += weight * d[2];
      T* gd = &geo.grad_dirs[3 * k];
      gd[0] += weight * ux;
      gd[1] += weight * uy;
      gd[2] += weight * uz;
    }
  }
}

template <typename T>
void BackwardRows(const GcnShape& shape, const T* vertices, const int64_t* neighbors,
                  const T* directions, const T* features, const uint8_t* argmax, const T* grad_out,
                  int64_t b, T* grad_directions, T* grad_vertices, T* grad_features) {
  const int C = shape.channels;
  const int64_t stride = static_cast<int64_t>(shape.supports + 1) * C;
  const int64_t row0 = b * shape.vertices;
  RowGeometry<T> geo(shape.neighbors);
  for (int64_t row = row0; row < row0 + shape.vertices; ++row) {
    NeighborDirections(shape, vertices, neighbors, row, geo.dirs.data(), geo.norms.data());
    if (features) {  // the centre term: out[row, c] += features[row, c]
      const T* g = grad_out + row * C;
      T* gf = grad_features + row * stride;
      for (int c = 0; c < C; ++c) gf[c] += g[c];
    }
    RowBackward(shape, neighbors, directions, features, stride, row0, argmax, grad_out, row, geo,
                grad_directions, grad_features);
    if (grad_vertices) DirectionsToVertices(shape, neighbors, row, geo, grad_vertices);
  }
}

}  // namespace

template <typename T>
void SurfaceForwardArgmax(const GcnShape& shape, const T* vertices, const int64_t* neighbors,
                          const T* directions, T* out, uint8_t* argmax, int64_t row_begin,
                          int64_t row_end) {
  const int K = shape.neighbors, S = shape.supports, C = shape.channels;
  const int64_t SC = static_cast<int64_t>(S) * C;
  std::vector<T> dirs(3 * K), best(C);
  std::vector<int32_t> arg(C);
  for (int64_t row = row_begin; row < row_end; ++row) {
    NeighborDirections(shape, vertices, neighbors, row, dirs.data());
    T* __restrict o = out + row * C;
    std::fill(o, o + C, T(0));
    for (int s = 0; s < S; ++s) {
      const int64_t off = static_cast<int64_t>(s) * C;
      SupportArgmax<T>(K, C, dirs.data(), directions + off, directions + SC + off,
                       directions + 2 * SC + off, nullptr, best.data(), arg.data());
      uint8_t* a = argmax + row * SC + off;
      for (int c = 0; c < C; ++c) {
        o[c] += best[c];
        a[c] = static_cast<uint8_t>(arg[c]);
      }
    }
  }
}

template <typename T>
void ConvSupportForwardArgmax(const GcnShape& shape, const T* vertices, const int64_t* neighbors,
                              const T* directions, const T* features, T* out, uint8_t* argmax,
                              int64_t row_begin, int64_t row_end) {
  const int K = shape.neighbors, S = shape.supports, C = shape.channels;
  const int64_t SC = static_cast<int64_t>(S) * C;
  const int64_t stride = SC + C;
  std::vector<T> dirs(3 * K), best(C);
  std::vector<int32_t> arg(C);
  std::vector<const T*> rows(K);
  for (int64_t row = row_begin; row < row_end; ++row) {
    NeighborDirections(shape, vertices, neighbors, row, dirs.data());
    const T* batch_features = features + (row / shape.vertices) * shape.vertices * stride;
    const int64_t* nbr = neighbors + row * K;
    T* __restrict o = out + row * C;
    const T* centre = features + row * stride;
    std::copy(centre, centre + C, o);
    for (int s = 0; s < S; ++s) {
      const int64_t off = static_cast<int64_t>(s) * C;
      for (int k = 0; k < K; ++k) rows[k] = batch_features + nbr[k] * stride + C + off;
      SupportArgmax<T>(K, C, dirs.data(), directions + off, directions + SC + off,
                       directions + 2 * SC + off, rows.data(), best.data(), arg.data());
      uint8_t* a = argmax + row * SC + off;
      for (int c = 0; c < C; ++c) {
        o[c] += best[c];
        a[c] = static_cast<uint8_t>(arg[c]);
      }
    }
  }
}

template <typename T>
void SurfaceBackward(const GcnShape& shape, const T* vertices, const int64_t* neighbors,
                     const T* directions, const uint8_t* argmax, const T* grad_out, int64_t b,
                     T* grad_directions, T* grad_vertices) {
  BackwardRows<T>(shape, vertices, neighbors, directions, nullptr, argmax, grad_out, b,
                  grad_directions, grad_vertices, nullptr);
}

template <typename T>
void ConvSupportBackward(const GcnShape& shape, const T* vertices, const int64_t* neighbors,
                         const T* directions, const T* features, const uint8_t* argmax,
                         const T* grad_out, int64_t b, T* grad_directions, T* grad_vertices,
                         T* grad_features) {
  BackwardRows<T>(shape, vertices, neighbors, directions, features, argmax, grad_out, b,
                  grad_directions, grad_vertices, grad_features);
}

template <typename T>
void PoolForwardArgmax(const GcnShape& shape, int nbr_stride, const int64_t* neighbors,
                       const int64_t* subset, int pooled, const T* features, T* out,
                       int32_t* winner, int64_t b) {
  const int K = shape.neighbors, C = shape.channels;
  const T* f = features + b * shape.vertices * C;
  for (int i = 0; i < pooled; ++i) {
    const int64_t src = subset[b * pooled + i];
    const int64_t* nbr = neighbors + (b * shape.vertices + src) * nbr_stride;
    T* __restrict o = out + (b * pooled + i) * C;
    int32_t* __restrict w = winner + (b * pooled + i) * C;
    for (int c = 0; c < C; ++c) {
      o[c] = -std::numeric_limits<T>::infinity();
      w[c] = static_cast<int32_t>(nbr[0]);
    }
    for (int k = 0; k < K; ++k) {
      const T* __restrict row = f + nbr[k] * C;
      const int32_t at = static_cast<int32_t>(nbr[k]);
      for (int c = 0; c < C; ++c) {
        const bool wins = row[c] > o[c];  // strict: ties keep the first k
        o[c] = wins ? row[c] : o[c];
        w[c] = wins ? at : w[c];
      }
    }
  }
}

template <typename T>
void PoolBackward(const GcnShape& shape, int pooled, const int32_t* winner, const T* grad_out,
                  int64_t b, T* grad_features) {
  const int C = shape.channels;
  T* gf = grad_features + b * shape.vertices * C;
  for (int64_t i = b * pooled; i < (b + 1) * pooled; ++i) {
    for (int c = 0; c < C; ++c)
      gf[static_cast<int64_t>(winner[i * C + c]) * C + c] += grad_out[i * C + c];
  }
}

#define RBPSIM_INSTANTIATE(T)                                                                    \
  template void SurfaceForwardArgmax<T>(const GcnShape&, const T*, const int64_t*, const T*, T*, \
                                        uint8_t*, int64_t, int64_t);                             \
  template void ConvSupportForwardArgmax<T>(const GcnShape&, const T*, const int64_t*, const T*, \
                                            const T*, T*, uint8_t*, int64_t, int64_t);           \
  template void SurfaceBackward<T>(const GcnShape&, const T*, const int64_t*, const T*,          \
                                   const uint8_t*, const T*, int64_t, T*, T*);                   \
  template void ConvSupportBackward<T>(const GcnShape&, const T*, const int64_t*, const T*,      \
                                       const T*, const uint8_t*, const T*, int64_t, T*, T*, T*); \
  template void PoolForwardArgmax<T>(const GcnShape&, int, const int64_t*, const int64_t*, int,  \
                                     const T*, T*, int32_t*, int64_t);                           \
  template void PoolBackward<T>(const GcnShape&, int, const int32_t*, const T*, int64_t, T*);
RBPSIM_INSTANTIATE(float)
RBPSIM_INSTANTIATE(double)
#undef RBPSIM_INSTANTIATE

}  // namespace rbpsim::pose
