#pragma once
// `serve` options for storage (docs/storage.md, "Retention" and "A full disk"): each one wins over
// the same setting in the configuration file's "storage" object.
#include "server/cli/args.h"
#include "server/pipeline/storage_config.h"

namespace uwbfuse::cli {

// Takes --retain-fixes-days, --retain-fixes-rows, --retain-measurements-days,
// --retain-measurements-rows and --db-max-mb from `args`, over `from_file`.
pipeline::StorageConfig take_storage_options(Args& args, pipeline::StorageConfig from_file);

}  // namespace uwbfuse::cli
