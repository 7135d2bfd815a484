#include "server/pipeline/fix_fanout.h"

#include "server/os/wall_clock.h"

namespace uwbfuse::pipeline {

server::FixRecord make_fix_record(std::int64_t run_id, const std::string& tag, const fusion::Fix& fix,
                                  std::int64_t ts_ms) {
  server::FixRecord r;
  r.run_id = run_id;
  r.tag = tag;
  r.source = fix.source;
  r.t = fix.t;
  r.ts_ms = ts_ms;
  r.p = fix.p;
  r.sxx = fix.cov(0, 0);
  r.syy = fix.cov(1, 1);
  r.szz = fix.cov(2, 2);
  r.sxy = fix.cov(0, 1);
  r.v = fix.v;
  r.quality = fix.quality;
  return r;
}

server::FixRecord FixFanout::record_of(const std::string& tag, const fusion::Fix& fix) const {
  const std::int64_t run = run_.id();
  server::FixRecord r = make_fix_record(run, tag, fix, server::os::wall_clock_ms());
  const PointAssignment at = tracker_.assign(tag, fix.p, run);
  r.ref_point = at.ref_point;
  r.err = at.err;
  return r;
}

void FixFanout::operator()(const std::string& tag, const fusion::Fix& fix) {
  server::FixRecord r = record_of(tag, fix);
  if (sinks_.publish) sinks_.publish(r);
  if (sinks_.observe) sinks_.observe(r);
  if (sinks_.store) sinks_.store(std::move(r));
}

void FixFanout::preview(const std::string& tag, const fusion::Fix& fix) const {
  if (!sinks_.preview) return;
  server::FixRecord r = record_of(tag, fix);
  r.provisional = true;
  sinks_.preview(r);
}

}  // namespace uwbfuse::pipeline
