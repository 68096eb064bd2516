#include "foeground/baselines/mask_method_factory.h"

#include <stdexcept>

namespace foeground {

void BaselineOptions::Check() const {
  mog2.Check();
  gsoc.Check();
  homography_diff.Check();
}

std::vector<std::string> MaskMethodNames() { return {"mog2", "gsoc-mc", "homography-diff"}; }

std::unique_ptr<MaskMethod> CreateMaskMethod(const std::string& name,
                                             const BaselineOptions& options) {
  // Each constructor checks its own options; the others are irrelevant to this method.
  if (name == "mog2") return std::make_unique<Mog2Method>(options.mog2);
  if (name == "gsoc-mc") return std::make_unique<GsocMethod>(options.gsoc);
  if (name == "homography-diff") {
    return std::make_unique<HomographyDiffMethod>(options.homography_diff);
  }
  std::string accepted;
  for (const std::string& n : MaskMethodNames()) accepted += (accepted.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown mask method '" + name + "' (accepted: " + accepted + ")");
}

}  // namespace foeground
