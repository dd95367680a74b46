// Fuzz bytes taken as values, front to back; zeros once they run out (so
// every input is a whole sequence). Plain, so that the targets build with
// gcc too (libFuzzer's FuzzedDataProvider is clang's).
#pragma once

#include <cstddef>
#include <cstdint>
#include <algorithm>
#include <cstring>
#include <type_traits>

namespace flotilla::fuzz {

class FuzzInput {
 public:
  FuzzInput(const uint8_t* data, size_t size) : p_(data), end_(data + size) {}

  bool empty() const { return p_ == end_; }

  template <typename T>
  T Take() {
    static_assert(std::is_trivially_copyable_v<T>);
    T v{};
    const size_t n = std::min(sizeof(T), static_cast<size_t>(end_ - p_));
    std::memcpy(&v, p_, n);
    p_ += n;
    return v;
  }

  // A small number in [0, n): most fields are worth fuzzing near their range.
  uint32_t Below(uint32_t n) { return n == 0 ? 0 : Take<uint8_t>() % n; }

  // Mostly in range (0..n, n just past it), sometimes anything.
  uint32_t Near(uint32_t n) {
    const uint8_t how = Take<uint8_t>();
    return how < 224 ? Below(n + 2) : Take<uint32_t>();
  }

 private:
  const uint8_t* p_;
  const uint8_t* end_;
};

}  // namespace flotilla::fuzz
