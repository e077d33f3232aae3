#pragma once
// Layer widths of the RBP-Pose network (rbp_pose_reference.md §1). The `paper`
// preset reproduces the official PoseNet9D so that its state_dict loads key for
// key; `cpu` is a narrower network sized for training on 2 cores (README in
// this folder gives the measurements behind it). Every width is a field, so a
// reduced-width network with the official key layout can be built for tests.

#include <array>
#include <string>

namespace rbpsim::pose {

struct NetConfig {
  std::string preset = "paper";  ///< name recorded in checkpoints ("paper", "cpu", "custom")
  int num_points = 1028;         ///< N observed points per object (official: 516 + 512)
  int prior_points = 1024;       ///< M points of the category shape prior
  int support_num = 7;           ///< 3D-GCN support directions per kernel
  int neighbor_num = 10;   ///< k-NN size; min(k, n/8) after each pooling, as in the official code
  int pool_rate = 4;       ///< Pool_layer keeps n / pool_rate points
  int pool_neighbors = 4;  ///< Pool_layer max over this many neighbours (self excluded)
  /// Output widths of conv_0 (Conv_surface) and conv_1..conv_4 (Conv_layer).
  std::array<int, 5> encoder = {128, 128, 256, 256, 512};
  int seman_channels = 32;  ///< zero "semantic" channels the official heads still take
  /// RotHead / Pose_Ts conv1..conv3 widths (conv4 is 4 for rotation, 6 for T/s).
  std::array<int, 3> head = {1024, 256, 256};
  std::array<int, 3> face_block = {512, 512, 256};  ///< FaceRecon.conv1d_block widths
  int face_hidden = 128;  ///< recon_head, vote_head_i, mask_head hidden width
  std::array<int, 2> face_decoder = {512, 256};  ///< FaceRecon.face_decoder widths
  std::array<int, 2> prior_hidden = {512, 256};  ///< assignment / deformation hidden widths

  static constexpr int kNumCategories = 6;

  /// Per-point encoder feature: sum(encoder) + one-hot category (official 1286).
  int FeatDim() const {
    return encoder[0] + encoder[1] + encoder[2] + encoder[3] + encoder[4] + kNumCategories;
  }
  int GlobalDim() const { return encoder[4]; }  ///< f_global width (official 512)
  /// feat_obs_fuse = [feat, f_global, seman] (official 1830).
  int FuseDim() const { return FeatDim() + GlobalDim() + seman_channels; }
  /// Points after the first / second pooling (official 257 / 64).
  int Level1Points() const { return num_points / pool_rate; }
  int Level2Points() const { return Level1Points() / pool_rate; }
  /// k-NN size at an observation level (0 = input, 1, 2 = after each pooling):
  /// min(neighbor_num, n / 8) for pooled levels (the encoder applies the same rule
  /// to the prior's M points).
  int NeighborsAt(int level) const;

  /// Official widths and N = 1028.
  static NetConfig Paper();
  /// Narrow network for CPU training and fast inference (see src/pose/README.md).
  static NetConfig Cpu();
  /// "paper" or "cpu"; throws InputError otherwise.
  static NetConfig FromPreset(const std::string& name);

  /// Throws InputError naming the field when a width or count is unusable.
  void Check() const;
  std::string ToJson() const;
  /// Parses ToJson() output; throws InputError naming `where` on bad JSON or fields.
  static NetConfig FromJson(const std::string& text, const std::string& where);
  bool operator==(const NetConfig& other) const { return ToJson() == other.ToJson(); }
};

}  // namespace rbpsim::pose
