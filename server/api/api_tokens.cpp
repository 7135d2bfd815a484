#include "server/api/api_tokens.h"

#include <stdexcept>

#include "server/api/crypto.h"
#include "server/os/wall_clock.h"
#include "server/text/utf8.h"

namespace uwbfuse::server::api {
namespace {

constexpr std::size_t kTokenBytes = 32;
constexpr std::size_t kMaxTokenLength = 256;   // a real one is 48 characters; longer is junk
constexpr std::size_t kMaxNameLength = 64;
constexpr std::int64_t kTouchIntervalMs = 60'000;
constexpr int kMaxActiveTokens = 10'000;

std::string base64url(const unsigned char* p, std::size_t n) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";
  std::string out;
  std::uint32_t acc = 0;
  int bits = 0;
  for (std::size_t i = 0; i < n; ++i) {
    acc = (acc << 8) | p[i];
    bits += 8;
    while (bits >= 6) {
      bits -= 6;
      out += kAlphabet[(acc >> bits) & 63];
    }
  }
  if (bits > 0) out += kAlphabet[(acc << (6 - bits)) & 63];  // unpadded, as RFC 4648 §5 allows
  return out;
}

}  // namespace

const char* to_string(Role r) { return r == Role::admin ? "admin" : "read"; }

std::optional<Role> parse_role(std::string_view s) {
  if (s == "read") return Role::read;
  if (s == "admin") return Role::admin;
  return std::nullopt;
}

std::string generate_token() {
  const std::string raw = random_bytes(kTokenBytes);
  return std::string(kTokenPrefix) + base64url(reinterpret_cast<const unsigned char*>(raw.data()), raw.size());
}

std::optional<std::string_view> bearer_token(std::string_view h) {
  constexpr std::string_view kScheme = "bearer";
  if (h.size() <= kScheme.size()) return std::nullopt;
  for (std::size_t i = 0; i < kScheme.size(); ++i)
    if ((h[i] | 0x20) != kScheme[i]) return std::nullopt;
  if (h[kScheme.size()] != ' ') return std::nullopt;
  h.remove_prefix(kScheme.size());
  while (!h.empty() && h.front() == ' ') h.remove_prefix(1);
  while (!h.empty() && (h.back() == ' ' || h.back() == '\t')) h.remove_suffix(1);
  if (h.empty()) return std::nullopt;
  return h;
}

CreatedToken create_token(store::Store& store, Role role, const std::string& name) {
  if (text::utf8_characters(name) > kMaxNameLength)
    throw std::invalid_argument("token name must be at most " + std::to_string(kMaxNameLength) + " characters");
  for (unsigned char c : name)
    if (c < 0x20 || c == 0x7f) throw std::invalid_argument("token name must not contain control characters");
  CreatedToken t;
  t.token = generate_token();
  t.role = role;
  t.name = name;
  t.id = store.add_token(name, to_string(role), sha256_hex(t.token), os::wall_clock_ms());
  return t;
}

std::optional<Auth::Grant> Auth::authenticate_token(std::string_view token) {
  if (token.empty() || token.size() > kMaxTokenLength || token.substr(0, kTokenPrefix.size()) != kTokenPrefix)
    return std::nullopt;
  const std::string hash = sha256_hex(token);
  // The lookup's time may depend on the stored hashes near this one, which tells an attacker
  // nothing: finding a token from its hash is SHA-256's preimage problem. The row is compared again
  // in constant time so that only an exact match is taken, whatever the engine's text equality.
  auto match = store_.token_by_hash(hash);
  if (!match || match->revoked || !equal_constant_time(match->hash, hash)) return std::nullopt;
  const auto role = parse_role(match->role);
  if (!role) return std::nullopt;
  const std::int64_t now = os::wall_clock_ms();
  bool touch = false;
  {
    std::lock_guard lk(mu_);
    auto& last = last_touch_ms_[match->id];
    if (now - last >= kTouchIntervalMs) {
      last = now;
      touch = true;
    }
  }
  if (touch) store_.touch_token(match->id, now);
  return Grant{match->id, *role};
}

std::vector<std::int64_t> Auth::active_token_ids(Role need) {
  std::vector<std::int64_t> ids;
  for (const auto& t : store_.tokens(true, kMaxActiveTokens)) {
    const auto role = parse_role(t.role);
    if (role && satisfies(*role, need)) ids.push_back(t.id);
  }
  return ids;  // store_.tokens() gives them by id
}

}  // namespace uwbfuse::server::api
