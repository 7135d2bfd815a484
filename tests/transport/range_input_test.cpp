// What FusionStage hands the engine for each device range (server/pipeline/range_input.h): the
// engine's anchor index, the distance and both DW1000 receive powers, unchanged, NaN included.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>

#include "server/pipeline/range_input.h"

using uwbfuse::pipeline::to_range;

namespace {

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

TEST_CASE("to_range: index, distance and both receive powers pass through bit for bit", "[pipeline]") {
  uwbfuse::drivers::AnchorRange r;
  r.anchor = "A3";
  r.d = 4.123456789012345;
  r.rssi = -79.19000000000001;
  r.fp_rssi = std::nextafter(-82.19, 0.0);
  const auto out = to_range(r, 5);
  CHECK(out.anchor == 5);
  CHECK(same_bits(out.d, r.d));
  CHECK(same_bits(out.rssi, r.rssi));
  CHECK(same_bits(out.fp_rssi, r.fp_rssi));
}

TEST_CASE("to_range: a power the device did not report stays NaN, the other stays itself", "[pipeline]") {
  uwbfuse::drivers::AnchorRange r;
  r.anchor = "A0";
  r.d = 1.5;
  r.fp_rssi = -90.0;   // rssi left at its default: not reported
  const auto out = to_range(r, 0);
  CHECK(std::isnan(out.rssi));
  CHECK(out.fp_rssi == -90.0);
  const auto none = to_range(uwbfuse::drivers::AnchorRange{"A1", 2.0}, 1);
  CHECK(std::isnan(none.rssi));
  CHECK(std::isnan(none.fp_rssi));
  CHECK(none.d == 2.0);
}
