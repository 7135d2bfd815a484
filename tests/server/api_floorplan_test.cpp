// The floor plan's byte checks (server/api/image_sniff.h) on the signatures and prologues real
// files start with, and the store's floor plan rows: bytes with NULs kept exactly, one row only,
// the placement apart from the image.
#include <catch2/catch.hpp>

#include "server/api/image_sniff.h"
#include "store_test_util.h"

using uwbfuse::server::api::media_type_of;
using uwbfuse::server::api::sniff_image;

TEST_CASE("floor plan bytes: PNG, JPEG and SVG recognised, anything else named", "[api.floorplan]") {
  CHECK(sniff_image(std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16)).media_type == "image/png");
  CHECK(sniff_image(std::string("\x89PNG\r\n", 6)).media_type.empty());  // cut short
  CHECK(sniff_image("\xFF\xD8\xFF\xE0\x00\x10JFIF").media_type == "image/jpeg");
  CHECK(sniff_image("\xFF\xD8\xFF\xE1....Exif").media_type == "image/jpeg");
  CHECK(sniff_image("<svg xmlns=\"http://www.w3.org/2000/svg\"/>").media_type == "image/svg+xml");
  CHECK(sniff_image("\xEF\xBB\xBF  \n<?xml version=\"1.0\"?><!-- a > b --><!DOCTYPE svg [ <!ENTITY x \"<>\"> ]>\n<svg>")
            .media_type == "image/svg+xml");
  CHECK(sniff_image("<svg>").media_type == "image/svg+xml");
  CHECK(sniff_image("<svgx>").media_type.empty());
  CHECK(sniff_image("<?xml version=\"1.0\"?><html>").found == "XML or markup whose root element is not <svg>");
  CHECK(sniff_image("<!-- never closed <svg>").media_type.empty());
  CHECK(sniff_image("GIF89a....").found == "a GIF image");
  CHECK(sniff_image(std::string("RIFF\x10\0\0\0WEBPVP8 ", 16)).found == "a WebP image");
  CHECK(sniff_image("RIFF").found == "unrecognised bytes (starting 52 49 46 46)");  // too short to say more
  CHECK(sniff_image("%PDF-1.7").found == "a PDF document");
  CHECK(sniff_image("<!doctype html><html>").found == "HTML");
  CHECK(sniff_image("").found == "no bytes at all");
  CHECK(sniff_image("GIF8").found == "unrecognised bytes (starting 47 49 46 38)");
  CHECK(media_type_of(" Image/SVG+XML ; charset=utf-8") == "image/svg+xml");
  CHECK(media_type_of("") == "");
}

TEST_CASE("floor plan rows: the image as sent, replaced whole; the placement apart", "[api.floorplan]") {
  uwbfuse::test::TempDir dir;
  uwbfuse::server::store::SqliteStore store(uwbfuse::test::options_for(dir));
  CHECK_FALSE(store.floorplan());
  CHECK_FALSE(store.floorplan_info());
  CHECK_FALSE(store.floorplan_placement().updated_ts);
  const std::string bytes("\x89PNG\r\n\x1a\n\0\0\0\0\xff", 13);
  store.put_floorplan({"image/png", bytes, "abc", 1000});
  auto got = store.floorplan();
  REQUIRE(got);
  CHECK(got->bytes == bytes);
  CHECK(got->media_type == "image/png");
  CHECK(store.floorplan_info()->sha256 == "abc");
  CHECK(store.floorplan_info()->bytes == 13);
  store.put_floorplan({"image/svg+xml", "<svg/>", "def", 2000});
  CHECK(store.floorplan()->bytes == "<svg/>");
  CHECK(store.floorplan()->updated_ts == 2000);
  uwbfuse::test::RawDb raw(dir.file("test.db"));
  CHECK(raw.scalar("SELECT COUNT(*) FROM floorplan") == 1);
  CHECK_THROWS(store.put_floorplan({"image/png", "", "x", 1}));

  store.put_floorplan_placement({1.5, -2.0, 0.02, 30.0, 3000});
  const auto p = store.floorplan_placement();
  CHECK(p.origin_x == 1.5);
  CHECK(p.origin_y == -2.0);
  CHECK(p.metres_per_pixel == 0.02);
  CHECK(p.rotation_deg == 30.0);
  CHECK(p.updated_ts == 3000);
  CHECK_THROWS(store.put_floorplan_placement({0, 0, 0.0, 0, 1}));
  store.put_floorplan({"image/jpeg", "\xFF\xD8\xFF", "ghi", 4000});
  CHECK(store.floorplan_placement().metres_per_pixel == 0.02);  // a new image keeps its placement
}
