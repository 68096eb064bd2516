#pragma once

#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

#include "foeground/core/camera.h"
#include "foeground/synth/render.h"
#include "foeground/synth/scene.h"
#include "foeground/synth/truth.h"

namespace foeground::synth {

struct SynthOptions {
  // Scenario name, one of ScenarioNames().
  std::string scenario = "straight";
  // Output directory (created if missing); required by WriteSynthSequence only.
  std::string out_dir;
  // Number of frames to render (frame indices 0 .. frames-1).
  int frames = 60;
  // Seeds static clutter, colours, textures and sensor noise; same seed = identical bytes.
  std::uint64_t seed = 1;
  // Image size, pixels.
  int width = 960;
  int height = 540;
  // Frame rate, frames per second; frame i is rendered at t = i / fps seconds.
  double fps = 20.0;
  RenderOptions render;

  // Throws std::invalid_argument naming the field.
  void Check() const;
};

// The pinhole camera the renderer uses: fx = fy = 0.8 * width (horizontal field of view
// ~64 deg), principal point at the image centre ((w-1)/2, (h-1)/2), no distortion.
Camera SynthCamera(int width, int height, double fps, double camera_height_m);

// Everything produced for one frame.
struct SynthFrame {
  cv::Mat image;        // CV_8UC3 BGR
  cv::Mat object_ids;   // CV_32S, moving-object id per pixel, 0 = none
  cv::Mat groundtruth;  // CV_8U, 255 moving / 170 unknown band / 0 static
  FrameTruth truth;
};

// An in-memory synthetic sequence: renders any frame on demand (frames are independent).
class SynthSequence {
 public:
  // Calls options.Check(); out_dir is ignored.
  explicit SynthSequence(const SynthOptions& options);

  const Scene& scene() const { return scene_; }
  const Camera& camera() const { return camera_; }
  int size() const { return options_.frames; }
  double Time(int frame) const { return frame / options_.fps; }
  Pose CameraPose(int frame) const { return scene_.CameraPose(Time(frame)); }
  // Renderer for one frame, for tests that need to cast rays into it.
  FrameRenderer Renderer(int frame) const;
  SynthFrame Render(int frame) const;

 private:
  FrameTruth Truth(int frame, const cv::Mat& object_ids) const;

  SynthOptions options_;
  Scene scene_;
  Camera camera_;
};

struct SynthResult {
  bool success = false;
  std::string error;  // set when !success
  int frames_written = 0;
  double seconds = 0.0;  // wall time for rendering and writing
};

// Renders the sequence into options.out_dir: frames/%06d.png, groundtruth/gt%06d.png,
// truth.jsonl, calib.yaml (docs/synth.md). Every file is written atomically. Invalid
// options throw std::invalid_argument; I/O failures are reported in the result.
SynthResult WriteSynthSequence(const SynthOptions& options);

}  // namespace foeground::synth
