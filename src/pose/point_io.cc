#include "pose/point_io.h"

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <sstream>
#include <vector>

#include "core/error.h"
#include "core/fs.h"

namespace rbpsim::pose {
namespace {

// `v` holds `rows` x 3 floats, row-major.
Points3f FromRows(const std::vector<float>& v, size_t rows) {
  RBPSIM_CHECK(v.size() == 3 * rows);
  Points3f p(static_cast<Eigen::Index>(rows), 3);
  if (rows > 0) std::memcpy(p.data(), v.data(), v.size() * sizeof(float));
  return p;
}

// The text after "'key':" and its spaces in a .npy header dict ("" if absent).
std::string HeaderValue(const std::string& header, const std::string& key) {
  const size_t at = header.find("'" + key + "':");
  if (at == std::string::npos) return "";
  const size_t value = header.find_first_not_of(" \t", at + key.size() + 3);
  return value == std::string::npos ? "" : header.substr(value);
}

NpyArray ParseNpy(const std::string& path, const std::string& bytes) {
  // Format 1.0/2.0: magic, version, header length (2 or 4 bytes LE), header dict.
  if (bytes.size() < 10 || bytes.compare(0, 6, "\x93NUMPY") != 0)
    ThrowInputError("{}: not a .npy file", path);
  const int major = static_cast<uint8_t>(bytes[6]);
  size_t header_len = 0, start = 0;
  if (major == 1) {
    header_len = static_cast<uint8_t>(bytes[8]) | (static_cast<uint8_t>(bytes[9]) << 8);
    start = 10;
  } else {
    if (bytes.size() < 12) ThrowInputError("{}: truncated .npy header", path);
    for (int k = 3; k >= 0; --k)
      header_len = (header_len << 8) | static_cast<uint8_t>(bytes[8 + k]);
    start = 12;
  }
  if (start + header_len > bytes.size()) ThrowInputError("{}: truncated .npy header", path);
  const std::string header = bytes.substr(start, header_len);
  // Parsed by hand: std::regex matches recursively (a 60 kB header of spaces
  // overflowed the stack, exit 139).
  const std::string descr = HeaderValue(header, "descr");
  if (!(descr.size() >= 5 && descr[0] == '\'' && descr[4] == '\'' &&
        (descr[1] == '<' || descr[1] == '|' || descr[1] == '=') && descr[2] == 'f' &&
        (descr[3] == '4' || descr[3] == '8'))) {
    ThrowInputError("{}: .npy dtype must be little-endian float32 or float64 ({})", path,
                    header.substr(0, 200));
  }
  const bool f8 = descr[3] == '8';
  if (header.find("'fortran_order': False") == std::string::npos) {
    ThrowInputError("{}: .npy must be C order", path);
  }
  const std::string shape = HeaderValue(header, "shape");
  const size_t close = shape.find(')');
  if (shape.empty() || shape.front() != '(' || close == std::string::npos ||
      shape.find_first_not_of("0123456789, ", 1) < close) {
    ThrowInputError("{}: .npy header without shape ({})", path, header.substr(0, 200));
  }
  const std::string dims = shape.substr(1, close - 1);
  // Every dimension and the element count must fit the file's real size: a
  // header's shape is checked, overflow-safe, before anything is allocated.
  NpyArray a;
  const size_t data = start + header_len;
  const size_t available = bytes.size() - data;
  const size_t item = f8 ? 8 : 4;
  size_t n = 1;
  for (size_t i = dims.find_first_of("0123456789"); i != std::string::npos;) {
    const size_t end = std::min(dims.find_first_not_of("0123456789", i), dims.size());
    uint64_t dim = 0;
    const auto [ptr, ec] = std::from_chars(dims.data() + i, dims.data() + end, dim);
    if (ec != std::errc() || dim > static_cast<uint64_t>(INT64_MAX) ||
        __builtin_mul_overflow(n, static_cast<size_t>(dim), &n)) {
      ThrowInputError("{}: .npy shape ({}) is too large for the file's {} data bytes", path, dims,
                      available);
    }
    a.shape.push_back(static_cast<int64_t>(dim));
    i = dims.find_first_of("0123456789", end);
  }
  size_t need = 0;
  if (__builtin_mul_overflow(n, item, &need) || available < need) {
    ThrowInputError("{}: truncated .npy data: shape ({}) needs {} x {} bytes, the file has {}",
                    path, dims, n, item, available);
  }
  a.data.resize(n);
  for (size_t i = 0; i < n; ++i) {
    if (f8) {
      double d;
      std::memcpy(&d, bytes.data() + data + 8 * i, 8);
      a.data[i] = static_cast<float>(d);
    } else {
      std::memcpy(&a.data[i], bytes.data() + data + 4 * i, 4);
    }
  }
  return a;
}

}  // namespace

NpyArray LoadNpyArray(const std::string& path) { return ParseNpy(path, ReadFile(path)); }

Points3f LoadPointCloud(const std::string& path) {
  const std::string bytes = ReadFile(path);
  Points3f points;
  if (bytes.compare(0, 6, "\x93NUMPY") == 0) {
    const NpyArray a = ParseNpy(path, bytes);
    if (a.shape.size() != 2 || a.shape[1] != 3)
      ThrowInputError("{}: .npy shape must be (N, 3)", path);
    points = FromRows(a.data, static_cast<size_t>(a.shape[0]));
  } else {
    std::istringstream in(bytes);
    std::string line;
    std::vector<float> v;
    int line_no = 0;
    while (std::getline(in, line)) {
      ++line_no;
      if (const auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
      for (char& ch : line) {
        if (ch == ',') ch = ' ';
      }
      std::istringstream ls(line);
      std::vector<float> row;
      std::string tok;
      while (ls >> tok) {
        try {
          size_t used = 0;
          row.push_back(std::stof(tok, &used));
          if (used != tok.size()) throw std::invalid_argument(tok);
        } catch (const std::exception&) {
          ThrowInputError("{}:{}: not a number: \"{}\"", path, line_no, tok);
        }
      }
      if (row.empty()) continue;
      if (row.size() != 3)
        ThrowInputError("{}:{}: expected 3 numbers (x y z), got {}", path, line_no, row.size());
      v.insert(v.end(), row.begin(), row.end());
    }
    points = FromRows(v, v.size() / 3);
  }
  if (points.rows() == 0) ThrowInputError("{}: no points", path);
  if (!points.allFinite()) ThrowInputError("{}: non-finite coordinates", path);
  return points;
}

void SaveNpy(const std::string& path, const Points3f& points) {
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" +
                       std::to_string(points.rows()) + ", 3), }";
  while ((10 + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::string out = "\x93NUMPY";
  out += '\x01';
  out += '\x00';
  out += static_cast<char>(header.size() & 0xff);
  out += static_cast<char>(header.size() >> 8);
  out += header;
  out.append(reinterpret_cast<const char*>(points.data()), points.size() * sizeof(float));
  WriteFileAtomic(path, out);
}

}  // namespace rbpsim::pose
