// server/api/crypto.h against answers it did not compute: the FIPS 180-2 example vectors (NIST),
// the system's sha256sum (an independent implementation) at the padding boundaries, and the
// properties the token code relies on for random bytes and the constant-time compare.
#include <catch2/catch.hpp>

#include <cstdio>
#include <fstream>
#include <set>

#include "server/api/crypto.h"
#include "store_test_util.h"

using uwbfuse::server::api::equal_constant_time;
using uwbfuse::server::api::random_bytes;
using uwbfuse::server::api::sha256_hex;

TEST_CASE("SHA-256: the FIPS 180-2 example vectors", "[api.crypto]") {
  CHECK(sha256_hex("abc") == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  CHECK(sha256_hex("") == "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  // The 448-bit message (two blocks after padding).
  CHECK(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq") ==
        "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  // The 896-bit message and one million 'a' (NIST CSRC additional examples).
  CHECK(sha256_hex("abcdefghbcdefghicdefghijdefghijkefghijklfghijklmghijklmnhijklmnoijklmnopjklmnopqklmnopqr"
                   "lmnopqrsmnopqrstnopqrstu") ==
        "cf5b16a778af8380036ce59e7b0492370b249b11e8f07a51afac45037afee9d1");
  CHECK(sha256_hex(std::string(1'000'000, 'a')) ==
        "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
  // Bytes a string_view must not stop at.
  CHECK(sha256_hex(std::string_view("a\0b", 3)) != sha256_hex("a"));
}

TEST_CASE("SHA-256: padding boundaries agree with the system sha256sum", "[api.crypto]") {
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
    CHECK(sha256_hex(msg) == std::string(buf, 64));
  }
}

TEST_CASE("random bytes: the length asked for, different every call", "[api.crypto]") {
  CHECK(random_bytes(0).empty());
  std::set<std::string> seen;
  std::size_t zero_bytes = 0;
  for (int i = 0; i < 100; ++i) {
    const std::string b = random_bytes(32);
    REQUIRE(b.size() == 32);
    for (char c : b) zero_bytes += c == '\0';
    seen.insert(b);
  }
  CHECK(seen.size() == 100);
  CHECK(zero_bytes < 100);  // 3200 bytes: about 12.5 zeros expected, not a zero-filled buffer
}

TEST_CASE("constant-time equality: equal, a byte apart, different lengths", "[api.crypto]") {
  CHECK(equal_constant_time("abcd", "abcd"));
  CHECK_FALSE(equal_constant_time("abcd", "abce"));
  CHECK_FALSE(equal_constant_time("abcd", "Abcd"));
  CHECK_FALSE(equal_constant_time("abc", "abcd"));
  CHECK_FALSE(equal_constant_time("", "a"));
  CHECK(equal_constant_time("", ""));
  CHECK_FALSE(equal_constant_time(std::string_view("a\0b", 3), std::string_view("a\0c", 3)));
}
