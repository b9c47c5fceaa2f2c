// Result<T>: a value or a typed decode error. Decoding never throws on bad input.
// (clang 14, which builds the fuzzers, has no std::expected.)
#pragma once

#include <cassert>
#include <optional>
#include <string_view>
#include <utility>

namespace meshcast::proto {

enum class Error {
  none = 0,
  truncated,           // fewer bytes than a field or a declared length needs
  bad_magic,
  bad_version,
  bad_type,
  bad_crc,
  bad_length,          // a declared length disagrees with the bytes present
  bad_reserved,        // a reserved field or padding bit is not zero
  count_out_of_range,  // a count is zero where it must not be, or absurd
  index_out_of_range,  // an index points past what it indexes
  bad_quant_bits,
  non_finite,          // NaN or infinite number where a finite one is needed
  bad_box,             // min >= max on some axis
  too_large,           // a size beyond the protocol's caps
  bad_name,
};

std::string_view to_string(Error e);

template <class T>
class Result {
 public:
  Result(T value) : value_(std::move(value)) {}                          // NOLINT: implicit by design
  Result(Error error) : error_(error) { assert(error != Error::none); }  // NOLINT

  bool ok() const { return value_.has_value(); }
  explicit operator bool() const { return ok(); }
  Error error() const { return error_; }
  const T& value() const& { return *value_; }
  T& value() & { return *value_; }
  T&& value() && { return std::move(*value_); }
  const T* operator->() const { return &*value_; }
  T* operator->() { return &*value_; }
  const T& operator*() const { return *value_; }

 private:
  std::optional<T> value_;
  Error error_ = Error::none;
};

}  // namespace meshcast::proto
