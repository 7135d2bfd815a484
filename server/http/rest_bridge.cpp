#include "server/http/rest_bridge.h"

#include <boost/beast/core/string.hpp>

#include "server/http/response_headers.h"

namespace uwbfuse::server::http {
namespace beast = boost::beast;
namespace bh = boost::beast::http;

HttpRequest to_rest_request(bh::request<bh::string_body>& req, RequestTarget&& target) {
  HttpRequest out;
  out.method = std::string(req.method_string());
  out.path = std::move(target.path);
  out.query = std::move(target.query);
  if (const auto it = req.find(bh::field::authorization); it != req.end()) out.authorization = std::string(it->value());
  if (const auto it = req.find(bh::field::content_type); it != req.end()) out.content_type = std::string(it->value());
  if (const auto it = req.find(bh::field::if_none_match); it != req.end()) out.if_none_match = std::string(it->value());
  out.body = std::move(req.body());  // up to 20 MiB for a floor plan: moved, not copied
  return out;
}

void apply_rest_head(bh::fields& fields, const HttpResponse& res) {
  if (!res.content_type.empty()) fields.set(bh::field::content_type, res.content_type);  // empty: a 304
  fields.set(bh::field::cache_control, "no-store");
  for (const auto& [name, value] : res.headers) {
    // Framing is the network layer's business; a handler's value would corrupt the stream.
    const auto f = bh::string_to_field(name);
    if (f == bh::field::content_length || f == bh::field::transfer_encoding || f == bh::field::connection) continue;
    if (beast::iequals(name, "Content-Security-Policy")) continue;  // added below, beside ours
    fields.set(name, value);
  }
  add_security_headers(fields);
  // A handler's policy is sent as a second header: a browser enforces every policy it gets, so
  // a handler can tighten the server's policy (an SVG's sandbox) but never loosen it.
  for (const auto& [name, value] : res.headers)
    if (beast::iequals(name, "Content-Security-Policy")) fields.insert(name, value);
}

}  // namespace uwbfuse::server::http
