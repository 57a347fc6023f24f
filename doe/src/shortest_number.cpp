// The shortest round-trip decimal of a double (shortest_number.h).
//
// Written by hand from R. Giulietti, "The Schubfach way to render doubles"
// (2020, the paper's figures 7 and 9; no code copied), because a results row
// of the household sweep formats 87 responses and std::to_chars (the only
// exact shortest formatter of Debian 12's toolchain: libstdc++'s Ryu; no
// libfmt, no Boost.Charconv in Boost 1.74) spends about 460 instructions on
// each, 45 k of the runner's 80 k instructions per run outside the
// simulation (bench/README.md, "Issue 16, runner pass (session 10)"). This
// one: three 128-bit products and a few comparisons for the digits, then the
// layout of std::to_chars; the digits are those of std::to_chars by
// construction (the shortest decimal in the rounding interval, the closest
// of those, ties to even), and tests/doe/test_factors.cpp compares the two
// strings over millions of doubles of every exponent.
#include "shortest_number.h"

#include <array>
#include <bit>
#include <charconv>
#include <cstdint>
#include <cstring>

namespace sprung::doe::internal {

namespace {

__extension__ typedef unsigned __int128 Uint128;

// floor(q log10 2), floor(q log10 2 + log10 3/4) and floor(e log2 10) by a
// fixed-point product (exact over the exponents of doubles: the tests cover
// every binary exponent).
int FloorLog10Pow2(int q) {
  return static_cast<int>((static_cast<std::int64_t>(q) * 661971961083LL) >> 41);
}
int FloorLog10ThreeQuartersPow2(int q) {
  return static_cast<int>((static_cast<std::int64_t>(q) * 661971961083LL - 274743187321LL) >> 41);
}
int FloorLog2Pow10(int e) {
  return static_cast<int>((static_cast<std::int64_t>(e) * 913124641741LL) >> 38);
}

// g(e) = floor(10^e 2^(125 - floor(e log2 10))) + 1, in [2^125, 2^126], for
// e = -k in [kMinPow10, kMaxPow10] (k = the decimal exponent of a normal
// double's rounding interval), computed once exactly with a small bignum.
constexpr int kMinPow10 = -292, kMaxPow10 = 324;
constexpr int kLimbs = 18;  // 1152 bits: 10^324 < 2^1077, 2^1100 below
using Pow10Limbs = std::array<std::uint64_t, kLimbs>;

// floor(x / 2^shift) where the result fits 128 bits.
Uint128 Pow10ShiftRight(const Pow10Limbs& x, int shift) {
  const auto at = [&x](int j) -> std::uint64_t {
    return j < kLimbs ? x[static_cast<std::size_t>(j)] : 0;
  };
  const int limb = shift / 64, bit = shift % 64;
  const Uint128 lo = (static_cast<Uint128>(at(limb + 1)) << 64) | at(limb);
  if (bit == 0) return lo;
  return (lo >> bit) | (static_cast<Uint128>(at(limb + 2)) << (128 - bit));
}

struct Pow10Table {
  std::array<Uint128, kMaxPow10 - kMinPow10 + 1> g;
  Pow10Table() {
    // e >= 0: 10^e, times 2^(125 - F) (F = floor(e log2 10) <= 125) or divided
    // by 2^(F - 125), floor.
    Pow10Limbs p{};
    p[0] = 1;
    for (int e = 0; e <= kMaxPow10; ++e) {
      if (e > 0) {
        std::uint64_t carry = 0;
        for (auto& l : p) {
          const Uint128 v = static_cast<Uint128>(l) * 10 + carry;
          l = static_cast<std::uint64_t>(v);
          carry = static_cast<std::uint64_t>(v >> 64);
        }
      }
      const int n = 125 - FloorLog2Pow10(e);
      const Uint128 floor = n >= 0 ? Pow10ShiftRight(p, 0) << n : Pow10ShiftRight(p, -n);
      g[static_cast<std::size_t>(e - kMinPow10)] = floor + 1;
    }
    // e < 0: floor(2^(125 - F) / 10^-e) = floor(floor(2^kTop / 10^-e) / 2^(kTop - 125 + F))
    // (nested floors of divisions by integers are exact).
    constexpr int kTop = 1100;
    Pow10Limbs x{};
    x[kTop / 64] = std::uint64_t{1} << (kTop % 64);
    for (int m = 1; m <= -kMinPow10; ++m) {
      Uint128 rem = 0;
      for (int i = kLimbs - 1; i >= 0; --i) {
        const Uint128 cur = (rem << 64) | x[static_cast<std::size_t>(i)];
        x[static_cast<std::size_t>(i)] = static_cast<std::uint64_t>(cur / 10);
        rem = cur % 10;
      }
      const int shift = kTop - 125 + FloorLog2Pow10(-m);
      g[static_cast<std::size_t>(-m - kMinPow10)] = Pow10ShiftRight(x, shift) + 1;
    }
  }
};

const Pow10Table& ShortestPow10Table() {
  static const Pow10Table table;
  return table;
}

// vb = g cp / 2^127 rounded to odd as the paper computes it: g split at
// bit 63 (g = g1 2^63 + g0), the low product's fraction dropped (which is
// what makes the one added to g vanish where 10^e 2^n is an integer, so
// that a value exactly halfway between two decimals, or a decimal exactly
// on the rounding interval's end, is seen exactly).
std::uint64_t RoundToOdd(Uint128 g, std::uint64_t cp) {
  constexpr std::uint64_t kMask63 = (std::uint64_t{1} << 63) - 1;
  const std::uint64_t g1 = static_cast<std::uint64_t>(g >> 63),
                      g0 = static_cast<std::uint64_t>(g) & kMask63;
  const std::uint64_t x1 = static_cast<std::uint64_t>((static_cast<Uint128>(g0) * cp) >> 64);
  const Uint128 y = static_cast<Uint128>(g1) * cp;
  const std::uint64_t y0 = static_cast<std::uint64_t>(y), y1 = static_cast<std::uint64_t>(y >> 64);
  const std::uint64_t z = (y0 >> 1) + x1;
  const std::uint64_t vbp = y1 + (z >> 63);
  return vbp | ((z & kMask63) != 0 ? 1u : 0u);
}

// The shortest decimal f 10^e (f without trailing zeros) of a positive
// normal double with significand c (2^52 <= c < 2^53) and exponent q
// (value c 2^q).
void ShortestDecimal(std::uint64_t c, int q, bool regular, std::uint64_t* f, int* e) {
  const std::uint64_t out = c & 1;  // an even significand's interval includes its ends
  const std::uint64_t cb = c << 2, cbr = cb + 2;
  std::uint64_t cbl;
  int k;
  if (regular) {
    cbl = cb - 2;
    k = FloorLog10Pow2(q);
  } else {  // c = 2^52: the interval below is half as wide
    cbl = cb - 1;
    k = FloorLog10ThreeQuartersPow2(q);
  }
  const int h = q + FloorLog2Pow10(-k) + 2;
  const Uint128 g = ShortestPow10Table().g[static_cast<std::size_t>(-k - kMinPow10)];
  const std::uint64_t vb = RoundToOdd(g, cb << h);  // 4 v / 10^k (round to odd)
  const std::uint64_t vbl = RoundToOdd(g, cbl << h), vbr = RoundToOdd(g, cbr << h);
  const std::uint64_t s = vb >> 2;  // >= 2^52 for a normal double
  std::uint64_t digits;
  // One digit fewer: the multiples of 10 around s (at most one of them in
  // the interval, which is narrower than 10 units of 10^k).
  const std::uint64_t sp10 = 10 * (s / 10), tp10 = sp10 + 10;
  const bool upin = vbl + out <= sp10 << 2, wpin = (tp10 << 2) + out <= vbr;
  if (upin != wpin) {
    digits = upin ? sp10 : tp10;
  } else {
    const std::uint64_t t = s + 1;
    const bool uin = vbl + out <= s << 2, win = (t << 2) + out <= vbr;
    if (uin != win) {
      digits = uin ? s : t;
    } else {  // both: the closer to v, ties to the even one
      const std::uint64_t mid = (s + t) << 1;
      digits = vb < mid || (vb == mid && (s & 1) == 0) ? s : t;
    }
  }
  while (digits % 10 == 0) {
    digits /= 10;
    ++k;
  }
  *f = digits;
  *e = k;
}

constexpr char kDigitPairs[] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

// The 8 decimal digits of x < 10^8 (leading zeros included) at p: two
// digits at a time by 32-bit products (a 64-bit division by 100 a pair
// costs about twice as many instructions).
void Write8Digits(std::uint32_t x, char* p) {
  const std::uint32_t hi = x / 10000, lo = x % 10000;
  std::memcpy(p, kDigitPairs + 2 * (hi / 100), 2);
  std::memcpy(p + 2, kDigitPairs + 2 * (hi % 100), 2);
  std::memcpy(p + 4, kDigitPairs + 2 * (lo / 100), 2);
  std::memcpy(p + 6, kDigitPairs + 2 * (lo % 100), 2);
}

// Number of decimal digits of 0 < f < 10^17: from its bit length
// (1233 / 4096 just below log10 2), corrected by one comparison.
int DecimalLength(std::uint64_t f) {
  static constexpr std::uint64_t kPow10[] = {1,
                                             10,
                                             100,
                                             1000,
                                             10000,
                                             100000,
                                             1000000,
                                             10000000,
                                             100000000,
                                             1000000000,
                                             10000000000,
                                             100000000000,
                                             1000000000000,
                                             10000000000000,
                                             100000000000000,
                                             1000000000000000,
                                             10000000000000000,
                                             100000000000000000};
  const int t = (std::bit_width(f) * 1233) >> 12;
  return t + (f >= kPow10[t] ? 1 : 0);
}

// The decimal digits of 0 < f < 10^17 ending at `end` (24 bytes writable
// before it; leading zeros may be written before the digits); returns their count.
int WriteShortestDigits(std::uint64_t f, char* end) {
  constexpr std::uint64_t k8 = 100000000;
  Write8Digits(static_cast<std::uint32_t>(f % k8), end - 8);
  if (f >= k8) {
    const std::uint64_t upper = f / k8;  // < 10^9
    Write8Digits(static_cast<std::uint32_t>(upper % k8), end - 16);
    end[-17] = static_cast<char>('0' + upper / k8);
  }
  return DecimalLength(f);
}

}  // namespace

char* WriteShortestNumber(char* first, double value) {
  std::uint64_t bits;
  std::memcpy(&bits, &value, sizeof(bits));
  const int biased = static_cast<int>((bits >> 52) & 0x7ff);
  const std::uint64_t fraction = bits & ((std::uint64_t{1} << 52) - 1);
  const auto library = [&] { return std::to_chars(first, first + 48, value).ptr; };
  if (biased == 0 || biased == 0x7ff) return library();  // zero, subnormal, inf, nan
  std::uint64_t f;
  int e;
  ShortestDecimal((std::uint64_t{1} << 52) | fraction, biased - 1075, fraction != 0 || biased == 1,
                  &f, &e);
  // The digits end 16 bytes before the end of `digits`, so that the copies
  // below may copy 16 or 17 bytes whatever the count (fixed sizes: no call).
  char digits[48] = {};
  char* const digits_end = digits + 24;
  const int n = WriteShortestDigits(f, digits_end);
  const char* d = digits_end - n;
  const int sci_exp = n - 1 + e;  // value = d.ddd 10^sci_exp
  const int abs_exp = sci_exp < 0 ? -sci_exp : sci_exp;
  const int sci_len = n + (n > 1 ? 1 : 0) + 2 + (abs_exp >= 100 ? 3 : 2);
  const int fixed_len = e >= 0 ? n + e : sci_exp >= 0 ? n + 1 : n + 1 - sci_exp;
  char* p = first;
  if (fixed_len <= sci_len) {
    // Zeros before the point: std::to_chars's own rule for large integers.
    if (e > 0) return library();
    if (bits >> 63) *p++ = '-';
    if (e == 0) {
      std::memcpy(p, d, 17);
      return p + n;
    }
    if (sci_exp >= 0) {  // d...d.d...d
      const int before = sci_exp + 1;
      std::memcpy(p, d, 17);
      p += before;
      *p++ = '.';
      std::memcpy(p, d + before, 16);
      return p + (n - before);
    }
    // 0.00d...d: at most 3 zeros after the point (else the scientific form
    // is shorter: 1 - sci_exp <= 4 + (n > 1)).
    std::memcpy(p, "0.00000000", 10);
    p += 2 + (-sci_exp - 1);
    std::memcpy(p, d, 17);
    return p + n;
  }
  if (bits >> 63) *p++ = '-';
  *p++ = d[0];
  if (n > 1) {
    *p++ = '.';
    std::memcpy(p, d + 1, 16);
    p += n - 1;
  }
  *p++ = 'e';
  *p++ = sci_exp < 0 ? '-' : '+';
  if (abs_exp >= 100) {
    *p++ = static_cast<char>('0' + abs_exp / 100);
    std::memcpy(p, kDigitPairs + 2 * (abs_exp % 100), 2);
  } else {
    std::memcpy(p, kDigitPairs + 2 * abs_exp, 2);
  }
  return p + 2;
}

}  // namespace sprung::doe::internal
