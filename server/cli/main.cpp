// uwbfuse: UWB/IMU indoor positioning server and tools.
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "server/cli/args.h"
#include "server/cli/commands.h"
#include "server/cli/version.h"

namespace {

constexpr const char* kUsage = R"(usage: uwbfuse COMMAND [OPTIONS]

commands:
  serve      run the positioning server (default: the simulator of the reference experiment)
               [--config FILE] [--uwb PARSER@TRANSPORT]... [--imu PARSER@TRANSPORT]...
               [--listen 127.0.0.1:8080] [--db data/uwbfuse.db] [--sim paper] [--speed N]
               [--seed N] [--web DIR] [--migrations DIR]
               mirror policy (docs/configuration.md): [--anchor-plane-side floor|below|above] [--floor-z M]
               storage (docs/storage.md): [--retain-fixes-days D] [--retain-fixes-rows N]
               [--retain-measurements-days D] [--retain-measurements-rows N] [--db-max-mb MB]
               network limits, access and logs (docs/http.md): [--max-header-bytes N]
               [--max-body-bytes N] [--max-upload-bytes N] [--ws-max-message-bytes N] [--read-timeout S]
               [--ws-idle-timeout S] [--max-connections N] [--max-connections-per-address N] [--rate-limit N] [--rate-burst N]
               [--io-threads N] [--rest-workers N] [--rest-queue N] [--allow-origin ORIGIN,...]
               [--require-read-token] [--log-level info] [--log-format text|json]
               MQTT out (docs/mqtt.md): [--mqtt mqtt://HOST:PORT] [--site NAME] [--provisional-fixes]
               shards (docs/scale-out.md): [--shard K/N]
               e.g. --uwb trek1000@serial:/dev/ttyACM0 --imu sc-ahrs-100d2@tcp://127.0.0.1:9001
                    --uwb jsonl@mqtt://127.0.0.1:1883/site/+/lines
  simulate   write a recording of a simulated run (docs/simulator.md)
               --scenario paper --seed N --out RECORDING.jsonl [--lever-arm X,Y,Z]
               --scenario ceiling-cart|drone|hall|corridor|handheld [--seed N] --out RECORDING.jsonl
               [--duration S] [--imu on|off] [--imu-time-offset S] [--vibration M/S2]
               [--lever-arm X,Y,Z] [--nlos on|off] [--anchor-ranges on|off] [--noise on|off]
  replay     run the engine offline on a recording, as fast as possible
               --in RECORDING.jsonl --out FIXES.csv [--zupt on|off] [--imu-time-offset on|off]
               [--robust on|off] [--first-path on|off]
               [--range-offset on|off] [--anchor-bias on|off [--anchor-bias-sigma 0.01]] [--imu on|off]
               [--tag-height M] [--anchor-plane-side floor|below|above] [--floor-z M]
               [--smooth [--smooth-window-mb 256]]
               [--calib-dir DIR] [--noise FILE[,FILE]] [--lever-arm X,Y,Z (m, antenna in IMU frame)]
               [--delays SITE.json (its antenna_delays subtracted from the ranges)]
  calibrate-imu  multi-position IMU calibration (Tedaldi et al.): misalignment, scale, bias
               --acc FILE --gyro FILE --out-dir DIR [--g 9.81] [--init-static SECONDS]
  allan      Allan deviation of rate data and the IEEE 952 noise terms
               --in FILE [--rate HZ] [--taus octave|decade|all] --out-csv C --out-json J
               [--units rad|deg] [--sensor gyro|accel]
  token      API tokens (docs/security.md): create --role read|admin [--name TEXT] [--db PATH],
               list [--db PATH], revoke ID [--db PATH]
  export-recording  a stored run's raw measurements as a JSONL recording
               [--run ID (default: the latest)] [--db data/uwbfuse.db] --out RECORDING.jsonl
  survey     the anchors' layout from their anchor-to-anchor ranges, as a serve --config file
               (docs/commissioning.md): --in RECORDING.jsonl|trek1000@file:CAPTURE --out SITE.json
               [--height ID=Z]... (m, repeat per anchor) [--no-bias]
               exit 3: the ranges do not determine the layout (verdict printed, nothing written)
  calibrate-delays  antenna delays (APS014) from a recording over a known layout (docs/commissioning.md)
               --in RECORDING.jsonl --config SITE.json --out SITE.json
               [--tag T0 --at X,Y,Z (m) [--from S] [--to S]]: the tag on a known point
               [--tag T0 --stops [--from S] [--to S]]: on every reference stop of its truth lines
               exit 3: nothing determined (verdict printed, nothing written)
  ports      list serial ports with USB VID/PID, manufacturer, product and serial number
  version    print the version

Run `uwbfuse COMMAND --help` for a command's options. Documentation: docs/ in the source tree.
)";

// `uwbfuse COMMAND --help`: that command's part of kUsage (its line and the deeper-indented ones
// under it), so each command's options are in one place; the whole text for an unknown command.
std::string command_usage(const std::string& command) {
  const std::string text = kUsage;
  const std::string head = "\n  " + command + " ";
  const auto at = text.find(head);
  if (at == std::string::npos) return text;
  std::string part = "usage: uwbfuse " + command + " [OPTIONS]\n\n";
  std::size_t line = at + 1;
  for (bool first = true; line < text.size(); first = false) {
    const std::size_t end = text.find('\n', line);
    const std::string l = text.substr(line, end == std::string::npos ? std::string::npos : end - line);
    if (!first && l.rfind("     ", 0) != 0) break;  // the next command, or the footer
    part += l + "\n";
    if (end == std::string::npos) break;
    line = end + 1;
  }
  return part + "\nRun `uwbfuse --help` for every command. Documentation: docs/ in the source tree.\n";
}

}  // namespace

int main(int argc, char** argv) {
  using namespace uwbfuse::cli;
  if (argc < 2) {
    std::fputs(kUsage, stderr);
    return 2;
  }
  const std::string command = argv[1];
  std::vector<std::string> args(argv + 2, argv + argc);
  for (const auto& a : args)
    if (a == "--help" || a == "-h") {
      std::fputs(command_usage(command).c_str(), stdout);
      return 0;
    }
  try {
    if (command == "serve") return run_serve(std::move(args));
    if (command == "simulate") return run_simulate(std::move(args));
    if (command == "replay") return run_replay(std::move(args));
#ifdef UWBFUSE_HAVE_CALIBRATE_IMU
    if (command == "calibrate-imu") return run_calibrate_imu(std::move(args));
#endif
#ifdef UWBFUSE_HAVE_ALLAN
    if (command == "allan") return run_allan(std::move(args));
#endif
#ifdef UWBFUSE_HAVE_EXPORT_RECORDING
    if (command == "export-recording") return run_export_recording(std::move(args));
#endif
#ifdef UWBFUSE_HAVE_SURVEY
    if (command == "survey") return run_survey(std::move(args));
#endif
#ifdef UWBFUSE_HAVE_CALIBRATE_DELAYS
    if (command == "calibrate-delays") return run_calibrate_delays(std::move(args));
#endif
#ifdef UWBFUSE_HAVE_PORTS
    if (command == "ports") return run_ports(std::move(args));
#endif
#ifdef UWBFUSE_HAVE_TOKEN
    if (command == "token") return run_token(std::move(args));
#endif
    if (command == "version" || command == "--version") {
      std::printf("uwbfuse %s\n", kVersion);
      return 0;
    }
    if (command == "help" || command == "--help" || command == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    std::fprintf(stderr, "uwbfuse: unknown command '%s'\n\n%s", command.c_str(), kUsage);
    return 2;
  } catch (const UsageError& e) {
    std::fprintf(stderr, "uwbfuse %s: %s (see `uwbfuse %s --help`)\n", command.c_str(), e.what(),
                 command.c_str());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "uwbfuse %s: %s\n", command.c_str(), e.what());
    return 1;
  }
}
