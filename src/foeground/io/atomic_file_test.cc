#include "foeground/io/atomic_file.h"

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "foeground/io/file_size_limit.h"

namespace foeground {
namespace {

namespace fs = std::filesystem;

class WriteFileAtomicTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("foeground_atomic_file_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  static std::string Read(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }

  // The names in the folder: a failed write must leave no temporary behind.
  std::vector<std::string> Files() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename());
    std::sort(names.begin(), names.end());
    return names;
  }

  // The message of WriteFileAtomic(path, bytes); fails the test when nothing is thrown.
  static std::string ErrorOf(const std::string& path, const std::string& bytes) {
    try {
      WriteFileAtomic(path, bytes);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    ADD_FAILURE() << "no error writing " << path;
    return "";
  }

  fs::path dir_;
};

TEST_F(WriteFileAtomicTest, WritesAndReplacesLeavingNoTemporary) {
  WriteFileAtomic(Path("a.txt"), std::string("first"));
  WriteFileAtomic(Path("a.txt"), std::string("second, longer"));
  const std::vector<unsigned char> bytes = {0, 1, 2, 255};
  WriteFileAtomic(Path("b.bin"), bytes);
  EXPECT_EQ(Read(Path("a.txt")), "second, longer");
  EXPECT_EQ(Read(Path("b.bin")), std::string("\0\1\2\xff", 4));
  EXPECT_EQ(Files(), (std::vector<std::string>{"a.txt", "b.bin"}));
}

TEST_F(WriteFileAtomicTest, MissingFolderCannotBeWritten) {
  const std::string path = Path("no/such/folder/a.txt");
  EXPECT_EQ(ErrorOf(path, "x"), path + ": cannot write (No such file or directory)");
}

// A write that fails part-way (here at a file-size limit, the same failing write(2) as a full
// disk) names the file and the reason, creates nothing and leaves an existing file as it was.
TEST_F(WriteFileAtomicTest, FailedWriteLeavesNoFileAndTheOldOneIntact) {
  WriteFileAtomic(Path("old.txt"), std::string("old content"));
  const std::string big(64 << 10, 'x');
  {
    test_limits::FileSizeLimit limit(4096);
    if (!limit.ok()) GTEST_SKIP() << "cannot lower RLIMIT_FSIZE here";
    EXPECT_EQ(ErrorOf(Path("new.txt"), big), Path("new.txt") + ": write failed (File too large)");
    EXPECT_EQ(ErrorOf(Path("old.txt"), big), Path("old.txt") + ": write failed (File too large)");
    WriteFileAtomic(Path("small.txt"), std::string(100, 'y'));  // under the limit: written
  }
  EXPECT_EQ(Read(Path("old.txt")), "old content");
  EXPECT_EQ(Files(), (std::vector<std::string>{"old.txt", "small.txt"}));
}

TEST_F(WriteFileAtomicTest, RefusedRenameRemovesTheTemporary) {
  fs::create_directories(dir_ / "target" / "inside");  // a non-empty folder cannot be replaced
  const std::string error = ErrorOf(Path("target"), "x");
  EXPECT_EQ(error.rfind(Path("target") + ": cannot rename into place (", 0), 0u) << error;
  EXPECT_EQ(Files(), (std::vector<std::string>{"target"}));
}

}  // namespace
}  // namespace foeground
