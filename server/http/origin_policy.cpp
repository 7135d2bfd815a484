#include "server/http/origin_policy.h"

#include <algorithm>
#include <cctype>

namespace uwbfuse::server::http {
namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

std::string strip_brackets(std::string s) {
  if (s.size() >= 2 && s.front() == '[' && s.back() == ']') return s.substr(1, s.size() - 2);
  return s;
}

// "http://Host:8080" -> "host"; "" if it is not scheme://host[:port] (RFC 6454 serialization).
std::string origin_host(std::string_view origin) {
  const auto sep = origin.find("://");
  if (sep == std::string_view::npos || sep == 0) return {};
  std::string_view rest = origin.substr(sep + 3);
  if (rest.empty() || rest.find_first_of("/?#@") != std::string_view::npos) return {};
  std::string_view host = rest;
  if (rest.front() == '[') {
    const auto close = rest.find(']');
    if (close == std::string_view::npos) return {};
    host = rest.substr(1, close - 1);
  } else if (const auto colon = rest.rfind(':'); colon != std::string_view::npos) {
    host = rest.substr(0, colon);
  }
  return lower(host);
}

// 127.0.0.0/8 written as a dotted quad; "127.0.0.1.evil.example" is a name anyone can register.
bool is_loopback_ipv4(const std::string& host) {
  if (host.rfind("127.", 0) != 0) return false;
  int dots = 0, digits = 0;
  for (const char c : host) {
    if (c == '.') {
      if (digits == 0) return false;
      ++dots;
      digits = 0;
    } else if (c >= '0' && c <= '9') {
      if (++digits > 3) return false;
    } else {
      return false;
    }
  }
  return dots == 3 && digits > 0;
}

bool is_loopback_name(const std::string& host) {
  return host == "localhost" || host == "::1" || is_loopback_ipv4(host) ||
         (host.size() > 10 && host.compare(host.size() - 10, 10, ".localhost") == 0);
}

}  // namespace

OriginPolicy::OriginPolicy(std::string listen_host, std::vector<std::string> allowed)
    : listen_host_(strip_brackets(lower(listen_host))) {
  for (auto& a : allowed) {
    if (a == "*") any_ = true;
    std::string l = lower(a);
    while (!l.empty() && l.back() == '/') l.pop_back();  // "https://x/" is how people type it
    allowed_.push_back(std::move(l));
  }
}

bool OriginPolicy::allows(const std::string_view* origin) const {
  if (!origin || any_) return true;
  const std::string o = lower(*origin);
  if (std::find(allowed_.begin(), allowed_.end(), o) != allowed_.end()) return true;
  const std::string host = origin_host(o);
  if (host.empty()) return false;  // "null" (sandboxed pages, files) and garbage
  // 0.0.0.0 / :: mean "every interface", not a host a page can be served from.
  const bool wildcard_listen = listen_host_ == "0.0.0.0" || listen_host_ == "::";
  return is_loopback_name(host) || (!wildcard_listen && host == listen_host_);
}

}  // namespace uwbfuse::server::http
