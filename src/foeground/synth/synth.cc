#include "foeground/synth/synth.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>

#include "foeground/io/atomic_file.h"

namespace foeground::synth {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

std::string Numbered(const char* pattern, int i) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), pattern, i);
  return buf;
}

void WritePngAtomic(const std::string& path, const cv::Mat& image) {
  std::vector<unsigned char> bytes;
  // Default zlib level; PNG is lossless, so the level changes size and time, never pixels.
  if (!cv::imencode(".png", image, bytes)) throw std::runtime_error("PNG encoding failed: " + path);
  WriteFileAtomic(path, bytes);
}

std::string CalibYaml(const Camera& camera) {
  cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs << "image_width" << camera.width;
  fs << "image_height" << camera.height;
  fs << "camera_matrix" << camera.CvCameraMatrix();
  fs << "distortion_coefficients" << cv::Mat::zeros(1, 5, CV_64F);
  fs << "camera_height" << camera.camera_height_m.value_or(0.0);
  fs << "fps" << camera.fps.value_or(0.0);
  return fs.releaseAndGetString();
}

}  // namespace

void SynthOptions::Check() const {
  bool known = false;
  for (const auto& n : ScenarioNames()) known = known || n == scenario;
  if (!known) throw std::invalid_argument("scenario: unknown name '" + scenario + "'");
  if (frames < 1 || frames > 1000000) throw std::invalid_argument("frames: must be in [1, 1e6]");
  if (width < 16 || height < 16 || width > 8192 || height > 8192) {
    throw std::invalid_argument("size: width and height must be in [16, 8192]");
  }
  if (!std::isfinite(fps) || fps <= 0.0 || fps > 1000.0) {
    throw std::invalid_argument("fps: must be in (0, 1000]");
  }
  render.Check();
}

Camera SynthCamera(int width, int height, double fps, double camera_height_m) {
  Camera c;
  c.width = width;
  c.height = height;
  const double f = 0.8 * width;
  c.K << f, 0, 0.5 * (width - 1), 0, f, 0.5 * (height - 1), 0, 0, 1;
  c.camera_height_m = camera_height_m;
  c.fps = fps;
  return c;
}

SynthSequence::SynthSequence(const SynthOptions& options) : options_(options) {
  options_.Check();
  scene_ = BuildScenario(options_.scenario, options_.seed, options_.frames / options_.fps);
  camera_ = SynthCamera(options_.width, options_.height, options_.fps, scene_.camera_height_m);
}

FrameRenderer SynthSequence::Renderer(int frame) const {
  return FrameRenderer(scene_, camera_, Time(frame), options_.render);
}

FrameTruth SynthSequence::Truth(int frame, const cv::Mat& object_ids) const {
  FrameTruth t;
  t.frame = frame;
  t.has_camera = true;
  t.camera = CameraPose(frame);
  const double ti = Time(frame);
  if (frame == 0) {
    const double v = scene_.EgoSpeed(ti);
    t.reverse = v < 0.0;
    t.speed_kmh = std::abs(v) * 3.6;
    t.yaw_rate_dps = scene_.road.curvature * v * kRadToDeg + 0.0;  // + 0.0: no "-0.0"
  } else {
    const Pose prev = CameraPose(frame - 1);
    t.foe = TrueFoe(camera_, prev, t.camera, &t.reverse);
    t.speed_kmh = (t.camera.t_wc - prev.t_wc).norm() * options_.fps * 3.6;
    t.yaw_rate_dps =
        (scene_.EgoYaw(ti) - scene_.EgoYaw(Time(frame - 1))) * options_.fps * kRadToDeg + 0.0;
  }
  t.objects = VisibleObjectBoxes(object_ids);
  return t;
}

SynthFrame SynthSequence::Render(int frame) const {
  const FrameRenderer renderer = Renderer(frame);
  SynthFrame f;
  // Sensor noise differs per frame but is fixed by (seed, frame).
  Rng noise(options_.seed * 0x100000001B3ull + static_cast<std::uint64_t>(frame));
  f.image = renderer.RenderImage(noise.Next());
  f.object_ids = renderer.RenderObjectIds();
  f.groundtruth = GroundTruthMask(f.object_ids);
  f.truth = Truth(frame, f.object_ids);
  return f;
}

SynthResult WriteSynthSequence(const SynthOptions& options) {
  options.Check();
  if (options.out_dir.empty()) throw std::invalid_argument("out_dir: must be set");
  const auto start = std::chrono::steady_clock::now();
  SynthResult result;
  try {
    const SynthSequence seq(options);
    namespace fs = std::filesystem;
    const fs::path out(options.out_dir);
    fs::create_directories(out / "frames");
    fs::create_directories(out / "groundtruth");
    WriteFileAtomic((out / "calib.yaml").string(), CalibYaml(seq.camera()));
    std::string truth_lines;
    for (int i = 0; i < seq.size(); ++i) {
      const SynthFrame f = seq.Render(i);
      WritePngAtomic((out / "frames" / Numbered("%06d.png", i)).string(), f.image);
      WritePngAtomic((out / "groundtruth" / Numbered("gt%06d.png", i)).string(), f.groundtruth);
      truth_lines += TruthToJson(f.truth).dump() + "\n";
      ++result.frames_written;
    }
    WriteFileAtomic((out / "truth.jsonl").string(), truth_lines);
    result.success = true;
  } catch (const std::invalid_argument&) {
    throw;
  } catch (const std::exception& e) {
    result.error = e.what();
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace foeground::synth
