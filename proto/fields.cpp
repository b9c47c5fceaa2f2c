#include "proto/fields.hpp"

#include <cmath>

namespace meshcast::proto {

void write_name(ByteWriter& w, const std::string& name) {
  const std::string cut = name.substr(0, kMaxModelName);
  w.u8(static_cast<std::uint8_t>(cut.size()));
  w.text(cut);
}

void write_box(ByteWriter& w, const Box& box) {
  for (double v : box.min) w.f64(v);
  for (double v : box.max) w.f64(v);
}

void write_flip(ByteWriter& w, const FlipParams& flip) {
  w.f32(flip.area_ratio);
  w.f32(flip.crease_deg);
  w.f32(flip.normal_variation_deg);
  w.f32(flip.min_angle_max_crease_deg);
  w.u32(flip.flip_budget);
}

namespace {

// Names end up in file names: printable ASCII without path separators.
bool name_char(char c) { return c >= 0x20 && c <= 0x7E && c != '/' && c != '\\'; }

}  // namespace

std::string model_name(std::string_view raw) {
  std::string name;
  bool in_character = false;  // after a non-ASCII byte: its UTF-8 continuation bytes add nothing
  for (const char c : raw) {
    const auto byte = static_cast<unsigned char>(c);
    const bool continuation = (byte & 0xC0) == 0x80;
    if (continuation && in_character) continue;
    in_character = byte >= 0x80;
    name.push_back(name_char(c) ? c : '_');
    if (name.size() == kMaxModelName) break;
  }
  return name;
}

Error read_name(ByteReader& r, std::string& name) {
  const std::size_t n = r.u8();
  auto bytes = r.bytes(n);
  if (r.failed()) return Error::truncated;
  if (n > kMaxModelName) return Error::bad_name;
  name.assign(bytes.begin(), bytes.end());
  for (char c : name)
    if (!name_char(c)) return Error::bad_name;
  return Error::none;
}

Error read_box(ByteReader& r, Box& box) {
  for (double& v : box.min) v = r.f64();
  for (double& v : box.max) v = r.f64();
  if (r.failed()) return Error::truncated;
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(box.min[a]) || !std::isfinite(box.max[a])) return Error::non_finite;
    if (!(box.min[a] < box.max[a])) return Error::bad_box;
    if (!std::isfinite(box.max[a] - box.min[a])) return Error::non_finite;
  }
  return Error::none;
}

Error read_quant_bits(ByteReader& r, std::uint8_t& bits) {
  bits = r.u8();
  if (r.failed()) return Error::truncated;
  if (bits < kMinQuantBits || bits > kMaxQuantBits) return Error::bad_quant_bits;
  return Error::none;
}

Error read_flip(ByteReader& r, FlipParams& flip) {
  float* values[] = {&flip.area_ratio, &flip.crease_deg, &flip.normal_variation_deg, &flip.min_angle_max_crease_deg};
  for (float* v : values) *v = r.f32();
  flip.flip_budget = r.u32();
  if (r.failed()) return Error::truncated;
  for (float* v : values) {
    if (!std::isfinite(*v)) return Error::non_finite;
    if (*v < 0 || *v > 360) return Error::count_out_of_range;
  }
  if (flip.flip_budget > kMaxFlipBudget) return Error::count_out_of_range;
  return Error::none;
}

}  // namespace meshcast::proto
