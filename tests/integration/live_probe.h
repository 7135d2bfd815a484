#pragma once
// What the live-source integration tests ask a running `uwbfuse serve`: its /api/v1/health, one
// source's entry there, how many fixes of an estimator it has stored; plus a bounded poll.
#include <chrono>
#include <cstddef>
#include <filesystem>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "server_process.h"  // TempDir

namespace uwbfuse::test {

nlohmann::json health(int port);
// The entry of source `name` in a health document (fails the test if there is none).
nlohmann::json source_named(const nlohmann::json& health, const std::string& name);
// Fixes stored for `source` ("uwb", "fused", ...), of one tag or (empty) all, up to 10000.
std::size_t fix_count(int port, const std::string& source, const std::string& tag = {});

// Polls `done` every 100 ms for at most `timeout`.
template <class F>
bool eventually(F&& done, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (done()) return true;
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
}

}  // namespace uwbfuse::test
