#pragma once

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "foeground/baselines/gsoc_method.h"
#include "foeground/baselines/homography_diff_method.h"
#include "foeground/baselines/mask_method.h"
#include "foeground/baselines/mog2_method.h"

namespace foeground {

// Options of every baseline the factory can build, one struct per method.
struct BaselineOptions {
  Mog2Options mog2;
  GsocOptions gsoc;
  HomographyDiffOptions homography_diff;

  void Check() const;
};

// Names CreateMaskMethod() accepts, in the order `compare` should list them.
std::vector<std::string> MaskMethodNames();

// Builds "mog2", "gsoc-mc" or "homography-diff" with its options from `options`. Throws
// std::invalid_argument naming the accepted names for anything else. The foeground adapter
// (FoegroundMethod) needs a camera and is constructed directly.
std::unique_ptr<MaskMethod> CreateMaskMethod(const std::string& name,
                                             const BaselineOptions& options = BaselineOptions());

}  // namespace foeground
