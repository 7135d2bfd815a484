#pragma once
// `serve`'s antenna delays (docs/commissioning.md, "Antenna-delay calibration"): the
// configuration file's "antenna_delays" are the base, the rows stored in the database (written by
// PUT /api/v1/antenna-delays or an applied calibration while serving) win for their devices.
// Implements the REST API's AntennaDelayControl over the store and the running pipeline.
#include <functional>
#include <mutex>

#include "server/api/antenna_delay_control.h"
#include "server/api/rest_api.h"
#include "server/pipeline/antenna_delays.h"
#include "server/pipeline/tag_delay_job.h"
#include "server/store/store.h"

namespace uwbfuse::cli {

class ServeDelays : public server::api::AntennaDelayControl {
 public:
  struct Pipeline {
    std::function<void(pipeline::AntennaDelays)> post;     // to the fusion thread's mailbox
    pipeline::TagDelayJob* job = nullptr;
  };
  // `from_config`: the file's section (empty without one). Reads the stored rows.
  ServeDelays(server::store::Store& store, pipeline::AntennaDelays from_config);
  // The set to start the pipeline with: from_config overlaid by the stored rows.
  const pipeline::AntennaDelays& initial() const { return current_; }
  void attach(Pipeline p) { pipeline_ = std::move(p); }

  nlohmann::json delays() override;
  server::api::ControlAnswer put_delays(const nlohmann::json& body) override;
  std::optional<server::api::ControlError> start_tag_delay(const std::string& tag, const fusion::Vec3& point,
                                                           const std::string& point_name, double duration_s) override;
  nlohmann::json tag_delay() override;
  server::api::ControlAnswer apply_tag_delay() override;

  // uwbfuse_antenna_delay_meters{kind, id}: the delays in force.
  void add_metrics(server::api::RestApi& api);

 private:
  // Stores `changes` (each device replacing its row) and posts the merged set. Under mu_.
  void store_and_apply(const pipeline::AntennaDelays& changes);

  server::store::Store& store_;
  std::mutex mu_;
  pipeline::AntennaDelays current_;  // what was last posted (or the initial set)
  Pipeline pipeline_;
};

}  // namespace uwbfuse::cli
