#pragma once
// Command-line options of one subcommand: `--name value` or `--name=value`, each taken once,
// anything left over is an error that names it. Errors say what was expected.
#include <array>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace uwbfuse::cli {

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class Args {
 public:
  Args(std::vector<std::string> argv);

  std::optional<std::string> take(std::string_view name);
  std::string take_or(std::string_view name, std::string fallback);
  std::string take_required(std::string_view name);
  bool take_flag(std::string_view name);
  double take_double(std::string_view name, double fallback, double min, double max);
  std::uint64_t take_uint(std::string_view name, std::uint64_t fallback);
  // `--name X,Y,Z`: three numbers, each within [-max_abs, max_abs]; nullopt when not given.
  std::optional<std::array<double, 3>> take_triple(std::string_view name, double max_abs);

  // Throws UsageError naming the first option nobody took.
  void finish() const;

 private:
  struct Item {
    std::string name;
    std::optional<std::string> value;
    bool used = false;
  };
  std::vector<Item> items_;
};

// "127.0.0.1:8080" -> host, port. Port 0 means "any free port".
struct ListenAddress {
  std::string host;
  std::uint16_t port = 0;
};
ListenAddress parse_listen(const std::string& text);

}  // namespace uwbfuse::cli
