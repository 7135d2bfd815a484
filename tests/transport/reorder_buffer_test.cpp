// The merge of the sources into time order before the engines.
#include <catch2/catch.hpp>

#include "server/pipeline/reorder_buffer.h"

using uwbfuse::drivers::AnchorPosition;
using uwbfuse::drivers::ImuReport;
using uwbfuse::drivers::RangeReport;
using uwbfuse::pipeline::QueuedMeasurement;
using uwbfuse::pipeline::ReorderBuffer;

namespace {
QueuedMeasurement imu(double t) {
  ImuReport m;
  m.t = t;
  return {1, m};
}
QueuedMeasurement range(double t) {
  RangeReport m;
  m.t = t;
  return {0, m};
}
// A gateway's line: t on its own clock, happened_s when that was on the run clock.
QueuedMeasurement stamped(QueuedMeasurement q, double happened_s) {
  q.happened_s = happened_s;
  return q;
}
double t_of(const QueuedMeasurement& q) {
  return std::visit([](const auto& v) -> double {
    if constexpr (requires { v.t; }) return v.t;
    else return -99;
  }, q.m);
}
}  // namespace

TEST_CASE("measurements leave in time order once the window has passed") {
  ReorderBuffer b(16, 0.1);
  std::vector<double> out;
  auto emit = [&](QueuedMeasurement q) { out.push_back(t_of(q)); };
  b.push(imu(1.000), emit);
  b.push(imu(1.010), emit);
  b.push(range(1.005), emit);  // arrived after a newer IMU sample
  b.push(imu(1.020), emit);
  b.release_due(1.100, emit);  // due: t <= 1.000
  CHECK(out == std::vector<double>{1.000});
  b.release_due(1.115, emit);  // due: t <= 1.015
  CHECK(out == std::vector<double>{1.000, 1.005, 1.010});
  b.drain(emit);
  CHECK(out == std::vector<double>{1.000, 1.005, 1.010, 1.020});
  CHECK(b.counters().late == 0);
  CHECK(b.counters().forced == 0);
}

TEST_CASE("a full buffer releases its oldest at once; a measurement behind a released one is late") {
  ReorderBuffer b(2, 10.0);
  std::vector<double> out;
  auto emit = [&](QueuedMeasurement q) { out.push_back(t_of(q)); };
  b.push(imu(5), emit);
  b.push(imu(6), emit);
  b.push(imu(7), emit);  // full: 5 leaves
  CHECK(out == std::vector<double>{5});
  b.push(imu(4), emit);  // older than what left; 6 leaves to make room
  CHECK(out == std::vector<double>{5, 6});
  b.drain(emit);
  CHECK(out == std::vector<double>{5, 6, 4, 7});
  CHECK(b.counters().forced == 2);
  CHECK(b.counters().late == 1);
}

TEST_CASE("anchor positions (no time) leave before any timed measurement") {
  ReorderBuffer b(8, 0.1);
  std::vector<int> kinds;
  auto emit = [&](QueuedMeasurement q) { kinds.push_back(static_cast<int>(q.m.index())); };
  b.push(imu(1.0), emit);
  b.push({0, AnchorPosition{"A0", {0, 0, 0.3}}}, emit);
  b.release_due(0.0, emit);
  REQUIRE(kinds.size() == 1);
  CHECK(kinds[0] == 3);  // AnchorPosition
}

TEST_CASE("a gateway's lines are ordered by their own t and leave by when they happened") {
  ReorderBuffer b(16, 0.1);
  std::vector<double> out;
  auto emit = [&](QueuedMeasurement q) { out.push_back(t_of(q)); };
  // The gateway's clock is 1000 s ahead of the run clock; it sends 100 ms of IMU, then the range
  // measured in the middle of it.
  b.push(stamped(imu(1001.00), 1.00), emit);
  b.push(stamped(imu(1001.09), 1.09), emit);
  b.push(stamped(range(1001.05), 1.05), emit);
  b.release_due(1.099, emit);  // nothing happened 0.1 s ago yet (the gateway's t says nothing of that)
  CHECK(out.empty());
  b.release_due(1.101, emit);
  CHECK(out == std::vector<double>{1001.00});
  b.release_due(1.151, emit);  // the range, in its place before the newer IMU sample
  CHECK(out == std::vector<double>{1001.00, 1001.05});
  b.release_due(1.191, emit);
  CHECK(out == std::vector<double>{1001.00, 1001.05, 1001.09});
  CHECK(b.counters().late == 0);

  // A gateway behind the run clock: its t is long past, its lines still wait for the window.
  ReorderBuffer behind(16, 0.1);
  out.clear();
  behind.push(stamped(imu(-4.00), 2.00), emit);
  behind.push(stamped(range(-4.01), 1.99), emit);
  behind.release_due(2.05, emit);
  CHECK(out.empty());
  behind.release_due(2.101, emit);
  CHECK(out == std::vector<double>{-4.01, -4.00});
  CHECK(behind.counters().late == 0);
  CHECK(behind.counters().forced == 0);
}
