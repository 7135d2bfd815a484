#include "server/store/zone_events_csv.h"

#include "server/store/fixes_csv.h"

namespace uwbfuse::server::store {

std::string zone_events_csv_header() { return "id,run,tag,zone,event,t,ts\r\n"; }

void append_zone_event_csv_row(std::string& out, const StoredZoneEvent& e) {
  append_csv_integer(out, e.id);
  out += ',';
  append_csv_integer(out, e.event.run);
  out += ',';
  append_csv_text(out, e.event.tag);
  out += ',';
  append_csv_text(out, e.event.zone);
  out += e.event.enter ? ",enter," : ",exit,";
  append_csv_number(out, e.event.t);
  out += ',';
  append_csv_integer(out, e.event.ts);
  out += "\r\n";
}

bool ZoneEventCsvStream::next(std::string& out) {
  if (done_) return false;
  const ZoneEventPage page = store_.zone_events_page(filter_, after_, kRowsPerChunk);
  for (const auto& e : page.events) append_zone_event_csv_row(out, e);
  after_ = page.next;
  done_ = !page.next;
  return !page.events.empty();
}

}  // namespace uwbfuse::server::store
