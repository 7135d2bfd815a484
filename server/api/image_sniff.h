#pragma once
// What an uploaded floor plan really is, judged by its bytes rather than by the Content-Type the
// client claims (a mislabelled upload would otherwise be served back under the wrong type).
#include <string>
#include <string_view>

namespace uwbfuse::server::api {

struct SniffedImage {
  // "image/png", "image/jpeg" or "image/svg+xml"; empty when the bytes are none of the three.
  std::string media_type;
  // In words, for an error message: "a PNG image", "a GIF image", "HTML",
  // "unrecognised bytes (starting 47 49 46 38)".
  std::string found;
};

// PNG: the 8-byte signature 89 50 4E 47 0D 0A 1A 0A. JPEG: FF D8 FF. SVG: after an optional
// UTF-8 BOM, whitespace, an XML declaration, comments and a DOCTYPE, the root element `<svg`.
SniffedImage sniff_image(std::string_view bytes);

// The media type of a Content-Type header value: before any ';', trimmed, lower case.
std::string media_type_of(std::string_view content_type);

}  // namespace uwbfuse::server::api
