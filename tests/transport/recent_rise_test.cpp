#include <catch2/catch.hpp>

#include "server/pipeline/recent_rise.h"

using uwbfuse::pipeline::RecentRise;

TEST_CASE("RecentRise: a counter's rises count while the latest is under a minute old") {
  RecentRise r;
  CHECK(r.rise(0, 0.0) == 0);     // nothing lost yet
  CHECK(r.rise(5, 10.0) == 5);    // 5 lost
  CHECK(r.rise(5, 30.0) == 5);    // still recent
  CHECK(r.rise(7, 50.0) == 7);    // 2 more, 40 s later: the same episode
  CHECK(r.rise(7, 50.0 + RecentRise::kHoldS) == 7);
  CHECK(r.rise(7, 50.1 + RecentRise::kHoldS) == 0);  // a minute without a loss: recovered
  // A new loss starts a new count, the old episode's not in it.
  CHECK(r.rise(10, 200.0) == 3);
  CHECK(r.rise(10, 200.0 + RecentRise::kHoldS + 1.0) == 0);
}

TEST_CASE("RecentRise: a first look after losses reports them all") {
  RecentRise r;
  CHECK(r.rise(1234, 500.0) == 1234);
}
