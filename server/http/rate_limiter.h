#pragma once
// Per-client request rate limit: one token bucket per remote address, in a table of bounded size
// (when full, the address seen least recently is forgotten, i.e. gets a full bucket if it returns).
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <list>
#include <mutex>
#include <string>
#include <string_view>
#include <unordered_map>

namespace uwbfuse::server::http {

class RateLimiter {
 public:
  using Clock = std::chrono::steady_clock;
  struct Decision {
    bool allowed = true;
    bool first_refusal = false;   // refused, and the previous request of this client was allowed
    std::chrono::seconds retry_after{0};  // refused: whole seconds until one token is back (>= 1)
  };

  // rate 0 disables the limit (every request allowed, nothing remembered).
  RateLimiter(double rate_per_s, double burst, std::size_t max_clients);

  Decision admit(std::string_view client, Clock::time_point now = Clock::now());

  std::size_t clients() const;
  std::uint64_t refused() const;
  std::uint64_t evicted() const;

 private:
  struct Bucket {
    double tokens;
    Clock::time_point last;
    bool refusing = false;
    std::list<std::string>::iterator lru;
  };

  double rate_, burst_;        // set at construction
  std::size_t max_clients_;
  mutable std::mutex mutex_;   // guards every member below; admit() is called by every io thread
  std::list<std::string> lru_;  // most recently seen first
  std::unordered_map<std::string, Bucket> buckets_;
  std::uint64_t refused_ = 0, evicted_ = 0;
};

}  // namespace uwbfuse::server::http
