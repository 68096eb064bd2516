#include "foeground/io/frame_source.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <stdexcept>
#include <thread>

#include <opencv2/imgcodecs.hpp>

#include "foeground/core/gray.h"
#include "foeground/core/stopwatch.h"
#include "foeground/io/bounded_queue.h"

namespace foeground {
namespace fs = std::filesystem;
namespace {

bool IsImageFile(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  static const char* const kExt[] = {".png",  ".jpg", ".jpeg", ".bmp", ".tif",
                                     ".tiff", ".ppm", ".pgm",  ".webp"};
  return std::any_of(std::begin(kExt), std::end(kExt), [&](const char* e) { return ext == e; });
}

class ImageListSource : public FrameSource {
 public:
  ImageListSource(std::vector<std::string> files, std::string description)
      : files_(std::move(files)) {
    description_ = std::move(description);
  }
  bool Read(cv::Mat* frame) override {
    if (next_index_ >= static_cast<int>(files_.size())) return false;
    const std::string& f = files_[next_index_];
    *frame = cv::imread(f, cv::IMREAD_COLOR);
    if (frame->empty()) {
      error_ = f + ": unreadable image (frame " + std::to_string(next_index_) + ")";
      return false;
    }
    ++next_index_;
    return true;
  }
  bool Rewind() override {
    next_index_ = 0;
    error_.clear();
    return true;
  }
  std::optional<int> frame_count() const override { return static_cast<int>(files_.size()); }
  std::string FrameName(int index) const override {
    if (index >= 0 && index < static_cast<int>(files_.size())) return files_[index];
    return description_;
  }

 private:
  std::vector<std::string> files_;
};

class VideoSource : public FrameSource {
 public:
  explicit VideoSource(const std::string& path) : path_(path) {
    description_ = path;
    capture_.open(path, cv::CAP_FFMPEG);
    // No CAP_ANY fallback: the README promises what FFmpeg decodes, and the other backends
    // (GStreamer) turned a file FFmpeg refuses into warnings on stderr and, under
    // scripts/sanitize.sh, leaks from their plugin and USB-device scan.
    if (!capture_.isOpened()) throw std::runtime_error(path + ": cannot open as a video");
    const double f = capture_.get(cv::CAP_PROP_FPS);
    if (f > 0.0 && f < 1000.0) fps_ = f;
    const double n = capture_.get(cv::CAP_PROP_FRAME_COUNT);
    if (n > 0.0 && n < 1e9) count_ = static_cast<int>(n);
  }
  bool Read(cv::Mat* frame) override {
    if (!capture_.read(*frame) || frame->empty()) {
      // FFmpeg reports truncation and end-of-file alike; a count known from the container that
      // was not reached means the file stops early.
      if (count_ && next_index_ < *count_ - 1) {
        error_ = path_ + ": video ends or stops decoding at frame " + std::to_string(next_index_) +
                 " of " + std::to_string(*count_);
      }
      return false;
    }
    ++next_index_;
    return true;
  }
  // A seek to the first frame. Whether the decoder then gives the same frames is for the
  // caller to check (bench compares the first frame); OpenCV 4.6's FFmpeg seek to frame 0 does
  // on the shipped clip (every frame of three passes equal, tested).
  bool Rewind() override {
    if (!capture_.set(cv::CAP_PROP_POS_FRAMES, 0.0)) return false;
    next_index_ = 0;
    error_.clear();
    return true;
  }
  std::optional<double> fps() const override { return fps_; }
  std::optional<int> frame_count() const override { return count_; }

 private:
  std::string path_;
  cv::VideoCapture capture_;
  std::optional<double> fps_;
  std::optional<int> count_;
};

std::string FormatPattern(const std::string& pattern, int i) {
  std::vector<char> buf(pattern.size() + 64);
  const int n = std::snprintf(buf.data(), buf.size(), pattern.c_str(), i);
  if (n < 0 || static_cast<size_t>(n) >= buf.size()) {
    throw std::runtime_error(pattern + ": invalid printf pattern");
  }
  return std::string(buf.data(), n);
}

// Accepts only patterns with exactly one integer conversion (%d, %06d, %5i ...), so that a
// user's pattern can never make snprintf read arguments that are not there.
bool IsSafeIntegerPattern(const std::string& p) {
  int conversions = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    if (p[i] != '%') continue;
    if (i + 1 < p.size() && p[i + 1] == '%') {
      ++i;
      continue;
    }
    size_t j = i + 1;
    while (j < p.size() && (std::isdigit(static_cast<unsigned char>(p[j])) || p[j] == '0')) ++j;
    if (j >= p.size() || (p[j] != 'd' && p[j] != 'i')) return false;
    ++conversions;
    i = j;
  }
  return conversions == 1;
}

}  // namespace

cv::Mat ReadIgnoreMask(const std::string& path, cv::Size frame_size) {
  cv::Mat mask = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (mask.empty()) throw std::runtime_error(path + ": unreadable mask image");
  if (mask.size() != frame_size) {
    throw std::runtime_error(path + ": mask is " + std::to_string(mask.cols) + "x" +
                             std::to_string(mask.rows) + " but frames are " +
                             std::to_string(frame_size.width) + "x" +
                             std::to_string(frame_size.height));
  }
  return mask;
}

std::vector<std::string> ListImages(const std::string& dir) {
  std::vector<std::string> files;
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    if (e.is_regular_file() && IsImageFile(e.path())) files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::unique_ptr<FrameSource> FrameSource::Open(const std::string& input) {
  if (input.find('%') != std::string::npos) {
    if (!IsSafeIntegerPattern(input)) {
      throw std::runtime_error(input + ": a frame pattern needs exactly one %d-style conversion");
    }
    int start = 0;
    if (!fs::exists(FormatPattern(input, 0))) start = 1;
    std::vector<std::string> files;
    for (int i = start;; ++i) {
      std::string f = FormatPattern(input, i);
      if (!fs::exists(f)) break;
      files.push_back(std::move(f));
    }
    if (files.empty()) throw std::runtime_error(input + ": no frame matches the pattern");
    return std::make_unique<ImageListSource>(std::move(files), input);
  }
  std::error_code ec;
  if (!fs::exists(input, ec)) throw std::runtime_error(input + ": no such file or directory");
  if (fs::is_directory(input, ec)) {
    std::vector<std::string> files = ListImages(input);
    if (files.empty()) throw std::runtime_error(input + ": directory holds no image files");
    return std::make_unique<ImageListSource>(std::move(files), input);
  }
  if (IsImageFile(input)) {
    return std::make_unique<ImageListSource>(std::vector<std::string>{input}, input);
  }
  return std::make_unique<VideoSource>(input);
}

// One decoded frame, or the end of the input (with the wrapped source's error, or an exception
// its Read threw).
struct PrefetchedFrame {
  cv::Mat frame;
  cv::Mat gray;  // with make_gray
  bool end = false;
  int next_index = 0;  // the wrapped source's next_index() after the read
  double decode_ms = 0.0;
  double gray_ms = 0.0;
  std::string error;
  std::exception_ptr exception;
};

struct PrefetchingFrameSource::Impl {
  Impl(std::unique_ptr<FrameSource> s, int capacity, bool gray)
      : source(std::move(s)), queue(static_cast<size_t>(capacity)), make_gray(gray) {}

  void Decode() {
    for (;;) {
      PrefetchedFrame item;
      try {
        Stopwatch watch;
        item.end = !source->Read(&item.frame);
        item.decode_ms = watch.LapMs();
        if (item.end) item.error = source->error();
        if (!item.end && make_gray) {
          ToGray(item.frame, &item.gray);
          item.gray_ms = watch.LapMs();
        }
      } catch (...) {
        item.end = true;
        item.exception = std::current_exception();
      }
      item.next_index = source->next_index();
      const bool end = item.end;
      if (!queue.Push(std::move(item)) || end) return;
    }
  }

  std::unique_ptr<FrameSource> source;
  BoundedQueue<PrefetchedFrame> queue;
  const bool make_gray;
  std::thread thread;
  bool ended = false;
};

PrefetchingFrameSource::PrefetchingFrameSource(std::unique_ptr<FrameSource> source, int capacity,
                                               bool make_gray) {
  if (!source) throw std::invalid_argument("PrefetchingFrameSource needs a source");
  if (capacity < 1) throw std::invalid_argument("PrefetchingFrameSource capacity must be >= 1");
  description_ = source->description();
  next_index_ = source->next_index();
  error_ = source->error();
  fps_ = source->fps();
  frame_count_ = source->frame_count();
  impl_ = std::make_unique<Impl>(std::move(source), capacity, make_gray);
  impl_->thread = std::thread([impl = impl_.get()] { impl->Decode(); });
}

PrefetchingFrameSource::~PrefetchingFrameSource() {
  // Wakes a decoder blocked on a full queue; one decoding a frame finishes it first.
  impl_->queue.Cancel();
  if (impl_->thread.joinable()) impl_->thread.join();
}

bool PrefetchingFrameSource::Read(cv::Mat* frame) {
  cv::Mat gray;
  return Read(frame, &gray);
}

bool PrefetchingFrameSource::Read(cv::Mat* frame, cv::Mat* gray) {
  *gray = cv::Mat();
  if (impl_->ended) return false;
  PrefetchedFrame item;
  if (!impl_->queue.Pop(&item)) {
    impl_->ended = true;
    return false;
  }
  next_index_ = item.next_index;
  last_decode_ms_ = item.decode_ms;
  last_gray_ms_ = item.gray_ms;
  if (item.end) {
    impl_->ended = true;
    error_ = item.error;
    if (item.exception) std::rethrow_exception(item.exception);
    return false;
  }
  *frame = std::move(item.frame);
  *gray = std::move(item.gray);
  return true;
}

std::string PrefetchingFrameSource::FrameName(int index) const {
  return impl_->source->FrameName(index);
}

}  // namespace foeground
