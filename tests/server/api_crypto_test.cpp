// SHA-256 against the FIPS 180-4 / NIST example vectors, and against the system's sha256sum
// (an independent implementation) at the padding boundaries.
#include <catch2/catch.hpp>

#include <cstdio>
#include <fstream>
#include <random>

#include "server/api/sha256.h"
#include "store_test_util.h"

using uwbfuse::server::api::Sha256;
using uwbfuse::server::api::sha256;
using uwbfuse::server::api::to_hex;

TEST_CASE("FIPS 180-4 example vectors", "[api.sha256]") {
  CHECK(to_hex(sha256("abc")) == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  CHECK(to_hex(sha256("")) == "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  // The 448-bit (two-block after padding) message.
  CHECK(to_hex(sha256("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq")) ==
        "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  // The 896-bit message and one million 'a' (NIST CSRC additional examples).
  CHECK(to_hex(sha256("abcdefghbcdefghicdefghijdefghijkefghijklfghijklmghijklmnhijklmnoijklmnopjklmnopqklmnopqr"
                      "lmnopqrsmnopqrstnopqrstu")) ==
        "cf5b16a778af8380036ce59e7b0492370b249b11e8f07a51afac45037afee9d1");
  CHECK(to_hex(sha256(std::string(1'000'000, 'a'))) ==
        "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST_CASE("incremental updates in any split equal the one-shot digest", "[api.sha256]") {
  std::mt19937 rng(7);
  std::string msg(1000, '\0');
  for (auto& c : msg) c = static_cast<char>(rng());
  const auto whole = sha256(msg);
  for (int trial = 0; trial < 50; ++trial) {
    Sha256 h;
    std::size_t at = 0;
    while (at < msg.size()) {
      const std::size_t n = std::min<std::size_t>(rng() % 130, msg.size() - at);
      h.update(std::string_view(msg).substr(at, n));
      at += n;
    }
    CHECK(h.finish() == whole);
  }
}

TEST_CASE("padding boundaries agree with the system sha256sum", "[api.sha256]") {
  if (std::system("command -v sha256sum > /dev/null 2>&1") != 0) {
    WARN("sha256sum not installed: boundary cross-check skipped");
    return;
  }
  uwbfuse::test::TempDir dir;
  for (std::size_t len : {1, 55, 56, 57, 63, 64, 65, 119, 120, 127, 128, 129, 1000}) {
    std::string msg;
    for (std::size_t i = 0; i < len; ++i) msg += static_cast<char>('!' + (i * 7) % 90);
    const std::string path = dir.file("m.bin");
    std::ofstream(path, std::ios::binary) << msg;
    std::FILE* p = popen(("sha256sum " + path).c_str(), "r");
    REQUIRE(p);
    char buf[65] = {};
    REQUIRE(std::fread(buf, 1, 64, p) == 64);
    pclose(p);
    INFO("length " << len);
    CHECK(to_hex(sha256(msg)) == std::string(buf, 64));
  }
}
