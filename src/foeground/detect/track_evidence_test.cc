#include "foeground/detect/track_evidence.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace foeground {
namespace {

// L <- decay L + l, clamped: the numbers follow from the defaults (decay 0.7, on 1.5, off 0.3,
// clamp [-4, 6]).
TEST(TrackEvidence, AccumulatesWithDecayAndHysteresis) {
  TrackEvidence e;
  const TrackEvidence::State& a = e.Update(7, 0, 1.0);
  EXPECT_DOUBLE_EQ(a.log_odds, 1.0);
  EXPECT_FALSE(a.moving);  // 1.0 < on
  const TrackEvidence::State& b = e.Update(7, 1, 1.0);
  EXPECT_DOUBLE_EQ(b.log_odds, 1.7);
  EXPECT_TRUE(b.moving);  // 1.7 > on
  const TrackEvidence::State& c = e.Update(7, 2, -0.5);
  EXPECT_NEAR(c.log_odds, 0.69, 1e-12);
  EXPECT_TRUE(c.moving);  // below on, above off: stays moving
  const TrackEvidence::State& d = e.Update(7, 3, -0.5);
  EXPECT_NEAR(d.log_odds, -0.017, 1e-12);
  EXPECT_FALSE(d.moving);  // below off
}

TEST(TrackEvidence, ClampsAndCountsUpdates) {
  TrackEvidence e;
  for (int f = 0; f < 10; ++f) e.Update(1, f, 3.0);
  const TrackEvidence::State& s = e.Update(1, 10, 3.0);
  EXPECT_DOUBLE_EQ(s.log_odds, 6.0);  // max_log_odds
  EXPECT_EQ(s.updates, 11);
  EXPECT_EQ(s.last_frame, 10);
  for (int f = 11; f < 30; ++f) e.Update(1, f, -3.0);
  EXPECT_DOUBLE_EQ(e.Update(1, 30, -3.0).log_odds, -4.0);  // min_log_odds
  EXPECT_EQ(e.Update(2, 30, 0.5).updates, 1);              // a new track's first vector
}

TEST(TrackEvidence, ForgetsTracksNotSeenAndStartsThemAfresh) {
  TrackEvidence e;
  e.Update(1, 0, 2.0);
  e.Update(2, 0, 2.0);
  e.Update(2, 2, 2.0);
  e.Prune(2);  // track 1 unseen for 2 frames: kept (forget_after_frames = 2)
  EXPECT_EQ(e.size(), 2u);
  e.Prune(3);  // now 3 frames: forgotten
  EXPECT_EQ(e.size(), 1u);
  const TrackEvidence::State& s = e.Update(1, 3, 0.5);
  EXPECT_EQ(s.updates, 1);
  EXPECT_DOUBLE_EQ(s.log_odds, 0.5);
}

TEST(TrackEvidence, RejectsBadOptions) {
  TrackEvidenceOptions o;
  o.decay = 0.0;
  EXPECT_THROW(TrackEvidence{o}, std::invalid_argument);
  o = {};
  o.off = 2.0;  // above on
  EXPECT_THROW(TrackEvidence{o}, std::invalid_argument);
  o = {};
  o.forget_after_frames = 0;
  EXPECT_THROW(TrackEvidence{o}, std::invalid_argument);
}

TEST(FrameLogOdds, IsNeutralAtZ0AndCapped) {
  EXPECT_DOUBLE_EQ(FrameLogOdds(2.5), 0.0);
  EXPECT_DOUBLE_EQ(FrameLogOdds(3.75), 1.0);
  EXPECT_DOUBLE_EQ(FrameLogOdds(100.0), 3.0);
  EXPECT_DOUBLE_EQ(FrameLogOdds(0.0), -1.0);
}

}  // namespace
}  // namespace foeground
