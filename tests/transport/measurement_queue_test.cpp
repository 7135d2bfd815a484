// The bounded queue between the readers and the fusion thread: drop-oldest-IMU-first when full,
// drops counted per source, never blocking a live producer; a file waits for room instead.
#include <catch2/catch.hpp>

#include <thread>

#include "server/pipeline/measurement_queue.h"

using namespace std::chrono_literals;
using uwbfuse::drivers::ImuReport;
using uwbfuse::drivers::Measurement;
using uwbfuse::drivers::RangeReport;
using uwbfuse::pipeline::MeasurementQueue;
using uwbfuse::pipeline::QueuedMeasurement;

namespace {
Measurement imu(double t) {
  ImuReport m;
  m.t = t;
  return m;
}
Measurement range(double t) {
  RangeReport m;
  m.t = t;
  return m;
}
double t_of(const QueuedMeasurement& q) {
  return std::visit([](const auto& v) -> double {
    if constexpr (requires { v.t; }) return v.t;
    else return -1;
  }, q.m);
}
}  // namespace

TEST_CASE("a full queue drops the oldest IMU sample first, and counts it against its source") {
  MeasurementQueue q(4, 2);
  q.push(0, range(1));  // UWB source 0
  q.push(1, imu(2));    // IMU source 1
  q.push(0, range(3));
  q.push(1, imu(4));
  q.push(0, range(5));  // full: imu(2) goes
  q.push(0, range(6));  // full: imu(4) goes
  q.push(0, range(7));  // full, no IMU left: the oldest (range 1) goes
  const auto c = q.counters();
  CHECK(c.dropped_imu == 2);
  CHECK(c.dropped_other == 1);
  CHECK(c.depth == 4);
  CHECK(c.high_water == 4);
  CHECK(c.pushed == 7);
  CHECK(q.drops_of(1) == 2);
  CHECK(q.drops_of(0) == 1);
  std::vector<double> order;
  QueuedMeasurement m;
  while (q.pop(m, 0ms)) order.push_back(t_of(m));
  CHECK(order == std::vector<double>{3, 5, 6, 7});
}

TEST_CASE("pop times out on an empty queue; close wakes it and keeps what is queued") {
  MeasurementQueue q(8, 1);
  QueuedMeasurement m;
  CHECK_FALSE(q.pop(m, 10ms));
  q.push(0, imu(1));
  q.close();
  q.push(0, imu(2));  // ignored after close
  REQUIRE(q.pop(m, 0ms));
  CHECK(t_of(m) == 1);
  CHECK_FALSE(q.pop(m, 10ms));
  CHECK(q.closed());
}

TEST_CASE("push_when_room waits for a pop instead of dropping, times out when none comes, and returns on close") {
  MeasurementQueue q(2, 1);
  q.push(0, imu(1));
  q.push(0, imu(2));
  Measurement third = imu(3);
  CHECK_FALSE(q.push_when_room(0, third, 20ms));  // full, nobody pops: not queued, not dropped
  CHECK(q.counters().dropped_imu == 0);
  CHECK(std::get<ImuReport>(third).t == 3);  // untouched: the caller still has it

  std::thread consumer([&] {
    std::this_thread::sleep_for(50ms);
    QueuedMeasurement m;
    q.pop(m, 0ms);
  });
  CHECK(q.push_when_room(0, third, 5000ms));
  consumer.join();
  std::vector<double> order;
  QueuedMeasurement m;
  while (q.pop(m, 0ms)) order.push_back(t_of(m));
  CHECK(order == std::vector<double>{2, 3});
  const auto c = q.counters();
  CHECK(c.dropped_imu + c.dropped_other == 0);
  CHECK(c.pushed == 3);

  q.push(0, imu(4));
  q.push(0, imu(5));
  std::thread closer([&] {
    std::this_thread::sleep_for(50ms);
    q.close();
  });
  Measurement sixth = imu(6);
  CHECK(q.push_when_room(0, sixth, 5000ms));  // woken by close; ignored like a push after close
  closer.join();
  CHECK(q.counters().depth == 2);
}
