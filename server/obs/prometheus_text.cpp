#include "server/obs/prometheus_text.h"

#include <charconv>
#include <cmath>
#include <map>
#include <vector>

namespace uwbfuse::obs {
namespace {

const char* type_name(Kind k) {
  switch (k) {
    case Kind::counter: return "counter";
    case Kind::gauge: return "gauge";
    case Kind::histogram: return "histogram";
  }
  return "untyped";
}

void append_sample(std::string& out, std::string_view name, std::string_view suffix, const Labels& labels,
                   const std::pair<std::string, std::string>* extra, double value) {
  out += name;
  out += suffix;
  if (!labels.empty() || extra) {
    out += '{';
    bool first = true;
    auto put = [&](const std::pair<std::string, std::string>& l) {
      if (!first) out += ',';
      first = false;
      out += l.first + "=\"" + escape_label_value(l.second) + "\"";
    };
    for (const auto& l : labels) put(l);
    if (extra) put(*extra);
    out += '}';
  }
  out += ' ' + format_value(value) + '\n';
}

}  // namespace

std::string format_value(double v) {
  if (std::isnan(v)) return "NaN";
  if (std::isinf(v)) return v > 0 ? "+Inf" : "-Inf";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string escape_label_value(std::string_view v) {
  std::string out;
  for (char c : v) {
    if (c == '\\') out += "\\\\";
    else if (c == '"') out += "\\\"";
    else if (c == '\n') out += "\\n";
    else out += c;
  }
  return out;
}

std::string escape_help(std::string_view v) {
  std::string out;
  for (char c : v) {
    if (c == '\\') out += "\\\\";
    else if (c == '\n') out += "\\n";
    else out += c;
  }
  return out;
}

std::string prometheus_text(const Samples& s) {
  // Families in the order of their first sample; samples in the order they were added.
  std::vector<const Metric*> order;
  std::map<std::string_view, std::vector<const Sample*>> by_family;
  for (const Sample& x : s.all()) {
    auto& list = by_family[x.metric->name];
    if (list.empty()) order.push_back(x.metric);
    list.push_back(&x);
  }
  std::string out;
  for (const Metric* m : order) {
    const auto& list = by_family[m->name];
    std::string body;
    for (const Sample* x : list) {
      if (m->kind != Kind::histogram) {
        if (!std::isnan(x->value)) append_sample(body, m->name, "", x->labels, nullptr, x->value);
        continue;
      }
      const Histogram& h = x->histogram;
      for (std::size_t i = 0; i < h.upper_bounds.size(); ++i) {
        const std::pair<std::string, std::string> le{"le", format_value(h.upper_bounds[i])};
        append_sample(body, m->name, "_bucket", x->labels, &le, static_cast<double>(h.cumulative[i]));
      }
      const std::pair<std::string, std::string> inf{"le", "+Inf"};
      append_sample(body, m->name, "_bucket", x->labels, &inf, static_cast<double>(h.count));
      append_sample(body, m->name, "_sum", x->labels, nullptr, h.sum);
      append_sample(body, m->name, "_count", x->labels, nullptr, static_cast<double>(h.count));
    }
    if (body.empty()) continue;  // every sample unknown yet: no family without samples
    // The health field beside the help, so a reader of either finds the other (and a test can
    // check that both say the same).
    std::string help(m->help);
    if (!m->health.empty()) help += (help.empty() ? "" : " ") + std::string("(/api/v1/health: ") + std::string(m->health) + ")";
    out += "# HELP " + std::string(m->name) + " " + escape_help(help) + "\n";
    out += "# TYPE " + std::string(m->name) + " " + type_name(m->kind) + "\n";
    out += body;
  }
  return out;
}

}  // namespace uwbfuse::obs
