#pragma once
// The subcommands of `uwbfuse`. Each takes its own options and returns the process exit code.
#include <string>
#include <vector>

namespace uwbfuse::cli {

int run_serve(std::vector<std::string> args);
int run_simulate(std::vector<std::string> args);
int run_replay(std::vector<std::string> args);
int run_calibrate_imu(std::vector<std::string> args);  // server/cli/calibrate_imu.cpp
int run_allan(std::vector<std::string> args);          // server/cli/allan.cpp
int run_token(std::vector<std::string> args);          // server/cli/token.cpp
int run_ports(std::vector<std::string> args);          // server/cli/ports.cpp
int run_export_recording(std::vector<std::string> args);  // server/cli/export_recording.cpp
int run_survey(std::vector<std::string> args);          // server/cli/survey.cpp
int run_calibrate_delays(std::vector<std::string> args);  // server/cli/calibrate_delays.cpp

}  // namespace uwbfuse::cli
