// safetensors reader/writer: round trip, determinism, strictness of the parser.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "quadfx/codegen/error.hpp"
#include "quadfx/codegen/safetensors.hpp"

namespace qc = quadfx::codegen;

namespace {

qc::Tensor tensor(qc::DType dt, std::vector<std::int64_t> shape, std::vector<double> v) {
  qc::Tensor t;
  t.dtype = dt;
  t.shape = std::move(shape);
  t.values = std::move(v);
  return t;
}

std::string header_text(const std::vector<std::uint8_t>& bytes) {
  std::uint64_t n = 0;
  for (int i = 7; i >= 0; --i) n = (n << 8) | bytes[i];
  return std::string(bytes.begin() + 8, bytes.begin() + 8 + static_cast<std::ptrdiff_t>(n));
}

// Builds a file image from a header text and a data buffer.
std::vector<std::uint8_t> image(const std::string& header, const std::vector<std::uint8_t>& data) {
  std::vector<std::uint8_t> out;
  const std::uint64_t n = header.size();
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<std::uint8_t>((n >> (8 * i)) & 0xffu));
  out.insert(out.end(), header.begin(), header.end());
  out.insert(out.end(), data.begin(), data.end());
  return out;
}

std::string error_of(const std::vector<std::uint8_t>& bytes) {
  try {
    qc::parse_safetensors(bytes, "bad.safetensors");
  } catch (const qc::Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Safetensors, RoundTripKeepsNamesShapesValuesAndMetadata) {
  std::map<std::string, qc::Tensor> in;
  in["actor.0.weight"] = tensor(qc::DType::F32, {2, 3}, {0.5, -1.25, 3.0, 1e-3, -7.0, 2.0});
  in["actor.0.bias"] = tensor(qc::DType::F32, {2}, {0.1, -0.2});
  in["weight_ih_l0"] = tensor(qc::DType::F64, {1, 2}, {0.1, 1.0 / 3.0});
  in["scalar"] = tensor(qc::DType::F64, {}, {42.0});
  const auto bytes = qc::serialize_safetensors(in, {{"format", "pt"}});
  const auto f = qc::parse_safetensors(bytes, "mem");
  ASSERT_EQ(f.tensors.size(), 4u);
  EXPECT_EQ(f.metadata.at("format"), "pt");
  for (const auto& [name, t] : in) {
    const auto& r = f.get(name);
    EXPECT_EQ(r.dtype, t.dtype) << name;
    EXPECT_EQ(r.shape, t.shape) << name;
    ASSERT_EQ(r.values.size(), t.values.size()) << name;
    for (std::size_t i = 0; i < t.values.size(); ++i) {
      const double expect = t.dtype == qc::DType::F32 ? static_cast<double>(static_cast<float>(t.values[i])) : t.values[i];
      EXPECT_EQ(r.values[i], expect) << name << "[" << i << "]";
    }
  }
}

TEST(Safetensors, WriterIsDeterministicSortedAndAligned) {
  std::map<std::string, qc::Tensor> a;
  a["b"] = tensor(qc::DType::F32, {1}, {1.0});
  a["a"] = tensor(qc::DType::F32, {3}, {1.0, 2.0, 3.0});
  const auto x = qc::serialize_safetensors(a, {{"k", "v"}});
  const auto y = qc::serialize_safetensors(a, {{"k", "v"}});
  EXPECT_EQ(x, y);
  const std::string h = header_text(x);
  EXPECT_EQ((h.size() + 8) % 8, 0u) << "header padded to 8 bytes";
  EXPECT_LT(h.find("\"__metadata__\""), h.find("\"a\"")) << h;
  EXPECT_LT(h.find("\"a\""), h.find("\"b\"")) << h;
  // "a" is laid out first: offsets [0, 12), "b" [12, 16).
  EXPECT_NE(h.find("\"data_offsets\":[0,12]"), std::string::npos) << h;
  EXPECT_NE(h.find("\"data_offsets\":[12,16]"), std::string::npos) << h;
}

TEST(Safetensors, AcceptsAFileWrittenTheOfficialWay) {
  // Hand-made image as safetensors.torch.save_file writes it: F32 [2], metadata, space padding.
  std::vector<std::uint8_t> data(8);
  const float v[2] = {1.5f, -2.0f};
  std::memcpy(data.data(), v, 8);
  const auto f = qc::parse_safetensors(
      image("{\"__metadata__\":{\"format\":\"pt\"},\"x\":{\"dtype\":\"F32\",\"shape\":[2],\"data_offsets\":[0,8]}}    ", data), "m");
  EXPECT_EQ(f.get("x").values, (std::vector<double>{1.5, -2.0}));
}

TEST(Safetensors, RejectsMalformedImagesNamingFileAndTensor) {
  const std::vector<std::uint8_t> four(4, 0);
  EXPECT_NE(error_of({1, 2, 3}).find("truncated"), std::string::npos);
  EXPECT_NE(error_of({1, 2, 3}).find("bad.safetensors: "), std::string::npos) << "names the file";
  EXPECT_TRUE(error_of(image("{}", {})).empty()) << "an empty file is valid";
  {
    auto img = image("{}", {});
    img[0] = 200;  // header length past the end
    EXPECT_NE(error_of(img).find("past the end"), std::string::npos);
  }
  EXPECT_NE(error_of(image("{not json", {})).find("not valid JSON"), std::string::npos);
  // The header starts with '{' (as the reference library requires): no array, no leading space, no BOM.
  EXPECT_NE(error_of(image("[1,2]", {})).find("header must start with '{', not '['"), std::string::npos);
  EXPECT_NE(error_of(image(" {}", {})).find("header must start with '{'"), std::string::npos);
  EXPECT_NE(error_of(image("\xef\xbb\xbf{}", {})).find("not '\\xef' (a UTF-8 byte order mark)"), std::string::npos)
      << error_of(image("\xef\xbb\xbf{}", {}));
  // A key twice in one object is refused by name: a tensor, a field of a tensor, a metadata key.
  const std::string dup = error_of(image("{\"w\":{\"dtype\":\"F32\",\"shape\":[1],\"data_offsets\":[0,4]},"
                                         "\"w\":{\"dtype\":\"F32\",\"shape\":[1],\"data_offsets\":[0,4]}}", four));
  EXPECT_NE(dup.find("header: duplicate key 'w'"), std::string::npos) << dup;
  EXPECT_NE(error_of(image("{\"w\":{\"dtype\":\"F32\",\"dtype\":\"F32\",\"shape\":[1],\"data_offsets\":[0,4]}}", four))
                .find("duplicate key 'dtype'"), std::string::npos);
  EXPECT_NE(error_of(image("{\"__metadata__\":{\"a\":\"1\",\"a\":\"2\"}}", {})).find("duplicate key 'a'"), std::string::npos);
  // The same key in two different objects is fine.
  EXPECT_TRUE(error_of(image("{\"__metadata__\":{\"dtype\":\"x\"},\"w\":{\"dtype\":\"F32\",\"shape\":[1],\"data_offsets\":[0,4]}}", four)).empty());
  const std::string e1 = error_of(image("{\"w\":{\"dtype\":\"I64\",\"shape\":[1],\"data_offsets\":[0,8]}}", std::vector<std::uint8_t>(8)));
  EXPECT_NE(e1.find("tensor 'w'"), std::string::npos) << e1;
  EXPECT_NE(e1.find("unsupported dtype 'I64'"), std::string::npos) << e1;
  EXPECT_NE(error_of(image("{\"w\":{\"dtype\":\"F32\",\"shape\":[2],\"data_offsets\":[0,4]}}", four)).find("needs 8"), std::string::npos);
  EXPECT_NE(error_of(image("{\"w\":{\"dtype\":\"F32\",\"shape\":[1],\"data_offsets\":[0,8]}}", four)).find("past the end"), std::string::npos);
  // Overlap: two tensors on the same bytes.
  const std::string ov = error_of(image(
      "{\"a\":{\"dtype\":\"F32\",\"shape\":[1],\"data_offsets\":[0,4]},\"b\":{\"dtype\":\"F32\",\"shape\":[1],\"data_offsets\":[0,4]}}", four));
  EXPECT_NE(ov.find("overlaps"), std::string::npos) << ov;
  // Hole and trailing bytes.
  EXPECT_NE(error_of(image("{\"a\":{\"dtype\":\"F32\",\"shape\":[1],\"data_offsets\":[4,8]}}", std::vector<std::uint8_t>(8))).find("hole"),
            std::string::npos);
  EXPECT_NE(error_of(image("{\"a\":{\"dtype\":\"F32\",\"shape\":[1],\"data_offsets\":[0,4]}}", std::vector<std::uint8_t>(8))).find("trailing"),
            std::string::npos);
  EXPECT_NE(error_of(image("{\"a\":{\"dtype\":\"F32\",\"shape\":[-1],\"data_offsets\":[0,4]}}", four)).find("non-negative"), std::string::npos);
  EXPECT_NE(error_of(image("{\"a\":{\"dtype\":\"F32\",\"shape\":[1]}}", four)).find("data_offsets"), std::string::npos);
  EXPECT_NE(error_of(image("{\"__metadata__\":{\"k\":1}}", {})).find("__metadata__"), std::string::npos);
}

TEST(Safetensors, RejectsNonFiniteValuesNamingTheTensor) {
  std::vector<std::uint8_t> data(8);
  const float v[2] = {1.0f, std::numeric_limits<float>::quiet_NaN()};
  std::memcpy(data.data(), v, 8);
  const std::string e = error_of(image("{\"actor.0.weight\":{\"dtype\":\"F32\",\"shape\":[2],\"data_offsets\":[0,8]}}", data));
  EXPECT_NE(e.find("tensor 'actor.0.weight'"), std::string::npos) << e;
  EXPECT_NE(e.find("element 1 is NaN"), std::string::npos) << e;
}

TEST(Safetensors, MissingTensorListsWhatTheFileHas) {
  std::map<std::string, qc::Tensor> in;
  in["actor.0.weight"] = tensor(qc::DType::F32, {1}, {1.0});
  const auto f = qc::parse_safetensors(qc::serialize_safetensors(in), "w.safetensors");
  try {
    f.get("actor.2.weight");
    FAIL() << "no error";
  } catch (const qc::Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("w.safetensors: tensor 'actor.2.weight': missing"), std::string::npos) << m;
    EXPECT_NE(m.find("actor.0.weight"), std::string::npos) << m;
  }
}

TEST(Safetensors, RandomCorruptionEitherParsesOrFailsCleanly) {
  // Mutated and truncated images of a valid file: the parser must throw Error or return a file
  // whose tensors are consistent; never crash, hang or read out of bounds (ASan builds check).
  std::map<std::string, qc::Tensor> in;
  in["actor.0.weight"] = tensor(qc::DType::F32, {3, 4}, std::vector<double>(12, 0.5));
  in["actor.0.bias"] = tensor(qc::DType::F64, {3}, {1.0, 2.0, 3.0});
  const auto good = qc::serialize_safetensors(in, {{"format", "pt"}});
  std::uint64_t state = 12345;
  auto next = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<std::size_t>(state >> 33);
  };
  int parsed = 0, rejected = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    auto img = good;
    const int edits = 1 + static_cast<int>(next() % 4);
    for (int k = 0; k < edits; ++k) img[next() % img.size()] = static_cast<std::uint8_t>(next());
    if (trial % 5 == 0) img.resize(next() % (img.size() + 1));
    try {
      const auto f = qc::parse_safetensors(img, "fuzz");
      for (const auto& [name, t] : f.tensors) ASSERT_EQ(static_cast<std::int64_t>(t.values.size()), t.numel()) << name;
      ++parsed;
    } catch (const qc::Error& e) {
      ASSERT_EQ(std::string(e.what()).rfind("fuzz: ", 0), 0u) << e.what();
      ++rejected;
    }
  }
  EXPECT_GT(rejected, 0);
  EXPECT_GT(parsed, 0) << "mutations inside the data buffer keep the file valid";
}

// F16 and BF16 as PyTorch writes them: read exactly, written rounded to nearest, ties to even.
TEST(Safetensors, HalfAndBfloat16RoundTripExactly) {
  const std::vector<double> in = {1.0, -2.5, 65504.0, std::ldexp(1.0, -14), std::ldexp(1.0, -24), 0.1,
                                  1.0 + std::ldexp(1.0, -11), 1.0 + 3 * std::ldexp(1.0, -11), -0.0, 3e-8};
  const std::vector<double> f16 = {1.0, -2.5, 65504.0, std::ldexp(1.0, -14), std::ldexp(1.0, -24), 0.0999755859375,
                                   1.0, 1.0 + std::ldexp(1.0, -9), -0.0, std::ldexp(1.0, -24)};  // 3e-8 is above the midpoint 2^-25
  const std::vector<double> bf16 = {1.0, -2.5, 65536.0, std::ldexp(1.0, -14), std::ldexp(1.0, -24), 0.10009765625,
                                    1.0, 1.0, -0.0, 3.003515303134918e-08};
  for (auto dt : {qc::DType::F16, qc::DType::BF16}) {
    qc::Tensor t;
    t.dtype = dt;
    t.shape = {static_cast<std::int64_t>(in.size())};
    t.values = in;
    const auto bytes = qc::serialize_safetensors({{"x", t}});
    const auto back = qc::parse_safetensors(bytes, "h.safetensors").get("x");
    EXPECT_EQ(back.dtype, dt);
    const auto& want = dt == qc::DType::F16 ? f16 : bf16;
    for (std::size_t i = 0; i < in.size(); ++i) EXPECT_EQ(back.values[i], want[i]) << qc::dtype_name(dt) << " " << in[i];
    EXPECT_EQ(bytes.size() % 2, 0u);
  }
  // Every finite half reads and writes back to the same bits.
  qc::Tensor all;
  all.dtype = qc::DType::F16;
  std::vector<std::uint8_t> raw;
  for (std::uint32_t h = 0; h < 65536; ++h)
    if (((h >> 10) & 0x1f) != 0x1f) {
      raw.push_back(static_cast<std::uint8_t>(h & 0xff));
      raw.push_back(static_cast<std::uint8_t>(h >> 8));
    }
  const std::string header = "{\"x\":{\"dtype\":\"F16\",\"shape\":[" + std::to_string(raw.size() / 2) + "],\"data_offsets\":[0," +
                             std::to_string(raw.size()) + "]}}";
  std::vector<std::uint8_t> file(8, 0);
  std::string h = header;
  while (h.size() % 8) h.push_back(' ');
  for (int i = 0; i < 8; ++i) file[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>((h.size() >> (8 * i)) & 0xff);
  file.insert(file.end(), h.begin(), h.end());
  file.insert(file.end(), raw.begin(), raw.end());
  const auto parsed = qc::parse_safetensors(file, "all.safetensors").get("x");
  const auto again = qc::serialize_safetensors({{"x", parsed}});
  ASSERT_GE(again.size(), raw.size());
  EXPECT_TRUE(std::equal(raw.begin(), raw.end(), again.end() - static_cast<std::ptrdiff_t>(raw.size())));
}
