#pragma once
// The zone events as RFC 4180 CSV (GET /api/v1/zone-events.csv): the header
// id,run,tag,zone,event,t,ts (the fields of the JSON event, in its order), rows written with the
// fixes' cell encoders (fixes_csv.h: shortest round-trip numbers, text quoted and defused against
// formula injection), CRLF-terminated.
//
// ZoneEventCsvStream reads the selection in keyset pages of the store's own query
// (zone_events_page), one page per chunk: bounded memory whatever the selection's size, usable
// directly as HttpResponse::next_chunk. Zone events are few (two per visit of a tag to a zone), so
// no read-ahead thread as for fixes.
#include <cstdint>
#include <optional>
#include <string>

#include "server/store/store.h"

namespace uwbfuse::server::store {

std::string zone_events_csv_header();
void append_zone_event_csv_row(std::string& out, const StoredZoneEvent& e);

class ZoneEventCsvStream {
 public:
  static constexpr int kRowsPerChunk = 1000;

  // `after`: start strictly after this (ts, id), as a page cursor does. `store` must outlive it.
  ZoneEventCsvStream(Store& store, ZoneEventFilter filter, std::optional<FixKey> after)
      : store_(store), filter_(std::move(filter)), after_(after) {}

  // Appends the next page's rows; false (appending nothing) once the selection is exhausted.
  bool next(std::string& out);

 private:
  Store& store_;
  ZoneEventFilter filter_;
  std::optional<FixKey> after_;
  bool done_ = false;
};

}  // namespace uwbfuse::server::store
