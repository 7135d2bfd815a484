#include "server/api/image_sniff.h"

#include <algorithm>
#include <cctype>
#include <cstdio>

namespace uwbfuse::server::api {
namespace {

bool starts_with(std::string_view s, std::string_view prefix) { return s.substr(0, prefix.size()) == prefix; }

bool starts_with_nocase(std::string_view s, std::string_view prefix) {
  if (s.size() < prefix.size()) return false;
  for (std::size_t i = 0; i < prefix.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(s[i])) != std::tolower(static_cast<unsigned char>(prefix[i]))) return false;
  return true;
}

void skip_space(std::string_view& s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
}

// Removes everything up to and including `end`; false when `end` never comes.
bool skip_past(std::string_view& s, std::string_view end) {
  const auto at = s.find(end);
  if (at == std::string_view::npos) return false;
  s.remove_prefix(at + end.size());
  return true;
}

// Whether the root element after the prolog (declaration, comments, processing instructions,
// DOCTYPE) is <svg>.
bool svg_root(std::string_view s) {
  if (starts_with(s, "\xEF\xBB\xBF")) s.remove_prefix(3);
  for (;;) {
    skip_space(s);
    if (starts_with(s, "<?")) {
      if (!skip_past(s, "?>")) return false;
    } else if (starts_with(s, "<!--")) {
      if (!skip_past(s, "-->")) return false;
    } else if (starts_with_nocase(s, "<!DOCTYPE")) {
      // An internal subset ([...]) may hold '>' characters of its own.
      const auto bracket = s.find('['), close = s.find('>');
      if (bracket != std::string_view::npos && bracket < close) {
        if (!skip_past(s, "]")) return false;
      }
      if (!skip_past(s, ">")) return false;
    } else {
      break;
    }
  }
  if (!starts_with(s, "<svg")) return false;
  if (s.size() == 4) return false;
  const char next = s[4];
  return next == '>' || next == '/' || std::isspace(static_cast<unsigned char>(next));
}

std::string first_bytes(std::string_view s) {
  std::string out;
  for (std::size_t i = 0; i < std::min<std::size_t>(s.size(), 8); ++i) {
    char buf[4];
    std::snprintf(buf, sizeof buf, "%02x", static_cast<unsigned char>(s[i]));
    out += (i ? " " : "") + std::string(buf);
  }
  return out;
}

}  // namespace

SniffedImage sniff_image(std::string_view b) {
  if (starts_with(b, std::string_view("\x89PNG\r\n\x1a\n", 8))) return {"image/png", "a PNG image"};
  if (starts_with(b, "\xFF\xD8\xFF")) return {"image/jpeg", "a JPEG image"};
  if (svg_root(b)) return {"image/svg+xml", "an SVG image"};
  if (b.empty()) return {"", "no bytes at all"};
  if (starts_with(b, "GIF87a") || starts_with(b, "GIF89a")) return {"", "a GIF image"};
  if (b.size() >= 12 && starts_with(b, "RIFF") && b.substr(8, 4) == "WEBP") return {"", "a WebP image"};
  if (starts_with(b, "%PDF-")) return {"", "a PDF document"};
  std::string_view t = b;
  if (starts_with(t, "\xEF\xBB\xBF")) t.remove_prefix(3);
  skip_space(t);
  if (starts_with_nocase(t, "<!DOCTYPE html") || starts_with_nocase(t, "<html")) return {"", "HTML"};
  if (starts_with(t, "<")) return {"", "XML or markup whose root element is not <svg>"};
  return {"", "unrecognised bytes (starting " + first_bytes(b) + ")"};
}

std::string media_type_of(std::string_view content_type) {
  std::string_view m = content_type.substr(0, content_type.find(';'));
  while (!m.empty() && std::isspace(static_cast<unsigned char>(m.front()))) m.remove_prefix(1);
  while (!m.empty() && std::isspace(static_cast<unsigned char>(m.back()))) m.remove_suffix(1);
  std::string out(m);
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

}  // namespace uwbfuse::server::api
