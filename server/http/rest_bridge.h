#pragma once
// Converts between Beast messages and the handler-facing HttpRequest / HttpResponse.
#include <boost/beast/http/fields.hpp>
#include <boost/beast/http/message.hpp>
#include <boost/beast/http/string_body.hpp>

#include "server/http/request_target.h"
#include "server/http/rest_types.h"

namespace uwbfuse::server::http {

// Moves the body out of `req` (a floor plan may be 20 MiB); the rest of `req` stays as it was.
HttpRequest to_rest_request(boost::beast::http::request<boost::beast::http::string_body>& req,
                            RequestTarget&& target);

// Status, Content-Type and the handler's extra headers, then the security headers (which a
// handler cannot weaken). API answers are not cached unless the handler says otherwise.
void apply_rest_head(boost::beast::http::fields& fields, const HttpResponse& res);

}  // namespace uwbfuse::server::http
