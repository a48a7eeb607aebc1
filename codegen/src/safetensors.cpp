#include "quadfx/codegen/safetensors.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <unistd.h>

#include "quadfx/codegen/error.hpp"
#include "quadfx/codegen/json_util.hpp"

namespace quadfx::codegen {

namespace {

using nlohmann::json;

// A header larger than this is certainly not a weights file (the official library uses 100 MB).
constexpr std::uint64_t kMaxHeaderBytes = 100u * 1024u * 1024u;
// Any dimension beyond this is refused (sizes are int in the models; [0, 2^63] has no data but
// would wrap to negative sizes).
constexpr std::uint64_t kMaxDim = 0x7fffffffu;

bool parse_dtype(const std::string& text, DType& out) {
  if (text == "F32") { out = DType::F32; return true; }
  if (text == "F64") { out = DType::F64; return true; }
  if (text == "F16") { out = DType::F16; return true; }
  if (text == "BF16") { out = DType::BF16; return true; }
  return false;
}

// IEEE binary16 -> double, exact (every half is a double): sign, 5-bit exponent, 10-bit fraction.
double half_to_double(std::uint16_t h) {
  const int sign = (h >> 15) & 1, exp = (h >> 10) & 0x1f, frac = h & 0x3ff;
  double v;
  if (exp == 0) v = std::ldexp(static_cast<double>(frac), -24);  // zero and subnormals
  else if (exp == 31) v = frac ? std::numeric_limits<double>::quiet_NaN() : std::numeric_limits<double>::infinity();
  else v = std::ldexp(static_cast<double>(frac | 0x400), exp - 25);
  return sign ? -v : v;
}

// double -> binary16, round to nearest, ties to even (through the exact double arithmetic of
// the scaled value); beyond the largest half (65504 + half an ulp) -> infinity.
std::uint16_t double_to_half(double v) {
  const std::uint16_t sign = std::signbit(v) ? 0x8000 : 0;
  const double a = std::fabs(v);
  if (std::isnan(v)) return 0x7e00;
  if (!(a < 65520.0)) return sign | 0x7c00;
  int e = 0;
  std::frexp(a, &e);                       // a = f * 2^e, f in [0.5, 1)
  const int exp = std::max(e - 1, -14);    // unbiased exponent, subnormals share -14
  const double scaled = std::ldexp(a, 10 - exp);  // the 11-bit significand, as a real
  double m = std::nearbyint(scaled);       // default rounding mode: to nearest, ties to even
  int biased = exp + 15;
  if (m >= 2048.0) { m /= 2.0; ++biased; }
  if (m < 1024.0) biased = 0;              // subnormal (or zero)
  const auto bits = static_cast<std::uint16_t>((biased << 10) | (static_cast<int>(m) & 0x3ff));
  return sign | bits;
}

double bf16_to_double(std::uint16_t b) {
  const std::uint32_t u = static_cast<std::uint32_t>(b) << 16;
  float f;
  std::memcpy(&f, &u, 4);
  return static_cast<double>(f);
}

// double -> bfloat16: to float first (exact for the values a bfloat16 can hold), then round the
// float to its top 16 bits, to nearest, ties to even.
std::uint16_t double_to_bf16(double v) {
  const float f = static_cast<float>(v);
  std::uint32_t u;
  std::memcpy(&u, &f, 4);
  if (std::isnan(f)) return 0x7fc0;
  u += 0x7fffu + ((u >> 16) & 1u);
  return static_cast<std::uint16_t>(u >> 16);
}

std::uint64_t read_u64_le(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

double load_value(const std::uint8_t* p, DType dtype) {
  // The file is little-endian; so are x86-64 and ARM hosts (checked below at compile time).
  if (dtype == DType::F16 || dtype == DType::BF16) {
    const auto u = static_cast<std::uint16_t>(p[0] | (p[1] << 8));
    return dtype == DType::F16 ? half_to_double(u) : bf16_to_double(u);
  }
  if (dtype == DType::F32) {
    float f;
    std::memcpy(&f, p, sizeof f);
    return static_cast<double>(f);
  }
  double d;
  std::memcpy(&d, p, sizeof d);
  return d;
}

static_assert(sizeof(float) == 4 && sizeof(double) == 8, "IEEE-754 float and double required");
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "the safetensors reader assumes a little-endian host"
#endif

struct Entry {
  std::string name;
  DType dtype;
  std::vector<std::int64_t> shape;
  std::uint64_t begin, end;
};

}  // namespace

const char* dtype_name(DType dtype) noexcept {
  switch (dtype) {
    case DType::F32: return "F32";
    case DType::F16: return "F16";
    case DType::BF16: return "BF16";
    case DType::F64: break;
  }
  return "F64";
}
std::size_t dtype_size(DType dtype) noexcept {
  switch (dtype) {
    case DType::F32: return 4;
    case DType::F16:
    case DType::BF16: return 2;
    case DType::F64: break;
  }
  return 8;
}

std::int64_t Tensor::numel() const noexcept {
  std::int64_t n = 1;
  for (auto d : shape) n *= d;
  return n;
}

const Tensor& TensorFile::get(const std::string& name) const {
  auto it = tensors.find(name);
  if (it == tensors.end()) {
    std::string names;
    for (const auto& kv : tensors) names += (names.empty() ? "" : ", ") + kv.first;
    fail_tensor(path, name, "missing (file has: " + (names.empty() ? std::string("no tensors") : names) + ")");
  }
  return it->second;
}

namespace {
// Opens `path` for reading: Error naming it if it is a folder, not a regular file, or unreadable.
std::ifstream open_input(const std::string& path) {
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (!ec && std::filesystem::is_directory(st)) fail(path, "is a directory, not a file");
  if (!ec && std::filesystem::exists(st) && !std::filesystem::is_regular_file(st)) fail(path, "is not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, std::string("cannot open: ") + std::strerror(errno));
  return in;
}
}  // namespace

std::vector<std::uint8_t> read_file_bytes(const std::string& path) {
  std::ifstream in = open_input(path);
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) fail(path, "read error");
  return bytes;
}

void write_file_atomic(const std::string& path, const std::string& bytes) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) fail(path, std::string("cannot create temporary file '") + tmp + "': " + std::strerror(errno));
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) {
      out.close();
      std::remove(tmp.c_str());
      fail(path, "write error on temporary file '" + tmp + "'");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    fail(path, "cannot rename temporary file into place: " + why);
  }
}

namespace {

// The checks the first 8 bytes allow, before anything else is read: the header length against
// the bytes that follow it and against the cap.
void check_header_length(std::uint64_t header_len, std::uint64_t available, const std::string& path) {
  if (header_len > available)
    fail(path, "header length " + std::to_string(header_len) + " runs past the end of the file (" +
                   std::to_string(available) + " bytes after the length field)");
  if (header_len > kMaxHeaderBytes)
    fail(path, "header length " + std::to_string(header_len) + " exceeds the " + std::to_string(kMaxHeaderBytes) +
                   "-byte cap (not a weights file)");
  if (header_len < 2) fail(path, "header of " + std::to_string(header_len) + " bytes cannot hold a JSON object");
}

// The header (its JSON text, `data_size` bytes of data after it): metadata into `file`, one
// Entry per tensor, every offset checked against the data buffer, which the tensors must tile.
std::vector<Entry> parse_layout(const char* hbegin, std::uint64_t header_len, std::uint64_t data_size, const std::string& path,
                                TensorFile& file) {
  // As the reference library: the header is a JSON object and its first byte is '{' (no BOM,
  // no leading space); trailing spaces are the writers' padding.
  if (hbegin[0] != '{')
    fail(path, "header must start with '{', not '" + std::string(1, hbegin[0]) + "'" +
                   (static_cast<unsigned char>(hbegin[0]) == 0xef ? " (a UTF-8 byte order mark)" : ""));
  const json header = parse_json_strict(hbegin, hbegin + header_len, path, "header");
  if (!header.is_object()) fail(path, "header is JSON but not an object");
  file.path = path;
  std::vector<Entry> entries;
  for (auto it = header.begin(); it != header.end(); ++it) {
    const std::string& name = it.key();
    const json& v = it.value();
    if (name == "__metadata__") {
      if (!v.is_object()) fail(path, "__metadata__ must be an object of strings");
      for (auto m = v.begin(); m != v.end(); ++m) {
        if (!m.value().is_string()) fail(path, "__metadata__ entry '" + m.key() + "' is not a string");
        file.metadata[m.key()] = m.value().get<std::string>();
      }
      continue;
    }
    if (!v.is_object()) fail_tensor(path, name, "header entry is not an object");
    for (auto f = v.begin(); f != v.end(); ++f)
      if (f.key() != "dtype" && f.key() != "shape" && f.key() != "data_offsets")
        fail_tensor(path, name, "unknown header field '" + f.key() + "'");
    if (!v.contains("dtype") || !v["dtype"].is_string()) fail_tensor(path, name, "missing string field 'dtype'");
    if (!v.contains("shape") || !v["shape"].is_array()) fail_tensor(path, name, "missing array field 'shape'");
    if (!v.contains("data_offsets") || !v["data_offsets"].is_array() || v["data_offsets"].size() != 2)
      fail_tensor(path, name, "missing field 'data_offsets' [begin, end]");
    Entry e;
    e.name = name;
    const std::string dt = v["dtype"].get<std::string>();
    if (!parse_dtype(dt, e.dtype)) fail_tensor(path, name, "unsupported dtype '" + dt + "' (supported: F16, BF16, F32, F64)");
    std::uint64_t numel = 1;
    for (const auto& d : v["shape"]) {
      if (!d.is_number_unsigned()) fail_tensor(path, name, "shape entries must be non-negative integers");
      const std::uint64_t dim = d.get<std::uint64_t>();
      if (dim > kMaxDim)
        fail_tensor(path, name, "shape dimension " + std::to_string(dim) + " exceeds " + std::to_string(kMaxDim));
      if (dim != 0 && numel > std::numeric_limits<std::uint64_t>::max() / 16 / dim)
        fail_tensor(path, name, "shape is too large");
      numel *= dim;
      e.shape.push_back(static_cast<std::int64_t>(dim));
    }
    const json& off = v["data_offsets"];
    if (!off[0].is_number_unsigned() || !off[1].is_number_unsigned())
      fail_tensor(path, name, "data_offsets must be non-negative integers");
    e.begin = off[0].get<std::uint64_t>();
    e.end = off[1].get<std::uint64_t>();
    if (e.end < e.begin) fail_tensor(path, name, "data_offsets end < begin");
    if (e.end > data_size)
      fail_tensor(path, name, "data_offsets [" + std::to_string(e.begin) + ", " + std::to_string(e.end) +
                                  ") past the end of the data buffer (" + std::to_string(data_size) + " bytes)");
    if (e.end - e.begin != numel * dtype_size(e.dtype))
      fail_tensor(path, name, "data_offsets span " + std::to_string(e.end - e.begin) + " bytes but shape x " + dt +
                                  " needs " + std::to_string(numel * dtype_size(e.dtype)));
    entries.push_back(std::move(e));
  }

  // The tensors must tile the data buffer: sorted by offset, no overlap, no hole.
  std::vector<const Entry*> order;
  for (const auto& e : entries) order.push_back(&e);
  std::sort(order.begin(), order.end(), [](const Entry* a, const Entry* b) {
    return a->begin != b->begin ? a->begin < b->begin : a->end < b->end;
  });
  std::uint64_t cursor = 0;
  for (const Entry* e : order) {
    if (e->begin < cursor) fail_tensor(path, e->name, "data overlaps the previous tensor's bytes");
    if (e->begin > cursor) fail_tensor(path, e->name, "hole in the data buffer before this tensor");
    cursor = e->end;
  }
  if (cursor != data_size)
    fail(path, std::to_string(data_size - cursor) + " trailing bytes after the last tensor (truncated or corrupt file)");

  return entries;
}

// The values of one tensor from its bytes (Entry's dtype and shape), every one finite.
Tensor decode_tensor(const Entry& e, const std::uint8_t* p, const std::string& path) {
  Tensor t;
  t.dtype = e.dtype;
  t.shape = e.shape;
  const std::size_t n = (e.end - e.begin) / dtype_size(e.dtype);
  t.values.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double x = load_value(p + i * dtype_size(e.dtype), e.dtype);
    if (!std::isfinite(x)) fail_tensor(path, e.name, "element " + std::to_string(i) + " is " + (std::isnan(x) ? "NaN" : "Inf"));
    t.values[i] = x;
  }
  return t;
}

}  // namespace

TensorFile parse_safetensors(const std::vector<std::uint8_t>& bytes, const std::string& path) {
  if (bytes.size() < 8)
    fail(path, "truncated: " + std::to_string(bytes.size()) + " bytes, a safetensors file starts with an 8-byte header length");
  const std::uint64_t header_len = read_u64_le(bytes.data());
  const std::uint64_t available = bytes.size() - 8;
  check_header_length(header_len, available, path);
  TensorFile file;
  const auto entries = parse_layout(reinterpret_cast<const char*>(bytes.data() + 8), header_len, available - header_len, path, file);
  const std::uint8_t* data = bytes.data() + 8 + header_len;
  for (const auto& e : entries) file.tensors.emplace(e.name, decode_tensor(e, data + e.begin, path));
  return file;
}

std::vector<std::uint8_t> read_safetensors_bytes(const std::string& path) {
  std::ifstream in = open_input(path);
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  in.seekg(0, std::ios::beg);
  if (size < 0 || !in) fail(path, "cannot read its size");
  const auto file_size = static_cast<std::uint64_t>(size);
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(std::min<std::uint64_t>(file_size, 8)));
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!in) fail(path, "read error");
  if (file_size < 8)
    fail(path, "truncated: " + std::to_string(file_size) + " bytes, a safetensors file starts with an 8-byte header length");
  // Length, cap and header first: a file whose header is refused is never read further.
  const std::uint64_t header_len = read_u64_le(bytes.data());
  check_header_length(header_len, file_size - 8, path);
  bytes.resize(static_cast<std::size_t>(8 + header_len));
  in.read(reinterpret_cast<char*>(bytes.data() + 8), static_cast<std::streamsize>(header_len));
  if (!in) fail(path, "read error in the header");
  TensorFile layout_only;
  parse_layout(reinterpret_cast<const char*>(bytes.data() + 8), header_len, file_size - 8 - header_len, path, layout_only);
  bytes.resize(static_cast<std::size_t>(file_size));
  in.read(reinterpret_cast<char*>(bytes.data() + 8 + header_len), static_cast<std::streamsize>(file_size - 8 - header_len));
  if (!in || in.gcount() != static_cast<std::streamsize>(file_size - 8 - header_len)) fail(path, "read error in the data (file changed while read?)");
  return bytes;
}

TensorFile read_safetensors(const std::string& path) { return parse_safetensors(read_safetensors_bytes(path), path); }

std::vector<std::uint8_t> serialize_safetensors(const std::map<std::string, Tensor>& tensors,
                                                const std::map<std::string, std::string>& metadata) {
  json header = json::object();
  std::uint64_t offset = 0;
  for (const auto& kv : tensors) {  // std::map: sorted by name
    const Tensor& t = kv.second;
    if (kv.first == "__metadata__") throw Error("cannot write a tensor named '__metadata__'");
    if (static_cast<std::int64_t>(t.values.size()) != t.numel())
      throw Error("tensor '" + kv.first + "': " + std::to_string(t.values.size()) + " values for shape of " +
                  std::to_string(t.numel()) + " elements");
    const std::uint64_t bytes = t.values.size() * dtype_size(t.dtype);
    json shape = json::array();
    for (auto d : t.shape) shape.push_back(static_cast<std::uint64_t>(d));
    header[kv.first] = {{"dtype", dtype_name(t.dtype)}, {"shape", shape}, {"data_offsets", {offset, offset + bytes}}};
    offset += bytes;
  }
  if (!metadata.empty()) header["__metadata__"] = metadata;
  std::string text = header.dump();  // nlohmann's object is a sorted map: deterministic
  while ((text.size() + 8) % 8 != 0) text.push_back(' ');

  std::vector<std::uint8_t> out;
  out.reserve(8 + text.size() + offset);
  const std::uint64_t n = text.size();
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<std::uint8_t>((n >> (8 * i)) & 0xffu));
  out.insert(out.end(), text.begin(), text.end());
  for (const auto& kv : tensors) {
    for (double v : kv.second.values) {
      std::uint8_t buf[8];
      if (kv.second.dtype == DType::F16 || kv.second.dtype == DType::BF16) {
        const std::uint16_t u = kv.second.dtype == DType::F16 ? double_to_half(v) : double_to_bf16(v);
        out.push_back(static_cast<std::uint8_t>(u & 0xffu));
        out.push_back(static_cast<std::uint8_t>(u >> 8));
      } else if (kv.second.dtype == DType::F32) {
        const float f = static_cast<float>(v);
        std::memcpy(buf, &f, 4);
        out.insert(out.end(), buf, buf + 4);
      } else {
        std::memcpy(buf, &v, 8);
        out.insert(out.end(), buf, buf + 8);
      }
    }
  }
  return out;
}

void write_safetensors(const std::string& path, const std::map<std::string, Tensor>& tensors,
                       const std::map<std::string, std::string>& metadata) {
  std::vector<std::uint8_t> bytes;
  try {
    bytes = serialize_safetensors(tensors, metadata);
  } catch (const Error& e) {
    throw Error(path, e);
  }
  write_file_atomic(path, std::string(bytes.begin(), bytes.end()));
}

}  // namespace quadfx::codegen
