// FNV-1a (64 bit) over bytes: the keys that tie a cache to what it was built from (a fine target's
// points and normals, the surface search's turns). A key, not a checksum against an adversary.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace facereg {

struct Fnv1a {
  uint64_t value = 1469598103934665603ull;  // the offset basis
  void add(const void* data, size_t bytes) {
    const auto* b = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < bytes; ++i) value = (value ^ b[i]) * 1099511628211ull;
  }
  // The length first, so that [a][b, c] and [a, b][c] differ.
  template <class T>
  void add_all(const std::vector<T>& v) {
    const size_t n = v.size();
    add(&n, sizeof n);
    if (n) add(v.data(), n * sizeof(T));
  }
};

}  // namespace facereg
