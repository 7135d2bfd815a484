// Store: the floor plan image and its placement (migration 007), one row each, written
// synchronously on the read connection under its mutex like the other administrative tables.
#include <cmath>
#include <stdexcept>

#include "server/store/sqlite_store.h"

namespace uwbfuse::server::store {

void SqliteStore::put_floorplan(const FloorplanImage& image) {
  if (image.bytes.empty()) throw std::invalid_argument("floor plan image must not be empty");
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare(
      "INSERT OR REPLACE INTO floorplan (id, media_type, image, sha256, updated_ts) VALUES (1, ?1, ?2, ?3, ?4)");
  s.bind(1, std::string_view(image.media_type)).bind_blob(2, image.bytes).bind(3, std::string_view(image.sha256))
      .bind(4, image.updated_ts).run();
}

void SqliteStore::put_floorplan_placement(const FloorplanPlacement& p) {
  if (!std::isfinite(p.origin_x) || !std::isfinite(p.origin_y) || !std::isfinite(p.rotation_deg) ||
      !std::isfinite(p.metres_per_pixel) || p.metres_per_pixel <= 0)
    throw std::invalid_argument("floor plan placement needs finite numbers and metres_per_pixel > 0");
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare(
      "INSERT OR REPLACE INTO floorplan_placement (id, origin_x, origin_y, metres_per_pixel, rotation_deg, updated_ts) "
      "VALUES (1, ?1, ?2, ?3, ?4, ?5)");
  s.bind(1, p.origin_x).bind(2, p.origin_y).bind(3, p.metres_per_pixel).bind(4, p.rotation_deg)
      .bind(5, p.updated_ts.value_or(0)).run();
}

std::optional<FloorplanImage> SqliteStore::floorplan() {
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare("SELECT media_type, image, sha256, updated_ts FROM floorplan WHERE id = 1");
  if (!s.step()) return std::nullopt;
  return FloorplanImage{s.text(0), s.blob(1), s.text(2), s.i64(3)};
}

std::optional<FloorplanInfo> SqliteStore::floorplan_info() {
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare("SELECT media_type, length(image), sha256, updated_ts FROM floorplan WHERE id = 1");
  if (!s.step()) return std::nullopt;
  return FloorplanInfo{s.text(0), s.i64(1), s.text(2), s.i64(3)};
}

FloorplanPlacement SqliteStore::floorplan_placement() {
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare(
      "SELECT origin_x, origin_y, metres_per_pixel, rotation_deg, updated_ts FROM floorplan_placement WHERE id = 1");
  if (!s.step()) return {};
  return FloorplanPlacement{s.f64(0), s.f64(1), s.f64(2), s.f64(3), s.i64(4)};
}

}  // namespace uwbfuse::server::store
