#include "foeground/detect/track_evidence.h"

#include <algorithm>
#include <stdexcept>

namespace foeground {

void TrackEvidenceOptions::Check() const {
  if (!(decay > 0.0 && decay <= 1.0))
    throw std::invalid_argument("TrackEvidenceOptions.decay must be in (0, 1]");
  if (!(off <= on)) throw std::invalid_argument("TrackEvidenceOptions.off must be <= on");
  if (!(min_log_odds < max_log_odds)) {
    throw std::invalid_argument("TrackEvidenceOptions.min_log_odds must be < max_log_odds");
  }
  if (forget_after_frames < 1) {
    throw std::invalid_argument("TrackEvidenceOptions.forget_after_frames must be >= 1");
  }
}

TrackEvidence::TrackEvidence(const TrackEvidenceOptions& options) : options_(options) {
  options_.Check();
}

const TrackEvidence::State& TrackEvidence::Update(std::int64_t track_id, int frame,
                                                  double frame_log_odds) {
  State& s = states_[track_id];
  s.log_odds = std::clamp(options_.decay * s.log_odds + frame_log_odds, options_.min_log_odds,
                          options_.max_log_odds);
  s.moving = s.moving ? s.log_odds > options_.off : s.log_odds > options_.on;
  s.last_frame = frame;
  ++s.updates;
  return s;
}

void TrackEvidence::Prune(int frame) {
  for (auto it = states_.begin(); it != states_.end();) {
    if (frame - it->second.last_frame > options_.forget_after_frames) {
      it = states_.erase(it);
    } else {
      ++it;
    }
  }
}

double FrameLogOdds(double z, double z0, double gain, double lo, double hi) {
  return std::clamp(gain * (z - z0), lo, hi);
}

}  // namespace foeground
