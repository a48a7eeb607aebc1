// Heap-free printf subset for log output (see board.hpp for the conversions).
#include <cstdarg>
#include <cstdint>

#include "quadfx/hal/board.hpp"

namespace quadfx::hal {
namespace {

struct Out {
  char* buf;
  int cap;
  int len = 0;
  void put(char c) noexcept {
    if (len + 1 < cap) buf[len] = c;
    ++len;
  }
};

void put_uint(Out& o, unsigned long long v, unsigned base, bool upper, int width, bool zero,
              bool left, bool neg) noexcept {
  char tmp[24];
  int n = 0;
  const char* digits = upper ? "0123456789ABCDEF" : "0123456789abcdef";
  do {
    tmp[n++] = digits[v % base];
    v /= base;
  } while (v != 0 && n < 24);
  const int total = n + (neg ? 1 : 0);
  if (!left && !zero)
    for (int i = total; i < width; ++i) o.put(' ');
  if (neg) o.put('-');
  if (!left && zero)
    for (int i = total; i < width; ++i) o.put('0');
  while (n > 0) o.put(tmp[--n]);
  if (left)
    for (int i = total; i < width; ++i) o.put(' ');
}

}  // namespace

int vformat(char* buf, int n, const char* fmt, std::va_list ap) noexcept {
  Out o{buf, n};
  for (const char* p = fmt; *p != '\0'; ++p) {
    if (*p != '%') {
      o.put(*p);
      continue;
    }
    ++p;
    bool zero = false, left = false;
    while (*p == '0' || *p == '-') {
      if (*p == '0') zero = true;
      if (*p == '-') left = true;
      ++p;
    }
    int width = 0;
    while (*p >= '0' && *p <= '9') width = width * 10 + (*p++ - '0');
    int prec = -1;
    if (*p == '.') {
      ++p;
      prec = 0;
      while (*p >= '0' && *p <= '9') prec = prec * 10 + (*p++ - '0');
    }
    int lng = 0;
    while (*p == 'l') {
      ++lng;
      ++p;
    }
    switch (*p) {
      case 'd':
      case 'i': {
        long long v = lng >= 2 ? va_arg(ap, long long) : (lng == 1 ? va_arg(ap, long) : va_arg(ap, int));
        const bool neg = v < 0;
        const unsigned long long u = neg ? 0ull - static_cast<unsigned long long>(v) : static_cast<unsigned long long>(v);
        put_uint(o, u, 10, false, width, zero, left, neg);
        break;
      }
      case 'u':
      case 'x':
      case 'X': {
        unsigned long long v = lng >= 2 ? va_arg(ap, unsigned long long)
                                        : (lng == 1 ? va_arg(ap, unsigned long) : va_arg(ap, unsigned));
        put_uint(o, v, *p == 'u' ? 10u : 16u, *p == 'X', width, zero, left, false);
        break;
      }
      case 'c':
        o.put(static_cast<char>(va_arg(ap, int)));
        break;
      case 's': {
        const char* s = va_arg(ap, const char*);
        if (s == nullptr) s = "(null)";
        int len = 0;
        while (s[len] != '\0') ++len;
        if (!left) for (int i = len; i < width; ++i) o.put(' ');
        for (int i = 0; i < len; ++i) o.put(s[i]);
        if (left) for (int i = len; i < width; ++i) o.put(' ');
        break;
      }
      case 'f': {
        double v = va_arg(ap, double);
        if (prec < 0) prec = 6;
        if (prec > 9) prec = 9;
        if (v != v) {
          o.put('n'); o.put('a'); o.put('n');
          break;
        }
        const bool neg = v < 0;
        if (neg) v = -v;
        unsigned long long scale = 1;
        for (int i = 0; i < prec; ++i) scale *= 10;
        if (v > 9.2e18 / static_cast<double>(scale)) {
          if (neg) o.put('-');
          o.put('i'); o.put('n'); o.put('f');
          break;
        }
        const unsigned long long q = static_cast<unsigned long long>(v * static_cast<double>(scale) + 0.5);
        const int int_width = width > prec + 1 ? width - prec - (prec > 0 ? 1 : 0) : 0;
        put_uint(o, q / scale, 10, false, int_width, zero, false, neg);
        if (prec > 0) {
          o.put('.');
          put_uint(o, q % scale, 10, false, prec, true, false, false);
        }
        break;
      }
      case '%':
        o.put('%');
        break;
      case '\0':
        --p;
        break;
      default:
        o.put('%');
        o.put(*p);
        break;
    }
  }
  if (n > 0) buf[o.len < n ? o.len : n - 1] = '\0';
  return o.len < n ? o.len : (n > 0 ? n - 1 : 0);
}

int format(char* buf, int n, const char* fmt, ...) noexcept {
  std::va_list ap;
  va_start(ap, fmt);
  const int r = vformat(buf, n, fmt, ap);
  va_end(ap);
  return r;
}

int log_vprintf(const char* fmt, std::va_list ap) noexcept {
  char buf[256];
  const int r = vformat(buf, static_cast<int>(sizeof buf), fmt, ap);
  log_write(buf);
  return r;
}

int log_printf(const char* fmt, ...) noexcept {
  std::va_list ap;
  va_start(ap, fmt);
  const int r = log_vprintf(fmt, ap);
  va_end(ap);
  return r;
}

}  // namespace quadfx::hal
