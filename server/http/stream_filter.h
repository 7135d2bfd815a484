#pragma once
// A WebSocket client's subscription: which tags and sources it wants. Given in the upgrade's
// query (`/api/v1/stream?tags=T0,T1&sources=fused`) or later in a subscribe message
// (`{"type":"subscribe","tags":["T0"],"sources":["fused","uwb"]}`); docs/api.md has the rules.
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace uwbfuse::server::http {

struct StreamFilter {
  std::vector<std::string> tags;     // empty = every tag
  std::vector<std::string> sources;  // empty = every source ("uwb", "fused", "zone")
  // `?batch=1` (query only, fixed for the connection): a WebSocket message may carry several fix
  // messages as one JSON array, so a client that fell behind catches up in one frame.
  bool batch = false;

  bool matches(std::string_view tag, std::string_view source) const;
  std::string to_json() const;  // {"type":"subscribed","tags":[...],"sources":[...]}
};

inline constexpr std::size_t kMaxFilterTags = 256;
// The `sources` value of zone events: a subscription without a sources list gets them, one with
// a list gets them only when it names "zone" (so clients that asked for uwb/fused get what they did).
inline constexpr std::string_view kZoneEventSource = "zone";
inline constexpr std::size_t kMaxTagLength = 64;

struct FilterError {
  std::string parameter;  // "tags" | "sources" | the unknown parameter | "message"
  std::string message;
};

// From the upgrade's decoded query; `token` is authentication and ignored here. Any parameter but
// tags, sources, batch and token is an error (a typo should not silently subscribe to everything).
std::optional<StreamFilter> filter_from_query(const std::vector<std::pair<std::string, std::string>>& query,
                                              FilterError& error);
// From a client message; see docs/api.md for the shape.
std::optional<StreamFilter> filter_from_message(std::string_view text, FilterError& error);

}  // namespace uwbfuse::server::http
