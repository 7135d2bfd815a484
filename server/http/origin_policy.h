#pragma once
// Which browser origins may open the WebSocket stream. Browsers send `Origin` on every WebSocket
// upgrade and let any page try one, so without this check a page on another site could read the
// live fixes of a server on the visitor's machine or network (cross-site WebSocket hijacking).
#include <string>
#include <string_view>
#include <vector>

namespace uwbfuse::server::http {

class OriginPolicy {
 public:
  // Allowed: origins whose host is `listen_host` or a loopback name (localhost, 127.0.0.1, ::1),
  // any scheme and port; plus every origin of `allowed` (exact, case-insensitive; "*" = any).
  OriginPolicy(std::string listen_host, std::vector<std::string> allowed);

  // `origin` is the header's value; absent (nullptr) means a non-browser client: allowed, since
  // only browsers are tricked into sending requests by other sites.
  bool allows(const std::string_view* origin) const;

 private:
  std::string listen_host_;  // lower case, without brackets
  std::vector<std::string> allowed_;  // lower case
  bool any_ = false;
};

}  // namespace uwbfuse::server::http
