// FusionLiveness: the health's "ranges arrive but nothing is fused" verdict, on counters and
// time points given by the test (the rule is about wall time, so the clock is the input).
#include <catch2/catch.hpp>

#include "server/pipeline/fusion_liveness.h"

using uwbfuse::pipeline::FusionCounters;
using uwbfuse::pipeline::FusionLiveness;
using namespace std::chrono_literals;

namespace {

enum class Fixes { none, ok, degraded };

// Feeds 10 range reports per second for `seconds`, and a fix of the given quality with each.
void ranges_for(FusionLiveness& l, FusionCounters& c, FusionLiveness::Clock::time_point& now, int seconds,
                Fixes fixes, std::uint64_t FusionCounters::*counter = &FusionCounters::range_epochs) {
  for (int i = 0; i < seconds * 10; ++i) {
    now += 100ms;
    c.*counter += 1;
    if (fixes != Fixes::none) c.fixes += 1;
    if (fixes == Fixes::ok) c.fixes_ok += 1;
    l.update(c, now);
  }
}

}  // namespace

TEST_CASE("ranges without fixes: degraded after 10 s, with the count and what to check", "[liveness]") {
  FusionLiveness l;
  FusionCounters c;
  auto now = FusionLiveness::Clock::time_point{} + 1000s;
  l.update(c, now);
  CHECK_FALSE(l.stall_reason(now));  // nothing arrived yet: not a stall

  ranges_for(l, c, now, 9, Fixes::none);
  CHECK_FALSE(l.stall_reason(now));  // a tag starting up
  ranges_for(l, c, now, 3, Fixes::none);
  const auto why = l.stall_reason(now);
  REQUIRE(why);
  CHECK_THAT(*why, Catch::StartsWith("no trustworthy fix for 11 s while ranges arrive (120 range reports and 0 fixes"));
  CHECK_THAT(*why, Catch::Contains("not on one line"));

  // One fix ends it; fixes coming with the ranges keep it away.
  ranges_for(l, c, now, 20, Fixes::ok);
  CHECK_FALSE(l.stall_reason(now));
}

TEST_CASE("no ranges, no stall: a source that stopped is the sources' verdict, not fusion's", "[liveness]") {
  FusionLiveness l;
  FusionCounters c;
  auto now = FusionLiveness::Clock::time_point{} + 1000s;
  ranges_for(l, c, now, 15, Fixes::none);
  REQUIRE(l.stall_reason(now));
  now += 6s;  // ranges stopped arriving
  CHECK_FALSE(l.stall_reason(now));
}

TEST_CASE("the hint names unknown anchor ids, counted since the last fix", "[liveness]") {
  FusionLiveness l;
  FusionCounters c;
  auto now = FusionLiveness::Clock::time_point{} + 1000s;
  c.unknown_anchor = 7;  // a few at start, then fixes: forgotten
  ranges_for(l, c, now, 5, Fixes::ok);
  ranges_for(l, c, now, 12, Fixes::none, &FusionCounters::unknown_anchor);
  const auto why = l.stall_reason(now);
  REQUIRE(why);
  CHECK_THAT(*why, Catch::Contains("120 ranges named anchors with no known position"));
  CHECK_THAT(*why, Catch::Contains("TREK1000 anchor k is Ak"));
}

TEST_CASE("ranges before any anchor position: the hint says to give them", "[liveness]") {
  FusionLiveness l;
  FusionCounters c;
  auto now = FusionLiveness::Clock::time_point{} + 1000s;
  ranges_for(l, c, now, 12, Fixes::none, &FusionCounters::before_anchors);
  const auto why = l.stall_reason(now);
  REQUIRE(why);
  CHECK_THAT(*why, Catch::Contains("no anchor positions are known yet"));
}

TEST_CASE("fixes of quality degraded only (anchors on one line): still no trustworthy fix", "[liveness]") {
  FusionLiveness l;
  FusionCounters c;
  auto now = FusionLiveness::Clock::time_point{} + 1000s;
  ranges_for(l, c, now, 5, Fixes::ok);
  REQUIRE_FALSE(l.stall_reason(now));
  ranges_for(l, c, now, 12, Fixes::degraded);
  const auto why = l.stall_reason(now);
  REQUIRE(why);
  CHECK_THAT(*why, Catch::Contains("(120 range reports and 120 fixes of quality degraded or reinit since the last ok fix)"));
  ranges_for(l, c, now, 1, Fixes::ok);
  CHECK_FALSE(l.stall_reason(now));
}
