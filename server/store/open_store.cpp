#include "server/store/postgres/pg_store.h"
#include "server/store/sqlite_store.h"

namespace uwbfuse::server::store {

std::unique_ptr<Store> open_store(StoreOptions options) {
  if (pg::is_postgres_uri(options.path)) return std::make_unique<PgStore>(std::move(options));
  return std::make_unique<SqliteStore>(std::move(options));
}

}  // namespace uwbfuse::server::store
