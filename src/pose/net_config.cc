#include "pose/net_config.h"

#include <algorithm>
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
  auto positive = [](const char* field, int v) {
    if (v <= 0) ThrowInputError("network config: {} must be positive, got {}", field, v);
  };
  positive("num_points", num_points);
  positive("prior_points", prior_points);
  positive("support_num", support_num);
  positive("neighbor_num", neighbor_num);
  positive("pool_rate", pool_rate);
  positive("pool_neighbors", pool_neighbors);
  for (int w : encoder) positive("encoder width", w);
  for (int w : head) positive("head width", w);
  for (int w : face_block) positive("face_block width", w);
  for (int w : face_decoder) positive("face_decoder width", w);
  for (int w : prior_hidden) positive("prior_hidden width", w);
  positive("face_hidden", face_hidden);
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

NetConfig NetConfig::FromJson(const std::string& text, const std::string& where) {
  NetConfig c;
  try {
    const auto j = nlohmann::json::parse(text);
    auto get = [&](const char* key, auto& field) {
      if (!j.contains(key)) ThrowInputError("{}: network config lacks \"{}\"", where, key);
      j.at(key).get_to(field);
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
  }
  try {
    c.Check();
  } catch (const InputError& e) {
    ThrowInputError("{}: {}", where, e.what());
  }
  return c;
}

}  // namespace rbpsim::pose
