#include "pose/net_config.h"

#include <algorithm>
#include <climits>
#include <cstdint>
#include <nlohmann/json.hpp>

#include "core/error.h"

namespace rbpsim::pose {

int NetConfig::NeighborsAt(int level) const {
  if (level == 0) return neighbor_num;
  const int n = level == 1 ? Level1Points() : Level2Points();
  return std::min(neighbor_num, n / 8);  // pcl_encoder.py: min(gcn_n_num, n_pts // 8)
}

NetConfig NetConfig::Paper() { return NetConfig{}; }

NetConfig NetConfig::Cpu() {
  NetConfig c;
  c.preset = "cpu";
  // Chosen from the measurements in src/pose/README.md ("cpu preset").
  c.num_points = 256;
  c.prior_points = 256;  // the 1024-point prior subsampled (every 4th point) by the caller
  c.encoder = {24, 24, 48, 48, 96};
  c.head = {96, 48, 48};
  c.face_block = {96, 96, 48};
  c.face_hidden = 48;
  c.face_decoder = {96, 48};
  c.prior_hidden = {96, 48};
  return c;
}

NetConfig NetConfig::FromPreset(const std::string& name) {
  if (name == "paper") return Paper();
  if (name == "cpu") return Cpu();
  ThrowInputError("unknown network preset \"{}\" (expected paper or cpu)", name);
}

void NetConfig::Check() const {
  // Upper bounds too: a config comes from checkpoints and --config files, and a
  // network is allocated from it before any tensor is read, so a few bytes
  // declaring a width of 10^6 must be refused, not allocated. The bounds are
  // 2-8x the paper preset's largest values; the largest layer they allow (the
  // prior MLP's last, 2048 x 6 x 8192) is 400 MB.
  constexpr int kMaxPoints = 8192, kMaxWidth = 2048, kMaxNeighbors = 128, kMaxPoolRate = 64;
  auto in_range = [](const char* field, int v, int max) {
    if (v <= 0) ThrowInputError("network config: {} must be positive, got {}", field, v);
    if (v > max) ThrowInputError("network config: {} must be at most {}, got {}", field, max, v);
  };
  in_range("num_points", num_points, kMaxPoints);
  in_range("prior_points", prior_points, kMaxPoints);
  in_range("support_num", support_num, kMaxNeighbors);
  in_range("neighbor_num", neighbor_num, kMaxNeighbors);
  in_range("pool_rate", pool_rate, kMaxPoolRate);
  in_range("pool_neighbors", pool_neighbors, kMaxNeighbors);
  for (int w : encoder) in_range("encoder width", w, kMaxWidth);
  for (int w : head) in_range("head width", w, kMaxWidth);
  for (int w : face_block) in_range("face_block width", w, kMaxWidth);
  for (int w : face_decoder) in_range("face_decoder width", w, kMaxWidth);
  for (int w : prior_hidden) in_range("prior_hidden width", w, kMaxWidth);
  in_range("face_hidden", face_hidden, kMaxWidth);
  if (seman_channels > kMaxWidth)
    ThrowInputError("network config: seman_channels must be at most {}", kMaxWidth);
  if (seman_channels < 0) ThrowInputError("network config: seman_channels must be >= 0");
  if (NeighborsAt(2) < 1 || num_points <= neighbor_num || prior_points <= neighbor_num) {
    ThrowInputError(
        "network config: num_points {} too small for neighbor_num {} and pool_rate {} (the "
        "second pooled level needs at least 8 points)",
        num_points, neighbor_num, pool_rate);
  }
  if (std::min(neighbor_num, prior_points / pool_rate / pool_rate / 8) < 1) {
    ThrowInputError(
        "network config: prior_points {} too small (its second pooled level needs 8 points)",
        prior_points);
  }
  if (Level1Points() <= pool_neighbors) {
    ThrowInputError("network config: pooled level has {} points, need more than pool_neighbors {}",
                    Level1Points(), pool_neighbors);
  }
}

std::string NetConfig::ToJson() const {
  nlohmann::ordered_json j;
  j["preset"] = preset;
  j["num_points"] = num_points;
  j["prior_points"] = prior_points;
  j["support_num"] = support_num;
  j["neighbor_num"] = neighbor_num;
  j["pool_rate"] = pool_rate;
  j["pool_neighbors"] = pool_neighbors;
  j["encoder"] = encoder;
  j["seman_channels"] = seman_channels;
  j["head"] = head;
  j["face_block"] = face_block;
  j["face_hidden"] = face_hidden;
  j["face_decoder"] = face_decoder;
  j["prior_hidden"] = prior_hidden;
  return j.dump();
}

namespace {

// nlohmann's get<int> converts 1e10 or 2.5 silently (and a double beyond int is
// undefined behaviour): widths must be integers that fit an int.
void Read(const nlohmann::json& v, const char* key, int& out) {
  const bool fits = (v.is_number_unsigned() && v.get<uint64_t>() <= INT_MAX) ||
                    (v.is_number_integer() && !v.is_number_unsigned() &&
                     v.get<int64_t>() >= INT_MIN && v.get<int64_t>() <= INT_MAX);
  if (!fits) ThrowInputError("network config: \"{}\" must be an integer, got {}", key, v.dump());
  out = static_cast<int>(v.get<int64_t>());
}

template <size_t N>
void Read(const nlohmann::json& v, const char* key, std::array<int, N>& out) {
  if (!v.is_array() || v.size() != N)
    ThrowInputError("network config: \"{}\" must be a list of {} integers, got {}", key, N,
                    v.dump());
  for (size_t i = 0; i < N; ++i) Read(v[i], key, out[i]);
}

void Read(const nlohmann::json& v, const char*, std::string& out) { v.get_to(out); }

}  // namespace

NetConfig NetConfig::FromJson(const std::string& text, const std::string& where) {
  NetConfig c;
  try {
    const auto j = nlohmann::json::parse(text);
    auto get = [&](const char* key, auto& field) {
      if (!j.contains(key)) ThrowInputError("network config lacks \"{}\"", key);
      Read(j.at(key), key, field);
    };
    get("preset", c.preset);
    get("num_points", c.num_points);
    get("prior_points", c.prior_points);
    get("support_num", c.support_num);
    get("neighbor_num", c.neighbor_num);
    get("pool_rate", c.pool_rate);
    get("pool_neighbors", c.pool_neighbors);
    get("encoder", c.encoder);
    get("seman_channels", c.seman_channels);
    get("head", c.head);
    get("face_block", c.face_block);
    get("face_hidden", c.face_hidden);
    get("face_decoder", c.face_decoder);
    get("prior_hidden", c.prior_hidden);
  } catch (const nlohmann::json::exception& e) {
    ThrowInputError("{}: bad network config JSON: {}", where, e.what());
  } catch (const InputError& e) {
    ThrowInputError("{}: {}", where, e.what());
  }
  try {
    c.Check();
  } catch (const InputError& e) {
    ThrowInputError("{}: {}", where, e.what());
  }
  return c;
}

}  // namespace rbpsim::pose
