#pragma once
// fusion::FixQuality as the server stores and reads it: the text of the `quality` column
// (migrations/004_fix_quality.sql), the REST and WebSocket field and the CSV cell are all
// fusion::to_string(q): "ok", "degraded" or "reinit".
#include <cstddef>
#include <cstring>
#include <iterator>
#include <optional>
#include <string_view>

#include "fusion/types/measurements.h"

namespace uwbfuse::server::store {

// Every quality in enum order, for code that counts or lists them (the /metrics counter).
inline constexpr fusion::FixQuality kFixQualities[] = {fusion::FixQuality::Ok, fusion::FixQuality::Degraded,
                                                       fusion::FixQuality::Reinit};
inline constexpr std::size_t kFixQualityCount = std::size(kFixQualities);
static_assert(static_cast<std::size_t>(fusion::FixQuality::Reinit) + 1 == kFixQualityCount,
              "a FixQuality was added: list it here, in migrations (a new CHECK), openapi.json and web/");

// The index of q in kFixQualities, for arrays of counts. A value outside the enum (never made by
// the engine) counts as Ok, as fusion::to_string writes it.
constexpr std::size_t fix_quality_index(fusion::FixQuality q) {
  const auto i = static_cast<std::size_t>(q);
  return i < kFixQualityCount ? i : 0;
}

// Parses "ok" / "degraded" / "reinit"; anything else is nullopt.
constexpr std::optional<fusion::FixQuality> parse_fix_quality(std::string_view s) {
  for (const auto q : kFixQualities)
    if (s == fusion::to_string(q)) return q;
  return std::nullopt;
}

// The quality of a stored row from its column text. The column's CHECK admits only the three
// names, so anything else (NULL included) cannot come from the database; it reads as Ok, the
// column's default. Called once per CSV export row: no allocation, one short comparison.
inline fusion::FixQuality stored_fix_quality(const char* text) {
  if (!text) return fusion::FixQuality::Ok;
  if (std::strcmp(text, "degraded") == 0) return fusion::FixQuality::Degraded;
  if (std::strcmp(text, "reinit") == 0) return fusion::FixQuality::Reinit;
  return fusion::FixQuality::Ok;
}

}  // namespace uwbfuse::server::store
