#include "server/cli/args.h"

#include <charconv>
#include <cmath>

namespace uwbfuse::cli {

Args::Args(std::vector<std::string> argv) {
  for (std::size_t i = 0; i < argv.size(); ++i) {
    const std::string& a = argv[i];
    if (a.rfind("--", 0) != 0 || a.size() == 2)
      throw UsageError("unexpected argument '" + a + "': options look like --name value");
    Item item;
    if (auto eq = a.find('='); eq != std::string::npos) {
      item.name = a.substr(2, eq - 2);
      item.value = a.substr(eq + 1);
    } else {
      item.name = a.substr(2);
      if (i + 1 < argv.size() && argv[i + 1].rfind("--", 0) != 0) item.value = argv[++i];
    }
    for (const Item& other : items_)
      if (other.name == item.name) throw UsageError("--" + item.name + " given twice");
    items_.push_back(std::move(item));
  }
}

std::optional<std::string> Args::take(std::string_view name) {
  for (Item& it : items_) {
    if (it.name != name) continue;
    it.used = true;
    if (!it.value) throw UsageError("--" + it.name + " needs a value");
    return it.value;
  }
  return std::nullopt;
}

std::string Args::take_or(std::string_view name, std::string fallback) {
  auto v = take(name);
  return v ? *v : std::move(fallback);
}

std::string Args::take_required(std::string_view name) {
  auto v = take(name);
  if (!v) throw UsageError("--" + std::string(name) + " is required");
  return *v;
}

bool Args::take_flag(std::string_view name) {
  for (Item& it : items_) {
    if (it.name != name) continue;
    if (it.value) throw UsageError("--" + it.name + " takes no value (got '" + *it.value + "')");
    it.used = true;
    return true;
  }
  return false;
}

double Args::take_double(std::string_view name, double fallback, double min, double max) {
  auto v = take(name);
  if (!v) return fallback;
  double d = 0;
  auto [end, ec] = std::from_chars(v->data(), v->data() + v->size(), d);
  if (ec != std::errc() || end != v->data() + v->size() || !(d >= min && d <= max))
    throw UsageError("--" + std::string(name) + ": expected a number from " + std::to_string(min) +
                     " to " + std::to_string(max) + ", got '" + *v + "'");
  return d;
}

std::optional<std::array<double, 3>> Args::take_triple(std::string_view name, double max_abs) {
  auto v = take(name);
  if (!v) return std::nullopt;
  std::array<double, 3> out{};
  const char* p = v->data();
  const char* const end = v->data() + v->size();
  for (int i = 0; i < 3; ++i) {
    auto [next, ec] = std::from_chars(p, end, out[i]);
    const bool last = i == 2;
    if (ec != std::errc() || !(std::abs(out[i]) <= max_abs) || (last ? next != end : next == end || *next != ','))
      throw UsageError("--" + std::string(name) + ": expected three numbers X,Y,Z (each from " + std::to_string(-max_abs) +
                       " to " + std::to_string(max_abs) + "), got '" + *v + "'");
    p = next + 1;
  }
  return out;
}

std::uint64_t Args::take_uint(std::string_view name, std::uint64_t fallback) {
  auto v = take(name);
  if (!v) return fallback;
  std::uint64_t n = 0;
  auto [end, ec] = std::from_chars(v->data(), v->data() + v->size(), n);
  if (ec != std::errc() || end != v->data() + v->size())
    throw UsageError("--" + std::string(name) + ": expected a whole number, got '" + *v + "'");
  return n;
}

void Args::finish() const {
  for (const Item& it : items_)
    if (!it.used) throw UsageError("unknown option --" + it.name);
}

ListenAddress parse_listen(const std::string& text) {
  auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0)
    throw UsageError("--listen: expected HOST:PORT such as 127.0.0.1:8080, got '" + text + "'");
  ListenAddress a;
  a.host = text.substr(0, colon);
  if (a.host.size() > 2 && a.host.front() == '[' && a.host.back() == ']') a.host = a.host.substr(1, a.host.size() - 2);
  unsigned port = 0;
  auto [end, ec] = std::from_chars(text.data() + colon + 1, text.data() + text.size(), port);
  if (ec != std::errc() || end != text.data() + text.size() || port > 65535)
    throw UsageError("--listen: port must be 0..65535, got '" + text.substr(colon + 1) + "'");
  a.port = static_cast<std::uint16_t>(port);
  return a;
}

}  // namespace uwbfuse::cli
