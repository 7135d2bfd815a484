#pragma once
// API tokens (docs/security.md): random secrets shown once, stored only as their SHA-256, each with
// a role. `admin` can do everything `read` can, plus every mutating request.
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "server/store/store.h"

namespace uwbfuse::server::api {

enum class Role { read, admin };

const char* to_string(Role r);
std::optional<Role> parse_role(std::string_view s);
// Whether a token of role `have` may do what needs `need` (admin includes read).
inline bool satisfies(Role have, Role need) { return have == Role::admin || need == Role::read; }

inline constexpr std::string_view kTokenPrefix = "uwbf_";
// Prefix + 43 base64url characters = 32 bytes from OpenSSL's RAND_bytes. Throws
// std::runtime_error if the generator cannot be seeded (never falls back to a weak one).
std::string generate_token();
// The token of an `Authorization: Bearer <token>` header ("Bearer" case-insensitive), or nullopt.
std::optional<std::string_view> bearer_token(std::string_view authorization);

struct CreatedToken {
  std::int64_t id = 0;
  std::string token;   // the secret: print it once, it cannot be recovered
  Role role = Role::read;
  std::string name;
};
// Validates the name (0..64 printable characters), generates, stores the hash. Throws
// std::invalid_argument for a bad name.
CreatedToken create_token(store::Store& store, Role role, const std::string& name);

// Looks the token's hash up in the store on every call (one indexed row, Store::token_by_hash), so
// `uwbfuse token revoke` in another process takes effect on the next request. Thread-safe.
class Auth {
 public:
  explicit Auth(store::Store& store) : store_(store) {}
  // The role of a valid, unrevoked token; nullopt for anything else. Records last use (at most
  // once a minute per token, so reads do not turn into a write each).
  std::optional<Role> authenticate(std::string_view token) {
    const auto t = authenticate_token(token);
    return t ? std::optional<Role>(t->role) : std::nullopt;
  }
  struct Grant {
    std::int64_t id = 0;
    Role role = Role::read;
  };
  // The same check, also naming the token: a stream remembers it, to end when it is revoked.
  std::optional<Grant> authenticate_token(std::string_view token);
  // The active tokens whose role satisfies `need`, by id: what open streams may still run on.
  std::vector<std::int64_t> active_token_ids(Role need);

 private:
  store::Store& store_;
  std::mutex mu_;
  std::unordered_map<std::int64_t, std::int64_t> last_touch_ms_;  // one entry per token that was used
};

}  // namespace uwbfuse::server::api
