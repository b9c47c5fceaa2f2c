// Prometheus' text exposition format, as node_exporter's textfile collector reads it: each
// metric family once (HELP, TYPE), then its samples, label values escaped. meshcast-client
// and meshcast-server write their --metrics files with it.
#pragma once

#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace meshcast::common {

using MetricLabels = std::vector<std::pair<std::string_view, std::string_view>>;

class PrometheusText {
 public:
  explicit PrometheusText(std::string prefix);  // "meshcast_client_"

  // HELP and TYPE ("counter", "gauge") of the family the next samples belong to.
  void family(std::string_view name, std::string_view type, std::string_view help);
  void sample(std::string_view name, double value, const MetricLabels& labels = {});
  // A family of one sample.
  void metric(std::string_view name, std::string_view type, std::string_view help, double value) {
    family(name, type, help);
    sample(name, value);
  }
  // build_info{version="0.1.0",protocol="1"} 1: which build wrote the file.
  void build_info();
  std::string str() const { return out_.str(); }

 private:
  std::string prefix_;
  std::ostringstream out_;
};

}  // namespace meshcast::common
