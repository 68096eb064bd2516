// `foeground eval`: scores a detector output directory against ground truth.
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

#include "foeground/eval/evaluate.h"
#include "foeground/io/atomic_file.h"
#include "tools/commands.h"

namespace foeground::tools {

void RegisterEval(CLI::App& app) {
  auto options = std::make_shared<eval::EvalOptions>();
  auto json_path = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand(
      "eval", "Score detector output against ground-truth masks and truth (docs/eval.md)");
  cmd->footer(
      "--pred is the output directory of foeground run; --gt a foeground synth sequence, a\n"
      "CDnet 2014 sequence (or its groundtruth folder) or a folder of DAVIS masks.\n"
      "\n"
      "Examples:\n"
      "  foeground synth --scenario overtake --out /tmp/overtake\n"
      "  foeground run /tmp/overtake/frames --calib /tmp/overtake/calib.yaml --out /tmp/pred\n"
      "  foeground eval --pred /tmp/pred --gt /tmp/overtake --json /tmp/eval.json\n"
      "  foeground eval --pred out/davis --gt ../shared/data/davis-car-shadow/masks --min-iou 0.3");
  cmd->add_option("--pred", options->pred_dir, "Detector output directory (foeground run)")
      ->required();
  cmd->add_option("--gt", options->gt_dir,
                  "Ground truth: synth/CDnet sequence, its groundtruth folder, or DAVIS masks")
      ->required();
  cmd->add_option("--json", *json_path, "Write the full report (with per-frame values) as JSON");
  cmd->add_option("--min-iou", options->min_iou, "IoU for an object match")->capture_default_str();
  cmd->add_flag("--shadow-is-background", options->gt_read.shadow_is_background,
                "Count CDnet shadow pixels (50) as background instead of ignoring them");
  cmd->callback([options, json_path]() {
    const eval::EvalReport report = eval::Evaluate(*options);
    if (!report.success) throw std::runtime_error(report.error);
    std::cout << eval::FormatReport(report);
    if (!json_path->empty()) {
      WriteFileAtomic(*json_path, eval::ReportToJson(report).dump(2) + "\n");
    }
  });
}

}  // namespace foeground::tools
