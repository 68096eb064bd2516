// `foeground calibrate`: chessboard calibration of a camera into the OpenCV YAML the other
// subcommands read. The work is in foeground/io/chessboard_calibration.h; this file parses
// arguments and prints.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "foeground/io/calibration.h"
#include "foeground/io/chessboard_calibration.h"
#include "tools/commands.h"

namespace foeground::tools {
namespace {

struct CalibrateArgs {
  std::vector<std::string> images;
  std::string board;
  double square_mm = 25.0;
  double camera_height_m = 0.0;
  double fps = 0.0;
  std::vector<std::string> notes;
  std::string out;
  CLI::Option* square_mm_option = nullptr;
  CLI::Option* camera_height_option = nullptr;
  CLI::Option* fps_option = nullptr;
};

// "9x6" -> (9, 6).
void ParseBoard(const std::string& text, ChessboardCalibrationOptions* options) {
  int cols = 0, rows = 0;
  char x = 0, extra = 0;
  std::istringstream in(text);
  if (!(in >> cols >> x >> rows) || (x != 'x' && x != 'X') || (in >> extra)) {
    throw UsageError("--board: expected inner corners as COLSxROWS, e.g. 9x6, got '" + text + "'");
  }
  options->board_cols = cols;
  options->board_rows = rows;
}

std::string Fixed(double v, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*f", decimals, v);
  return buffer;
}

void RunCalibrate(const CalibrateArgs& args) {
  ChessboardCalibrationOptions options;
  ParseBoard(args.board, &options);
  options.square_size_mm = args.square_mm;
  try {
    options.Check();
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--board/--square-mm: ") + e.what());
  }

  // Validate the rig facts before the (slow) detection rather than when saving.
  Camera rig;
  if (args.camera_height_option->count() > 0) rig.camera_height_m = args.camera_height_m;
  if (args.fps_option->count() > 0) rig.fps = args.fps;
  try {
    rig.Check();
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--camera-height/--fps: ") + e.what());
  }
  const std::filesystem::path out_folder = std::filesystem::path(args.out).parent_path();
  if (!out_folder.empty() && !std::filesystem::is_directory(out_folder)) {
    throw std::runtime_error(args.out + ": folder " + out_folder.string() + " does not exist");
  }

  const ChessboardCalibrationReport report = CalibrateChessboardFiles(args.images, options);
  for (const RejectedImage& r : report.rejected) {
    std::cerr << "rejected " << r.name << ": " << r.reason << "\n";
  }
  if (!report.success) throw std::runtime_error(report.failure_reason);

  // Board distances are only meaningful in real units, i.e. when the square size was given.
  const bool show_distance = args.square_mm_option->count() > 0;
  size_t name_width = 5;
  for (const ChessboardViewError& v : report.views)
    name_width = std::max(name_width, v.name.size());
  std::cout << std::left;
  std::cout.width(static_cast<std::streamsize>(name_width + 2));
  std::cout << "image"
            << "detector      rms_px" << (show_distance ? "  distance_m" : "") << "\n";
  for (const ChessboardViewError& v : report.views) {
    std::string detector = ChessboardDetectorName(v.detector);
    detector.resize(12, ' ');
    std::string rms = Fixed(v.rms_px, 3);
    rms.insert(0, rms.size() < 8 ? 8 - rms.size() : 0, ' ');
    std::cout.width(static_cast<std::streamsize>(name_width + 2));
    std::cout << v.name << detector << rms;
    if (show_distance) {
      std::string d = Fixed(v.board_distance_m, 3);
      d.insert(0, d.size() < 12 ? 12 - d.size() : 0, ' ');
      std::cout << d;
    }
    std::cout << "\n";
  }

  Camera camera = report.camera;
  camera.camera_height_m = rig.camera_height_m;
  camera.fps = rig.fps;
  const size_t total = report.views.size() + report.rejected.size();
  std::cout << "usable images: " << report.views.size() << " of " << total << " ("
            << report.rejected.size() << " rejected)\n"
            << "RMS reprojection error: " << Fixed(report.rms_px, 3) << " px\n"
            << "fx " << Fixed(camera.fx(), 2) << "  fy " << Fixed(camera.fy(), 2) << "  cx "
            << Fixed(camera.cx(), 2) << "  cy " << Fixed(camera.cy(), 2) << "\n"
            << "distortion (k1 k2 p1 p2 k3):";
  for (double d : camera.distortion) std::cout << " " << Fixed(d, 5);
  std::cout << "\n";

  std::string comment = "Written by foeground calibrate: " + std::to_string(report.views.size()) +
                        " of " + std::to_string(total) + " images, " + args.board +
                        " inner-corner chessboard, RMS " + Fixed(report.rms_px, 3) + " px.";
  if (camera.camera_height_m || camera.fps) {
    comment +=
        "\ncamera_height / fps are not measured by the calibration; they were given on the "
        "command line.";
  }
  for (const std::string& note : args.notes) comment += "\n" + note;
  SaveOpenCvCalibration(args.out, camera, report.rms_px, comment);
  std::cout << "wrote " << args.out << "\n";
}

}  // namespace

void RegisterCalibrate(CLI::App& app) {
  auto args = std::make_shared<CalibrateArgs>();
  CLI::App* sub = app.add_subcommand(
      "calibrate", "Calibrate a camera from chessboard images and write an OpenCV YAML file");
  sub->add_option("images", args->images, "Chessboard images (all the same size)")
      ->required()
      ->expected(1, -1);
  sub->add_option("--board", args->board,
                  "Inner corners of the board as COLSxROWS (squares minus one), e.g. 9x6")
      ->required();
  args->square_mm_option =
      sub->add_option("--square-mm", args->square_mm,
                      "Square edge length in mm (default 25); affects only the reported board "
                      "distances, not the intrinsics")
          ->check(CLI::PositiveNumber);
  args->camera_height_option =
      sub->add_option("--camera-height", args->camera_height_m,
                      "Height of the camera above the road in metres, stored in the file")
          ->check(CLI::PositiveNumber);
  args->fps_option =
      sub->add_option("--fps", args->fps, "Frame rate of the footage, stored in the file")
          ->check(CLI::PositiveNumber);
  sub->add_option("--note", args->notes,
                  "A comment line to write at the top of the file (repeatable), e.g. where the "
                  "camera height comes from")
      ->allow_extra_args(false);
  sub->add_option("--out", args->out, "Output calibration file (.yaml, or .xml for XML)")
      ->required();
  sub->footer(
      "Example:\n"
      "  foeground calibrate camera_cal/*.jpg --board 9x6 --camera-height 1.4 --fps 25 \\\n"
      "      --out calib.yaml\n"
      "\n"
      "Images without the full board are listed on stderr as rejected and skipped; at least 3\n"
      "usable images are needed. Prints the RMS reprojection error overall and per image.\n"
      "See docs/calibrate.md.");
  sub->callback([args]() { RunCalibrate(*args); });
}

}  // namespace foeground::tools
