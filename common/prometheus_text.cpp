#include "common/prometheus_text.hpp"

#include "common/version.hpp"
#include "proto/datagram.hpp"

namespace meshcast::common {
namespace {

// As the exposition format asks: backslash, quote and newline escaped.
std::string label_value(std::string_view text) {
  std::string out;
  for (char c : text) {
    if (c == '\\' || c == '"') out.push_back('\\');
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out.push_back(c);
  }
  return out;
}

}  // namespace

PrometheusText::PrometheusText(std::string prefix) : prefix_(std::move(prefix)) { out_.precision(17); }

void PrometheusText::family(std::string_view name, std::string_view type, std::string_view help) {
  out_ << "# HELP " << prefix_ << name << ' ' << help << '\n' << "# TYPE " << prefix_ << name << ' ' << type << '\n';
}

void PrometheusText::sample(std::string_view name, double value, const MetricLabels& labels) {
  out_ << prefix_ << name;
  if (!labels.empty()) {
    out_ << '{';
    for (std::size_t i = 0; i < labels.size(); ++i)
      out_ << (i ? "," : "") << labels[i].first << "=\"" << label_value(labels[i].second) << '"';
    out_ << '}';
  }
  out_ << ' ' << value << '\n';
}

void PrometheusText::build_info() {
  family("build_info", "gauge", "The meshcast release and wire protocol version of the writer.");
  sample("build_info", 1, {{"version", release()}, {"protocol", std::to_string(proto::kVersion)}});
}

}  // namespace meshcast::common
