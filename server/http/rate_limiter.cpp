#include "server/http/rate_limiter.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace uwbfuse::server::http {

RateLimiter::RateLimiter(double rate_per_s, double burst, std::size_t max_clients)
    : rate_(rate_per_s), burst_(burst), max_clients_(max_clients) {
  if (!(rate_ >= 0) || !std::isfinite(rate_)) throw std::invalid_argument("rate limit must be >= 0 requests/s");
  if (rate_ > 0 && !(burst_ >= 1)) throw std::invalid_argument("rate burst must be at least 1 request");
  if (rate_ > 0 && max_clients_ < 1) throw std::invalid_argument("rate limit client table must hold at least 1 address");
}

RateLimiter::Decision RateLimiter::admit(std::string_view client, Clock::time_point now) {
  Decision d;
  if (rate_ <= 0) return d;
  std::lock_guard lock(mutex_);
  auto it = buckets_.find(std::string(client));
  if (it == buckets_.end()) {
    if (buckets_.size() >= max_clients_) {
      buckets_.erase(lru_.back());
      lru_.pop_back();
      ++evicted_;
    }
    lru_.emplace_front(client);
    it = buckets_.emplace(lru_.front(), Bucket{burst_, now, false, lru_.begin()}).first;
  } else {
    lru_.splice(lru_.begin(), lru_, it->second.lru);
    const double elapsed = std::chrono::duration<double>(now - it->second.last).count();
    if (elapsed > 0) it->second.tokens = std::min(burst_, it->second.tokens + elapsed * rate_);
    it->second.last = std::max(it->second.last, now);
  }
  Bucket& b = it->second;
  if (b.tokens >= 1) {
    b.tokens -= 1;
    b.refusing = false;
    return d;
  }
  ++refused_;
  d.allowed = false;
  d.first_refusal = !b.refusing;
  b.refusing = true;
  const double wait_s = (1 - b.tokens) / rate_;
  d.retry_after = std::chrono::seconds(std::max<long long>(1, static_cast<long long>(std::ceil(wait_s))));
  return d;
}

std::size_t RateLimiter::clients() const {
  std::lock_guard lock(mutex_);
  return buckets_.size();
}

std::uint64_t RateLimiter::refused() const {
  std::lock_guard lock(mutex_);
  return refused_;
}

std::uint64_t RateLimiter::evicted() const {
  std::lock_guard lock(mutex_);
  return evicted_;
}

}  // namespace uwbfuse::server::http
