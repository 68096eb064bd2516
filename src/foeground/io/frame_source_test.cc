#include "foeground/io/frame_source.h"

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "foeground/core/gray.h"
#include "foeground/core/same_pixels.h"

namespace foeground {
namespace {
namespace fs = std::filesystem;

class FrameSourceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("foeground_fs_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  cv::Mat Frame(int i) const {
    cv::Mat m(48, 64, CV_8UC3, cv::Scalar(i * 10, 0, 0));
    return m;
  }
  // dir_/v.mp4 at 12 frames/s: frames Frame(0), Frame(step), ... (n of them). Returns its path.
  std::string WriteVideo(int n, int step) const {
    const std::string path = (dir_ / "v.mp4").string();
    cv::VideoWriter w(path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), 12.0,
                      cv::Size(64, 48));
    EXPECT_TRUE(w.isOpened());
    for (int i = 0; i < n; ++i) w.write(Frame(i * step));
    return path;
  }
  fs::path dir_;
};

TEST_F(FrameSourceTest, DirectoryIsSortedByName) {
  for (int i : {2, 0, 1})
    cv::imwrite((dir_ / ("f" + std::to_string(i) + ".png")).string(), Frame(i));
  std::ofstream(dir_ / "notes.txt") << "not an image";
  auto src = FrameSource::Open(dir_.string());
  cv::Mat f;
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(src->Read(&f));
    EXPECT_EQ(f.at<cv::Vec3b>(0, 0)[0], i * 10);
  }
  EXPECT_FALSE(src->Read(&f));
  EXPECT_TRUE(src->error().empty());
  EXPECT_EQ(*src->frame_count(), 3);
}

// Messages about a frame name its file when there is one (run's "frame N is WxH" error).
TEST_F(FrameSourceTest, FrameNameIsTheImageFileOrTheInput) {
  for (int i : {0, 1}) cv::imwrite((dir_ / ("f" + std::to_string(i) + ".png")).string(), Frame(i));
  auto src = FrameSource::Open(dir_.string());
  EXPECT_EQ(src->FrameName(1), (dir_ / "f1.png").string());
  EXPECT_EQ(src->FrameName(7), dir_.string());  // out of range: the input itself
}

TEST_F(FrameSourceTest, PrintfPatternFromZeroOrOne) {
  for (int i = 1; i <= 3; ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "%06d.png", i);
    cv::imwrite((dir_ / name).string(), Frame(i));
  }
  auto src = FrameSource::Open((dir_ / "%06d.png").string());
  EXPECT_EQ(*src->frame_count(), 3);
  cv::Mat f;
  ASSERT_TRUE(src->Read(&f));
  EXPECT_EQ(f.at<cv::Vec3b>(0, 0)[0], 10);
  EXPECT_EQ(src->next_index(), 1);
  EXPECT_THROW(FrameSource::Open((dir_ / "%s.png").string()), std::runtime_error);
  EXPECT_THROW(FrameSource::Open((dir_ / "%d_%d.png").string()), std::runtime_error);
}

TEST_F(FrameSourceTest, MissingAndEmptyInputsFailWithThePath) {
  try {
    FrameSource::Open((dir_ / "nope.mp4").string());
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("nope.mp4"), std::string::npos);
  }
  EXPECT_THROW(FrameSource::Open(dir_.string()), std::runtime_error);  // empty directory
  std::ofstream(dir_ / "garbage.mp4") << "this is not a video";
  EXPECT_THROW(FrameSource::Open((dir_ / "garbage.mp4").string()), std::runtime_error);
}

TEST_F(FrameSourceTest, UnreadableImageStopsWithFrameNumber) {
  cv::imwrite((dir_ / "a.png").string(), Frame(0));
  std::ofstream(dir_ / "b.png") << "broken";
  auto src = FrameSource::Open(dir_.string());
  cv::Mat f;
  EXPECT_TRUE(src->Read(&f));
  EXPECT_FALSE(src->Read(&f));
  EXPECT_NE(src->error().find("frame 1"), std::string::npos);
}

TEST_F(FrameSourceTest, VideoRoundTrip) {
  const std::string path = WriteVideo(5, 5);
  auto src = FrameSource::Open(path);
  ASSERT_TRUE(src->fps().has_value());
  EXPECT_NEAR(*src->fps(), 12.0, 1e-6);
  cv::Mat f;
  int n = 0;
  while (src->Read(&f)) ++n;
  EXPECT_EQ(n, 5);
  EXPECT_TRUE(src->error().empty());
}

// Every frame of a pass after Rewind() is byte for byte the first pass's, with the indices
// from 0 again: what `bench` relies on when it loops a clip by seeking instead of re-opening.
void ExpectRewindRepeatsThePass(FrameSource* src) {
  std::vector<cv::Mat> first;
  cv::Mat f;
  while (src->Read(&f)) first.push_back(f.clone());
  ASSERT_TRUE(src->error().empty());
  ASSERT_GE(first.size(), 2u);
  for (int pass = 0; pass < 2; ++pass) {
    ASSERT_TRUE(src->Rewind());
    EXPECT_EQ(src->next_index(), 0);
    size_t n = 0;
    while (src->Read(&f)) {
      ASSERT_LT(n, first.size());
      EXPECT_TRUE(SamePixels(f, first[n])) << "pass " << pass << " frame " << n;
      ++n;
      EXPECT_EQ(src->next_index(), static_cast<int>(n));
    }
    EXPECT_EQ(n, first.size());
    EXPECT_TRUE(src->error().empty());
  }
}

TEST_F(FrameSourceTest, RewindRepeatsAVideo) {
  // Distinct frames (a moving bar), so that a seek landing on the wrong frame would show.
  const std::string path = (dir_ / "bar.mp4").string();
  {
    cv::VideoWriter w(path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), 12.0,
                      cv::Size(64, 48));
    ASSERT_TRUE(w.isOpened());
    for (int i = 0; i < 9; ++i) {
      cv::Mat m(48, 64, CV_8UC3, cv::Scalar(40, 40, 40));
      m.colRange(i * 6, i * 6 + 8).setTo(cv::Scalar(250, 200, 100));
      w.write(m);
    }
  }
  auto src = FrameSource::Open(path);
  ExpectRewindRepeatsThePass(src.get());
}

// The shipped clip is H.264 (High profile): the seek must restart decoding at its key frame.
TEST_F(FrameSourceTest, RewindRepeatsTheShippedClip) {
  auto src =
      FrameSource::Open(std::string(FOEGROUND_SOURCE_DIR) + "/data/udacity-highway/test_video.mp4");
  ExpectRewindRepeatsThePass(src.get());
}

TEST_F(FrameSourceTest, RewindRepeatsAnImageList) {
  for (int i = 0; i < 3; ++i)
    cv::imwrite((dir_ / ("f" + std::to_string(i) + ".png")).string(), Frame(i));
  auto src = FrameSource::Open(dir_.string());
  ExpectRewindRepeatsThePass(src.get());
}

TEST_F(FrameSourceTest, IgnoreMaskIsReadAsGrayAndMustFitTheFrames) {
  const std::string path = (dir_ / "hood.png").string();
  cv::Mat mask(48, 64, CV_8UC3, cv::Scalar(0, 0, 0));
  mask.rowRange(40, 48).setTo(cv::Scalar(255, 255, 255));
  cv::imwrite(path, mask);
  const cv::Mat read = ReadIgnoreMask(path, cv::Size(64, 48));
  EXPECT_EQ(read.type(), CV_8UC1);
  EXPECT_EQ(cv::countNonZero(read), 8 * 64);
  try {
    ReadIgnoreMask(path, cv::Size(32, 24));
    FAIL() << "no error for a mask of another size";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), path + ": mask is 64x48 but frames are 32x24");
  }
  const std::string missing = (dir_ / "missing.png").string();
  try {
    ReadIgnoreMask(missing, cv::Size(64, 48));
    FAIL() << "no error for a missing mask";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), missing + ": unreadable mask image");
  }
}

// A source whose frames are numbered in their first pixel and that can fail like a decoder
// (false with an error) or throw at a given frame; it counts its reads.
class FakeSource : public FrameSource {
 public:
  FakeSource(int frames, bool throw_at_end, std::atomic<int>* reads)
      : frames_(frames), throw_at_end_(throw_at_end), reads_(reads) {
    description_ = "fake";
  }
  bool Read(cv::Mat* frame) override {
    ++*reads_;
    if (next_index_ >= frames_) {
      if (throw_at_end_) throw std::runtime_error("fake: decoder exploded");
      error_ = "fake: stops decoding at frame " + std::to_string(next_index_);
      return false;
    }
    *frame = cv::Mat(4, 4, CV_8UC3, cv::Scalar(next_index_, 0, 0));
    ++next_index_;
    return true;
  }
  std::optional<int> frame_count() const override { return frames_ + 1; }
  std::string FrameName(int index) const override { return "fake#" + std::to_string(index); }

 private:
  int frames_;
  bool throw_at_end_;
  std::atomic<int>* reads_;
};

// Decoding ahead changes nothing the caller can see: same frames, indices, error at the same
// place, names and counts.
TEST(PrefetchingFrameSource, SameFramesIndicesAndErrorAsTheSource) {
  std::atomic<int> reads{0};
  auto fake = std::make_unique<FakeSource>(7, false, &reads);
  cv::Mat f;
  ASSERT_TRUE(fake->Read(&f));  // as `run` does: the first frame read before wrapping
  PrefetchingFrameSource src(std::move(fake), 2);
  EXPECT_EQ(src.next_index(), 1);
  EXPECT_EQ(*src.frame_count(), 8);
  EXPECT_EQ(src.FrameName(3), "fake#3");
  EXPECT_EQ(src.description(), "fake");
  for (int i = 1; i < 7; ++i) {
    ASSERT_TRUE(src.Read(&f));
    EXPECT_EQ(f.at<cv::Vec3b>(0, 0)[0], i);
    EXPECT_EQ(src.next_index(), i + 1);
    EXPECT_TRUE(src.error().empty());
  }
  EXPECT_FALSE(src.Read(&f));
  EXPECT_EQ(src.error(), "fake: stops decoding at frame 7");
  EXPECT_FALSE(src.Read(&f));  // stays at the end
}

TEST(PrefetchingFrameSource, RethrowsTheSourcesExceptionWhereItHappened) {
  std::atomic<int> reads{0};
  PrefetchingFrameSource src(std::make_unique<FakeSource>(3, true, &reads), 2);
  cv::Mat f;
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(src.Read(&f));
  EXPECT_THROW(src.Read(&f), std::runtime_error);
}

// Bounded: the decoder stops capacity frames ahead (plus the one it holds while the queue is
// full) and does not read the input to its end; destroying the source mid-input stops it.
TEST(PrefetchingFrameSource, DecodesOnlyAFewFramesAheadAndStopsWhenDestroyed) {
  std::atomic<int> reads{0};
  {
    PrefetchingFrameSource src(std::make_unique<FakeSource>(1000, false, &reads), 3);
    cv::Mat f;
    ASSERT_TRUE(src.Read(&f));
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    EXPECT_LE(reads.load(), 1 + 3 + 1);
  }
  EXPECT_LE(reads.load(), 1 + 3 + 1);
}

// make_gray: each frame comes with its gray image, made on the decoding thread by ToGray (what
// the pipeline would make of it), in a buffer of its own; without it, and at the end, the gray
// image is empty. (On real pixels: PrefetchedVideoHasTheSamePixels.)
TEST(PrefetchingFrameSource, MakesEachFramesGrayImage) {
  std::atomic<int> reads{0};
  PrefetchingFrameSource src(std::make_unique<FakeSource>(4, false, &reads), 2, true);
  cv::Mat f, g, previous;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(src.Read(&f, &g));
    cv::Mat expected;
    ToGray(f, &expected);
    ASSERT_EQ(g.type(), CV_8UC1);
    EXPECT_EQ(cv::norm(g, expected, cv::NORM_INF), 0.0) << i;
    EXPECT_NE(g.data, previous.data) << i;
    EXPECT_GE(src.last_gray_ms(), 0.0);
    previous = g;
  }
  EXPECT_FALSE(src.Read(&f, &g));
  EXPECT_TRUE(g.empty());
  PrefetchingFrameSource plain(std::make_unique<FakeSource>(2, false, &reads), 2);
  ASSERT_TRUE(plain.Read(&f, &g));
  EXPECT_TRUE(g.empty());
  EXPECT_EQ(plain.last_gray_ms(), 0.0);
}

// A real input through the thread: the shipped-style video round trip gives the same pixels,
// and the gray images made on the decoding thread are those of the frames.
TEST_F(FrameSourceTest, PrefetchedVideoHasTheSamePixels) {
  const std::string path = WriteVideo(9, 20);
  auto direct = FrameSource::Open(path);
  PrefetchingFrameSource prefetched(FrameSource::Open(path), 2, /*make_gray=*/true);
  cv::Mat a, b, gray, expected;
  int n = 0, lit = 0;
  while (direct->Read(&a)) {
    ASSERT_TRUE(prefetched.Read(&b, &gray));
    EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
    ToGray(a, &expected);
    ASSERT_EQ(gray.size(), a.size());
    EXPECT_EQ(cv::norm(gray, expected, cv::NORM_INF), 0.0);
    lit += cv::countNonZero(gray) > 0;
    ++n;
  }
  EXPECT_GE(lit, n - 1);  // Frame(0) may be black; the others are not
  EXPECT_FALSE(prefetched.Read(&b));
  EXPECT_EQ(prefetched.error(), direct->error());
  EXPECT_EQ(n, 9);
}

}  // namespace
}  // namespace foeground
