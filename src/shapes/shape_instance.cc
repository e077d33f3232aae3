#include "shapes/shape_instance.h"

#include <algorithm>
#include <cctype>

#include "core/error.h"

namespace rbpsim::shapes {
namespace {

std::string Lower(std::string_view text) {
  std::string s(text);
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

}  // namespace

std::string_view FamilyName(Family f) { return f == Family::kTrain ? "train" : "heldout"; }

Family ParseFamily(std::string_view text) {
  const std::string s = Lower(text);
  if (s == "train") return Family::kTrain;
  if (s == "heldout" || s == "held-out" || s == "held_out") return Family::kHeldOut;
  ThrowInputError("unknown family \"{}\" (expected train or heldout)", text);
}

std::string_view DeformKindName(DeformKind k) {
  switch (k) {
    case DeformKind::kNone:
      return "none";
    case DeformKind::kLinear:
      return "linear";
    case DeformKind::kNonLinear:
      return "nonlinear";
    case DeformKind::kLidRotation:
      return "lid_rotation";
  }
  RBPSIM_CHECK(false);
}

DeformKind ParseDeformKind(std::string_view text) {
  const std::string s = Lower(text);
  for (DeformKind k :
       {DeformKind::kNone, DeformKind::kLinear, DeformKind::kNonLinear, DeformKind::kLidRotation}) {
    if (s == DeformKindName(k)) return k;
  }
  ThrowInputError("unknown deformation \"{}\" (expected none, linear, nonlinear or lid_rotation)",
                  text);
}

}  // namespace rbpsim::shapes
