// `uwbfuse token create|list|revoke`: API tokens (docs/security.md). The token is printed once by
// `create`; the database keeps only its SHA-256, so a lost token is revoked and replaced, never
// recovered.
#include <cstdio>
#include <ctime>
#include <string>
#include <vector>

#include "server/api/api_tokens.h"
#include "server/api/fix_params.h"
#include "server/cli/args.h"
#include "server/cli/commands.h"
#include "server/cli/defaults.h"
#include "server/store/store.h"

namespace uwbfuse::cli {
namespace {

constexpr const char* kTokenUsage =
    "usage: uwbfuse token create --role read|admin [--name TEXT] [--db PATH] [--migrations DIR]\n"
    "       uwbfuse token list [--db PATH]\n"
    "       uwbfuse token revoke ID [--db PATH]\n";

std::string iso_utc(std::int64_t ms) {
  const std::time_t s = static_cast<std::time_t>(ms / 1000);
  std::tm tm{};
  gmtime_r(&s, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

server::store::StoreOptions store_options(Args& args) {
  server::store::StoreOptions o;
  o.path = args.take_or("db", "data/uwbfuse.db");
  o.migrations_dir = args.take_or("migrations", default_migrations_dir());
  return o;
}

}  // namespace

int run_token(std::vector<std::string> argv) {
  if (argv.empty()) throw UsageError(std::string("a subcommand is needed\n") + kTokenUsage);
  const std::string sub = argv.front();
  argv.erase(argv.begin());
  std::string id_text;
  if (sub == "revoke") {
    if (argv.empty() || argv.front().rfind("--", 0) == 0) throw UsageError("token revoke needs the token ID (see `uwbfuse token list`)");
    id_text = argv.front();
    argv.erase(argv.begin());
  }
  Args args(std::move(argv));
  if (sub == "create") {
    const std::string role_text = args.take_required("role");
    const auto role = server::api::parse_role(role_text);
    if (!role) throw UsageError("--role must be 'read' or 'admin', got '" + role_text + "'");
    const std::string name = args.take_or("name", "");
    auto options = store_options(args);
    args.finish();
    const auto store_owner = server::store::open_store(options);
    server::store::Store& store = *store_owner;
    server::api::CreatedToken t;
    try {
      t = server::api::create_token(store, *role, name);
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--name: ") + e.what());
    }
    std::fprintf(stderr, "created token %lld (role %s) in %s; it is shown only this once:\n",
                 static_cast<long long>(t.id), server::api::to_string(t.role), store.path().c_str());
    std::printf("%s\n", t.token.c_str());
    return 0;
  }
  if (sub == "list") {
    auto options = store_options(args);
    args.finish();
    const auto store_owner = server::store::open_store(options);
    server::store::Store& store = *store_owner;
    std::printf("%-6s %-6s %-8s %-20s %-20s %s\n", "id", "role", "state", "created (UTC)", "last used (UTC)", "name");
    for (const auto& t : store.tokens()) {
      std::printf("%-6lld %-6s %-8s %-20s %-20s %s\n", static_cast<long long>(t.id), t.role.c_str(),
                  t.revoked ? "revoked" : "active", iso_utc(t.created_ts).c_str(),
                  t.last_used_ts ? iso_utc(*t.last_used_ts).c_str() : "never", t.name.c_str());
    }
    return 0;
  }
  if (sub == "revoke") {
    const auto id = server::api::parse_positive_id(id_text);
    if (!id) throw UsageError("token ID must be a positive integer, got '" + id_text + "'");
    auto options = store_options(args);
    args.finish();
    const auto store_owner = server::store::open_store(options);
    server::store::Store& store = *store_owner;
    if (!store.revoke_token(*id)) {
      std::fprintf(stderr, "uwbfuse token: no active token %lld in %s (see `uwbfuse token list`)\n",
                   static_cast<long long>(*id), store.path().c_str());
      return 1;
    }
    std::printf("revoked token %lld\n", static_cast<long long>(*id));
    return 0;
  }
  throw UsageError("unknown subcommand '" + sub + "'\n" + kTokenUsage);
}

}  // namespace uwbfuse::cli
