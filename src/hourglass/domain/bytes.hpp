#pragma once
// Plain values in and out of a byte buffer, for MPI messages (MPI_BYTE: the bits travel as they are).
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <type_traits>
#include <vector>

namespace hourglass::domain {

struct ByteWriter {
  std::vector<char> bytes;
  template <class T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const std::size_t at = bytes.size();
    bytes.resize(at + sizeof(T));
    std::memcpy(bytes.data() + at, &v, sizeof(T));
  }
  template <class T>
  void put_vector(const std::vector<T>& v) {
    put(static_cast<std::uint64_t>(v.size()));
    const std::size_t at = bytes.size();
    bytes.resize(at + v.size() * sizeof(T));
    if (!v.empty()) std::memcpy(bytes.data() + at, v.data(), v.size() * sizeof(T));
  }
};

struct ByteReader {
  const char* at;
  const char* end;
  ByteReader(const char* data, std::size_t size) : at(data), end(data + size) {}
  template <class T>
  T get() {
    static_assert(std::is_trivially_copyable_v<T>);
    if (static_cast<std::size_t>(end - at) < sizeof(T)) throw std::runtime_error("domain: a message ended early");
    T v;
    std::memcpy(&v, at, sizeof(T));
    at += sizeof(T);
    return v;
  }
  template <class T>
  std::vector<T> get_vector() {
    const std::uint64_t n = get<std::uint64_t>();
    if (static_cast<std::uint64_t>(end - at) / sizeof(T) < n) throw std::runtime_error("domain: a message ended early");
    std::vector<T> v(n);
    if (n) std::memcpy(v.data(), at, n * sizeof(T));
    at += n * sizeof(T);
    return v;
  }
  bool done() const { return at == end; }
};

}  // namespace hourglass::domain
