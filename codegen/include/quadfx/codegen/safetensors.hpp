// safetensors reader and writer (https://huggingface.co/docs/safetensors, format only).
//
// File layout: u64 little-endian N, then N bytes of UTF-8 JSON header, then the data buffer.
// The header maps tensor names to {"dtype", "shape", "data_offsets": [begin, end]} (offsets
// relative to the start of the data buffer) plus an optional "__metadata__" string map.
//
// The reader is strict: N must fit in the file, the header must be a JSON object, every
// tensor must have a supported dtype (F16, BF16, F32, F64), a shape whose element count times the dtype
// size equals end - begin, offsets inside the buffer, and the tensors must tile the buffer
// without overlap or holes. Values are widened to double and must be finite. Every error
// names the file and, where there is one, the tensor.
//
// The writer is deterministic: tensors sorted by name, laid out in that order, header keys
// sorted, header padded with spaces to a multiple of 8 bytes, no timestamps.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace quadfx::codegen {

/// Floating-point dtypes read (and written). F16 (IEEE binary16) and BF16 (bfloat16) are
/// converted exactly to double on read; on write, values are rounded to nearest, ties to even.
enum class DType { F32, F64, F16, BF16 };

const char* dtype_name(DType dtype) noexcept;
std::size_t dtype_size(DType dtype) noexcept;

struct Tensor {
  DType dtype = DType::F32;          // storage type in the file (values are held as double)
  std::vector<std::int64_t> shape;   // row-major, outermost first
  std::vector<double> values;        // product(shape) values, row-major

  std::int64_t numel() const noexcept;
  /// Size of dimension i, or 0 if the tensor has fewer dimensions.
  std::int64_t dim(std::size_t i) const noexcept { return i < shape.size() ? shape[i] : 0; }
};

/// A parsed file: tensors by name, the metadata string map, and the path for messages.
struct TensorFile {
  std::string path;
  std::map<std::string, Tensor> tensors;
  std::map<std::string, std::string> metadata;

  bool has(const std::string& name) const { return tensors.count(name) != 0; }
  /// The tensor, or an Error "<path>: tensor '<name>': missing (file has: a, b, ...)".
  const Tensor& get(const std::string& name) const;
};

/// Parses a whole file image; `path` only names the source in messages.
TensorFile parse_safetensors(const std::vector<std::uint8_t>& bytes, const std::string& path);
/// Reads and parses `path` (read_safetensors_bytes, then parse_safetensors).
TensorFile read_safetensors(const std::string& path);
/// The bytes of a safetensors file, read in three steps so that a bad file is refused before
/// the rest of it is read: the 8-byte header length (checked against the file size and the
/// 100 MB cap), the header (JSON checked, every tensor's offsets checked against the file),
/// then the data. Memory before the data: at most the cap.
std::vector<std::uint8_t> read_safetensors_bytes(const std::string& path);

/// Serialises tensors (values converted to each tensor's dtype) and metadata.
std::vector<std::uint8_t> serialize_safetensors(const std::map<std::string, Tensor>& tensors,
                                                const std::map<std::string, std::string>& metadata = {});
/// Serialises and writes atomically (temp file in the same folder, then rename).
void write_safetensors(const std::string& path, const std::map<std::string, Tensor>& tensors,
                       const std::map<std::string, std::string>& metadata = {});

/// Reads a whole file; Error naming the file if it cannot be read.
std::vector<std::uint8_t> read_file_bytes(const std::string& path);
/// Writes `bytes` to `path` through a temp file + rename, so `path` is either the old file or
/// the complete new one. Error naming the file on failure.
void write_file_atomic(const std::string& path, const std::string& bytes);

}  // namespace quadfx::codegen
