#pragma once

#include <cstddef>
#include <cstdint>
#include <memory_resource>
#include <unordered_map>

namespace foeground {

// Per-track accumulation of "moving" evidence over frames: log-odds with decay and hysteresis.
// Single vectors flicker frame to frame (a noisy LK match, a vector grazing an object's edge); a
// track that has looked like a mover for a few frames is one. Evidence decays so that a label
// can change when the object stops or the match was wrong.
struct TrackEvidenceOptions {
  // Each frame: L <- decay * L + l_frame. In (0, 1].
  double decay = 0.7;
  // Hysteresis: a track becomes moving when L > on, and stays moving while L > off. off <= on.
  double on = 1.5;
  double off = 0.3;
  // Clamp of L so that long histories stay changeable.
  double min_log_odds = -4.0;
  double max_log_odds = 6.0;
  // Tracks not seen for this many frames are forgotten (>= 1).
  int forget_after_frames = 2;

  void Check() const;
};

class TrackEvidence {
 public:
  explicit TrackEvidence(const TrackEvidenceOptions& options = {});

  struct State {
    double log_odds = 0.0;
    bool moving = false;
    int last_frame = -1;
    int updates = 0;  // frames whose evidence this track has had (1 = its first vector)
  };

  // Adds this frame's log-likelihood ratio for `track_id`; returns the updated state.
  const State& Update(std::int64_t track_id, int frame, double frame_log_odds);
  // Drops tracks not updated since frame - forget_after_frames.
  void Prune(int frame);
  void Clear() { states_.clear(); }
  size_t size() const { return states_.size(); }

 private:
  TrackEvidenceOptions options_;
  // The states' nodes come from a pool of their own: tracks are born and forgotten every frame
  // (about 100 a frame on the shipped clip), and a node per birth was a heap allocation each.
  // (The pool makes the class neither copyable nor movable.)
  std::pmr::unsynchronized_pool_resource pool_;
  std::pmr::unordered_map<std::int64_t, State> states_{&pool_};
};

// Converts an evidence z-score (how many noise sigmas a vector is from the static model) into
// a frame log-likelihood ratio: negative for consistent vectors, positive and capped for clear
// outliers. z0 is the score at which a frame is neutral.
double FrameLogOdds(double z, double z0 = 2.5, double gain = 0.8, double lo = -1.0,
                    double hi = 3.0);

}  // namespace foeground
