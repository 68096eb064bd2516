// `foeground synth`: renders a synthetic driving sequence with exact ground truth.
#include <cstdio>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

#include "foeground/synth/synth.h"
#include "tools/commands.h"

namespace foeground::tools {

void RegisterSynth(CLI::App& app) {
  auto options = std::make_shared<synth::SynthOptions>();
  auto size = std::make_shared<std::string>("960x540");
  std::string names;
  for (const auto& n : synth::ScenarioNames()) names += (names.empty() ? "" : ", ") + n;
  CLI::App* cmd = app.add_subcommand(
      "synth", "Render a synthetic driving scene with exact ground truth (docs/synth.md)");
  cmd->footer(
      "Writes DIR/frames/%06d.png, DIR/groundtruth/gt%06d.png, DIR/truth.jsonl (FOE, speed,\n"
      "object boxes per frame) and DIR/calib.yaml.\n"
      "\n"
      "Examples:\n"
      "  foeground synth --scenario overtake --out out/synth/overtake\n"
      "  foeground synth --scenario curve --frames 30 --size 480x270 --seed 3 --out /tmp/curve\n"
      "  foeground run /tmp/curve/frames --calib /tmp/curve/calib.yaml --out /tmp/curve/run");
  cmd->add_option("--scenario", options->scenario, "Scenario: " + names)->required();
  cmd->add_option("--out", options->out_dir, "Output directory")->required();
  cmd->add_option("--frames", options->frames, "Number of frames")->capture_default_str();
  cmd->add_option("--seed", options->seed, "Random seed")->capture_default_str();
  cmd->add_option("--size", *size, "Image size WxH")->capture_default_str();
  cmd->add_option("--fps", options->fps, "Frame rate")->capture_default_str();
  cmd->callback([options, size]() {
    int w = 0, h = 0;
    char x = 0, rest = 0;
    if (std::sscanf(size->c_str(), "%d%c%d%c", &w, &x, &h, &rest) != 3 || (x != 'x' && x != 'X')) {
      throw UsageError("--size: expected WxH, e.g. 960x540, got '" + *size + "'");
    }
    options->width = w;
    options->height = h;
    const synth::SynthResult r = synth::WriteSynthSequence(*options);
    if (!r.success) throw std::runtime_error(r.error);
    std::cout << "wrote " << r.frames_written << " frames of '" << options->scenario << "' to "
              << options->out_dir << " in " << r.seconds << " s (" << r.seconds / r.frames_written
              << " s/frame)\n";
  });
}

}  // namespace foeground::tools
