#pragma once
// A writer's batch before it is committed, by either engine (sqlite_store_writer.cpp,
// postgres/pg_store_writer.cpp): its fixes into the statistics and its rows counted by kind, in
// one pass. Here rather than in StatsBook, which knows fixes, not the writers' row kinds.
#include <cstdint>
#include <variant>
#include <vector>

#include "server/store/queued_row.h"
#include "server/store/stats_book.h"

namespace uwbfuse::server::store {

// How many rows of each kind a writer's batch holds.
struct BatchKinds {
  std::uint64_t fixes = 0;
  std::uint64_t measurements = 0;
  std::uint64_t zone_events = 0;
};

// Every fix of the batch into `book` (StatsBook::add); the batch's rows counted by kind.
inline BatchKinds add_batch(StatsBook& book, const std::vector<QueuedRow>& batch) {
  BatchKinds n;
  for (const auto& item : batch) {
    if (const auto* f = std::get_if<FixRecord>(&item)) {
      book.add(*f);
      ++n.fixes;
    } else if (std::holds_alternative<MeasurementRow>(item)) {
      ++n.measurements;
    } else {
      ++n.zone_events;
    }
  }
  return n;
}

}  // namespace uwbfuse::server::store
