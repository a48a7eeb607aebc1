// Unit tests of the link's byte layer: CRC-32 and COBS (known answers, the word-at-a-time
// paths against byte-at-a-time references, the streaming decoder's feed).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <random>
#include <vector>

#include "quadfx/link/cobs.hpp"
#include "quadfx/link/crc32.hpp"

namespace ql = quadfx::link;

namespace {

std::vector<std::uint8_t> bytes(const char* s) {
  return std::vector<std::uint8_t>(s, s + std::strlen(s));
}

}  // namespace

TEST(Crc32, KnownAnswers) {
  const auto check = bytes("123456789");
  EXPECT_EQ(ql::crc32(check.data(), check.size()), 0xCBF43926u);
  EXPECT_EQ(ql::crc32(nullptr, 0), 0x00000000u);
  const auto fox = bytes("The quick brown fox jumps over the lazy dog");
  EXPECT_EQ(ql::crc32(fox.data(), fox.size()), 0x414FA339u);
  // Incremental update equals one-shot.
  std::uint32_t reg = ql::kCrc32Init;
  reg = ql::crc32_update(reg, check.data(), 4);
  reg = ql::crc32_update(reg, check.data() + 4, check.size() - 4);
  EXPECT_EQ(ql::crc32_final(reg), 0xCBF43926u);
  // The table is built at compile time and the CRC is usable in constant expressions.
  static constexpr std::uint8_t kCheck[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  static_assert(ql::crc32(kCheck, sizeof kCheck) == 0xCBF43926u);
}

TEST(Cobs, KnownVectors) {
  // Vectors from the COBS paper's description (worked by hand).
  struct Case {
    std::vector<std::uint8_t> in, out;
  };
  const std::vector<Case> cases = {
      {{}, {0x01}},
      {{0x00}, {0x01, 0x01}},
      {{0x00, 0x00}, {0x01, 0x01, 0x01}},
      {{0x11, 0x22, 0x00, 0x33}, {0x03, 0x11, 0x22, 0x02, 0x33}},
      {{0x11, 0x22, 0x33, 0x44}, {0x05, 0x11, 0x22, 0x33, 0x44}},
      {{0x11, 0x00, 0x00, 0x00}, {0x02, 0x11, 0x01, 0x01, 0x01}},
  };
  for (const auto& c : cases) {
    std::vector<std::uint8_t> enc(ql::cobs_max_encoded_size(c.in.size()));
    const std::size_t n = ql::cobs_encode(c.in.data(), c.in.size(), enc.data(), enc.size());
    enc.resize(n);
    EXPECT_EQ(enc, c.out);
    std::vector<std::uint8_t> dec(c.in.size() + 1);
    const long m = ql::cobs_decode(enc.data(), enc.size(), dec.data(), dec.size());
    ASSERT_EQ(m, static_cast<long>(c.in.size()));
    dec.resize(static_cast<std::size_t>(m));
    EXPECT_EQ(dec, c.in);
  }
}

TEST(Cobs, LongRunsAndRandomRoundTrip) {
  std::mt19937 rng(1234);
  for (std::size_t len : {253u, 254u, 255u, 508u, 600u}) {
    for (int zeros = 0; zeros < 2; ++zeros) {
      std::vector<std::uint8_t> in(len);
      for (auto& b : in) b = static_cast<std::uint8_t>(zeros ? rng() % 4 : 1 + rng() % 255);
      std::vector<std::uint8_t> enc(ql::cobs_max_encoded_size(len));
      const std::size_t n = ql::cobs_encode(in.data(), len, enc.data(), enc.size());
      ASSERT_GT(n, 0u);
      for (std::size_t i = 0; i < n; ++i) ASSERT_NE(enc[i], 0x00) << "zero in COBS output";
      std::vector<std::uint8_t> dec(len);
      ASSERT_EQ(ql::cobs_decode(enc.data(), n, dec.data(), dec.size()), static_cast<long>(len));
      EXPECT_EQ(dec, in);
      // The streaming decoder agrees.
      ql::CobsStreamDecoder<700> s;
      for (std::size_t i = 0; i < n; ++i)
        ASSERT_EQ(s.push(enc[i]), ql::CobsStreamDecoder<700>::Event::None);
      ASSERT_EQ(s.push(0x00), ql::CobsStreamDecoder<700>::Event::Frame);
      EXPECT_EQ(std::vector<std::uint8_t>(s.data(), s.data() + s.size()), in);
    }
  }
}

namespace {

// Byte-at-a-time references for the word-at-a-time code paths.
std::vector<std::uint8_t> reference_cobs_encode(const std::vector<std::uint8_t>& in) {
  std::vector<std::uint8_t> out(1, 0x00);
  std::size_t code_at = 0;
  std::uint8_t code = 1;
  for (std::uint8_t b : in) {
    if (b == 0x00) {
      out[code_at] = code;
      code_at = out.size();
      out.push_back(0x00);
      code = 1;
      continue;
    }
    out.push_back(b);
    if (++code == 0xFF) {
      out[code_at] = code;
      code_at = out.size();
      out.push_back(0x00);
      code = 1;
    }
  }
  out[code_at] = code;
  return out;
}

std::uint32_t reference_crc32(const std::uint8_t* p, std::size_t n) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= p[i];
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? (0xEDB88320u ^ (c >> 1)) : (c >> 1);
  }
  return c ^ 0xFFFFFFFFu;
}

// Random bytes with a given share of zeros, plus the patterns the link carries: zero words
// (counters, 0.0f), floats with two low zero bytes (1.0f, 40.0f), long zero-free runs.
std::vector<std::uint8_t> patterned_bytes(std::mt19937& rng, std::size_t len, int pattern) {
  std::vector<std::uint8_t> v(len);
  for (std::size_t i = 0; i < len; ++i) {
    const auto r = static_cast<std::uint32_t>(rng());
    switch (pattern % 6) {
      case 0: v[i] = static_cast<std::uint8_t>(1 + r % 255); break;      // no zero
      case 1: v[i] = static_cast<std::uint8_t>(r % 256); break;          // ~0.4% zeros
      case 2: v[i] = (r % 10 < 3) ? 0 : static_cast<std::uint8_t>(r >> 8); break;
      case 3: v[i] = (r % 10 < 8) ? 0 : static_cast<std::uint8_t>(1 + (r >> 8) % 255); break;
      case 4: v[i] = ((i / 4) % 3 == 0 || (i % 4 < 2 && r % 2)) ? 0 : 0x3F; break;
      default: v[i] = (i % 300 < 260) ? static_cast<std::uint8_t>(1 + r % 255) : 0; break;
    }
  }
  return v;
}

}  // namespace

TEST(Cobs, WordEncodeEqualsBytewiseReference) {
  std::mt19937 rng(99);
  std::vector<std::uint8_t> storage(1200);
  for (int pattern = 0; pattern < 6; ++pattern) {
    for (std::size_t len = 0; len < 700; len += (len < 40 ? 1 : 1 + rng() % 37)) {
      const auto in = patterned_bytes(rng, len, pattern);
      const auto expected = reference_cobs_encode(in);
      for (std::size_t offset : {0u, 1u, 3u}) {  // unaligned input and output
        std::copy(in.begin(), in.end(), storage.begin() + static_cast<long>(offset));
        std::vector<std::uint8_t> enc(ql::cobs_max_encoded_size(len) + offset);
        const std::size_t n = ql::cobs_encode(storage.data() + offset, len, enc.data() + offset,
                                              enc.size() - offset);
        ASSERT_EQ(n, expected.size()) << "pattern " << pattern << " len " << len;
        ASSERT_TRUE(std::equal(expected.begin(), expected.end(), enc.begin() + static_cast<long>(offset)))
            << "pattern " << pattern << " len " << len << " offset " << offset;
      }
    }
  }
  // Every 254-byte block boundary position relative to a word.
  for (std::size_t run = 250; run < 262; ++run) {
    for (std::size_t lead = 0; lead < 5; ++lead) {
      std::vector<std::uint8_t> in(lead, 0x00);
      in.insert(in.end(), run, 0x5A);
      in.push_back(0x00);
      in.insert(in.end(), run, 0xA5);
      std::vector<std::uint8_t> enc(ql::cobs_max_encoded_size(in.size()));
      const std::size_t n = ql::cobs_encode(in.data(), in.size(), enc.data(), enc.size());
      enc.resize(n);
      ASSERT_EQ(enc, reference_cobs_encode(in)) << "run " << run << " lead " << lead;
    }
  }
}

TEST(Cobs, StreamFeedEqualsPushAndDecode) {
  // feed() in random chunks (the word path) against push() byte by byte and cobs_decode(),
  // with 0xFF blocks, short blocks, frames at capacity and one byte over.
  std::mt19937 rng(5);
  constexpr std::size_t kCap = 600;
  for (int pattern = 0; pattern < 6; ++pattern) {
    for (std::size_t len : {0u, 1u, 3u, 4u, 5u, 7u, 8u, 63u, 253u, 254u, 255u, 256u, 508u, 599u, 600u, 601u}) {
      const auto in = patterned_bytes(rng, len, pattern);
      const auto enc = reference_cobs_encode(in);
      std::vector<std::uint8_t> stream(1, 0x00);
      stream.insert(stream.end(), enc.begin(), enc.end());
      stream.push_back(0x00);
      ql::CobsStreamDecoder<kCap> a;
      ql::CobsStreamDecoder<kCap>::Event ea = ql::CobsStreamDecoder<kCap>::Event::None;
      for (std::uint8_t b : stream) {
        const auto e = a.push(b);
        if (e != ql::CobsStreamDecoder<kCap>::Event::Empty) ea = e;
      }
      for (int trial = 0; trial < 4; ++trial) {
        ql::CobsStreamDecoder<kCap> b;
        ql::CobsStreamDecoder<kCap>::Event eb = ql::CobsStreamDecoder<kCap>::Event::None;
        const std::size_t offset = rng() % 4;  // unaligned source
        std::vector<std::uint8_t> buf(offset);
        buf.insert(buf.end(), stream.begin(), stream.end());
        for (std::size_t i = offset; i < buf.size();) {
          const std::size_t chunk = std::min<std::size_t>(buf.size() - i, 1 + rng() % (trial == 0 ? 3 : 400));
          ql::CobsStreamDecoder<kCap>::Event e;
          i += b.feed(buf.data() + i, chunk, e);
          if (e != ql::CobsStreamDecoder<kCap>::Event::None && e != ql::CobsStreamDecoder<kCap>::Event::Empty) eb = e;
        }
        ASSERT_EQ(eb, ea) << "pattern " << pattern << " len " << len;
        ASSERT_EQ(b.size(), a.size());
        ASSERT_TRUE(std::equal(a.data(), a.data() + a.size(), b.data()));
      }
      if (len <= kCap) {
        ASSERT_EQ(ea, ql::CobsStreamDecoder<kCap>::Event::Frame) << "pattern " << pattern << " len " << len;
        EXPECT_EQ(std::vector<std::uint8_t>(a.data(), a.data() + a.size()), in);
        std::vector<std::uint8_t> dec(len + 1);
        ASSERT_EQ(ql::cobs_decode(enc.data(), enc.size(), dec.data(), dec.size()), static_cast<long>(len));
        dec.resize(len);
        EXPECT_EQ(dec, in);
      } else {
        EXPECT_EQ(ea, ql::CobsStreamDecoder<kCap>::Event::Overflow);
      }
    }
  }
}

TEST(Crc32, WordPathEqualsBitwiseOnAnyAlignmentAndLength) {
  std::mt19937 rng(3);
  std::vector<std::uint8_t> buf(400);
  for (auto& b : buf) b = static_cast<std::uint8_t>(rng());
  for (std::size_t offset = 0; offset < 8; ++offset) {
    for (std::size_t len = 0; len < 80; ++len)
      ASSERT_EQ(ql::crc32(buf.data() + offset, len), reference_crc32(buf.data() + offset, len))
          << "offset " << offset << " len " << len;
    for (std::size_t len : {161u, 162u, 167u, 336u, 391u})
      ASSERT_EQ(ql::crc32(buf.data() + offset, len), reference_crc32(buf.data() + offset, len));
  }
  // Split updates at every point, odd pieces included.
  for (std::size_t cut = 0; cut <= 37; ++cut) {
    std::uint32_t reg = ql::crc32_update(ql::kCrc32Init, buf.data() + 1, cut);
    reg = ql::crc32_update(reg, buf.data() + 1 + cut, 37 - cut);
    ASSERT_EQ(ql::crc32_final(reg), reference_crc32(buf.data() + 1, 37));
  }
}

TEST(Cobs, EncodeRefusesSmallBuffer) {
  std::uint8_t in[10] = {1, 2, 3};
  std::uint8_t out[10];
  EXPECT_EQ(ql::cobs_encode(in, 10, out, 10), 0u);
  EXPECT_EQ(ql::cobs_decode(in, 3, out, 1), -1);  // 0x01 0x02 0x03: ends inside a block
}
