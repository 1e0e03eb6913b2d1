// Console text without printf (newlib-nano's printf pulls in malloc for floating point): a fixed
// buffer with integer, hex and double formatting. Doubles are written as a rounded decimal for
// people plus the exact IEEE bit pattern for tools ("0.0235289362 0x3f98177e1c1c8b4a").
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string_view>

namespace tjc::target {

class Text {
 public:
  Text& operator<<(std::string_view s) {
    for (char c : s) put(c);
    return *this;
  }
  Text& operator<<(const char* s) { return *this << std::string_view(s); }
  Text& operator<<(char c) {
    put(c);
    return *this;
  }
  Text& operator<<(uint32_t v) { return dec(v); }
  Text& operator<<(int32_t v) {
    if (v < 0) {
      put('-');
      return dec(static_cast<uint32_t>(-(static_cast<int64_t>(v))));
    }
    return dec(static_cast<uint32_t>(v));
  }
  Text& operator<<(uint64_t v) {
    char tmp[20];
    int n = 0;
    do {
      tmp[n++] = static_cast<char>('0' + v % 10u);
      v /= 10u;
    } while (v != 0);
    while (n > 0) put(tmp[--n]);
    return *this;
  }
  Text& dec(uint32_t v) { return *this << static_cast<uint64_t>(v); }
  Text& hex(uint64_t v, int digits) {
    put('0');
    put('x');
    for (int i = digits - 1; i >= 0; --i) put("0123456789abcdef"[(v >> (4 * i)) & 0xFu]);
    return *this;
  }
  // Rounded to 10 significant digits in scientific form, then the exact bits.
  Text& real(double v) {
    uint64_t bits = 0;
    std::memcpy(&bits, &v, sizeof bits);
    if (v != v) {
      *this << "nan";
    } else if (v - v != 0.0) {
      *this << (v < 0 ? "-inf" : "inf");
    } else {
      if (v < 0) {
        put('-');
        v = -v;
      }
      int exp10 = 0;
      if (v != 0.0) {
        while (v >= 10.0) {
          v /= 10.0;
          ++exp10;
        }
        while (v < 1.0) {
          v *= 10.0;
          --exp10;
        }
      }
      // v * 1e9 is in [1e9, 1e10): positive, and + 0.5 is exact there (no lround in the image).
      auto digits = static_cast<uint64_t>(v * 1e9 + 0.5);  // NOLINT(bugprone-incorrect-roundings)
      if (digits >= 10'000'000'000ull) {
        digits /= 10u;
        ++exp10;
      }
      put(static_cast<char>('0' + digits / 1'000'000'000ull));
      put('.');
      char frac[9];
      uint64_t rest = digits % 1'000'000'000ull;
      for (int i = 8; i >= 0; --i) {
        frac[i] = static_cast<char>('0' + rest % 10u);
        rest /= 10u;
      }
      for (char c : frac) put(c);
      put('e');
      *this << static_cast<int32_t>(exp10);
    }
    put(' ');
    return hex(bits, 16);
  }
  std::string_view view() const { return {buf_, len_}; }
  const char* c_str() {
    buf_[len_ < kSize ? len_ : kSize - 1] = '\0';
    return buf_;
  }
  void clear() { len_ = 0; }

 private:
  static constexpr std::size_t kSize = 160;
  void put(char c) {
    if (len_ + 1 < kSize) buf_[len_++] = c;
  }
  char buf_[kSize];
  std::size_t len_ = 0;
};

}  // namespace tjc::target
