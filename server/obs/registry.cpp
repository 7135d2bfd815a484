#include "server/obs/registry.h"

#include <map>
#include <stdexcept>
#include <string>

namespace uwbfuse::obs {
namespace {

bool valid_name(std::string_view n, bool colon_ok) {
  if (n.empty()) return false;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const char c = n[i];
    const bool alpha = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_' || (colon_ok && c == ':');
    if (!alpha && !(i > 0 && c >= '0' && c <= '9')) return false;
  }
  return true;
}

void check_metric(const Metric& m) {
  const std::string name(m.name);
  if (!valid_name(m.name, true)) throw std::invalid_argument("invalid metric name '" + name + "'");
  if (m.kind == Kind::counter && !m.name.ends_with("_total"))
    throw std::invalid_argument("counter " + name + " does not end in _total");
  if (!m.unit.empty() && m.name.find("_" + std::string(m.unit)) == std::string_view::npos)
    throw std::invalid_argument("metric " + name + " does not carry its unit " + std::string(m.unit) + " in its name");
}

void check_labels(const Labels& labels) {
  for (const auto& [k, v] : labels)
    if (!valid_name(k, false) || k.rfind("__", 0) == 0 || k == "le")
      throw std::invalid_argument("invalid metric label name '" + k + "'");
}

}  // namespace

void Registry::add(Collector collector) {
  std::lock_guard lock(mu_);
  collectors_.push_back(std::move(collector));
}

void Registry::add(const Metric& m, const Counter& value, Labels labels) {
  add([&m, &value, labels = std::move(labels)](Samples& s) { s.add(m, static_cast<double>(value.value()), labels); });
}

void Registry::add(const Metric& m, const Gauge& value, Labels labels) {
  add([&m, &value, labels = std::move(labels)](Samples& s) { s.add(m, value.value(), labels); });
}

Samples Registry::snapshot() const {
  std::vector<Collector> collectors;
  {
    std::lock_guard lock(mu_);
    collectors = collectors_;
  }
  Samples s;
  for (const auto& c : collectors) c(s);
  check_samples(s);
  return s;
}

void check_samples(const Samples& s) {
  std::map<std::string_view, const Metric*> declared;
  for (const Sample& x : s.all()) {
    const auto [it, first] = declared.emplace(x.metric->name, x.metric);
    if (first) check_metric(*x.metric);
    else if (it->second != x.metric)
      throw std::invalid_argument("metric " + std::string(x.metric->name) + " is declared twice");
    check_labels(x.labels);
    if (x.metric->kind == Kind::histogram && x.histogram.cumulative.size() != x.histogram.upper_bounds.size())
      throw std::invalid_argument("histogram " + std::string(x.metric->name) + ": bounds and counts differ in number");
  }
}

}  // namespace uwbfuse::obs
