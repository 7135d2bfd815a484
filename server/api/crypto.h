#pragma once
// The three primitives the API needs, from OpenSSL's libcrypto (already linked for TLS): a SHA-256
// digest (token hashes at rest, floor plan ETags), bytes from the operating system's CSPRNG (token
// secrets) and a comparison whose time does not depend on where two strings differ.
#include <cstddef>
#include <string>
#include <string_view>

namespace uwbfuse::server::api {

std::string sha256_hex(std::string_view data);  // 64 lowercase hex digits
// `n` bytes from RAND_bytes. Throws std::runtime_error when OpenSSL cannot seed its generator, so a
// caller never gets predictable bytes.
std::string random_bytes(std::size_t n);
// CRYPTO_memcmp over the whole length. Unequal lengths return false at once: only equal-length
// secrets (hashes, always 64) are compared, so the length says nothing.
bool equal_constant_time(std::string_view a, std::string_view b);

}  // namespace uwbfuse::server::api
