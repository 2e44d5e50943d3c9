#include "options.h"

#include <cctype>
#include <sstream>
#include <type_traits>
#include <utility>

namespace refine {

Option::Option(std::string names_, OptionTarget target_, std::string help_)
    : names(std::move(names_)), target(std::move(target_)), help(std::move(help_)) {}

Option& Option::value(std::string name) {
  value_name = std::move(name);
  return *this;
}
Option& Option::defaulted() {
  RunConfig defaults;
  default_value = std::visit(
      [&](const auto& t) -> std::string {
        using T = std::decay_t<decltype(t)>;
        if constexpr (std::is_same_v<T, Choice>) {
          return t.names[t.get(defaults)];
        } else {
          using V = std::decay_t<decltype(t(defaults))>;
          if constexpr (std::is_arithmetic_v<V> && !std::is_same_v<V, bool>)
            return number_text(static_cast<double>(t(defaults)));
          if constexpr (std::is_same_v<V, std::string>) return t(defaults);
          return {};  // flags are off, optional numbers unset
        }
      },
      target);
  return *this;
}
Option& Option::range(std::optional<double> min, std::optional<double> max) {
  minimum = min;
  maximum = max;
  return *this;
}
Option& Option::in(std::string unit_suffix) {
  unit = std::move(unit_suffix);
  return *this;
}
Option& Option::in_slicer(SlicerElement element) {
  slicer = std::move(element);
  return *this;
}
Option& Option::reports(ReportValue (*f)(const RunConfig&, const ResolvedOptions&)) {
  reported = f;
  return *this;
}

std::string Option::long_flag() const {
  const auto at = names.find("--");
  return at == std::string::npos ? std::string() : names.substr(at + 2);
}

std::string Option::report_key() const {
  std::string key = positional() ? names : long_flag();
  for (char& ch : key)
    ch = ch == '-' ? '_' : static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return unit.empty() ? key : key + "_" + unit;
}

ReportValue reported_value(const Option& o, const RunConfig& config,
                           const ResolvedOptions& resolved) {
  if (o.reported) return o.reported(config, resolved);
  RunConfig c = config;  // the targets read through non-const accessors
  return std::visit(
      [&](const auto& target) -> ReportValue {
        using T = std::decay_t<decltype(target)>;
        if constexpr (std::is_same_v<T, Choice>) {
          return target.names[target.get(config)];
        } else {
          const auto& value = target(c);
          using V = std::decay_t<decltype(value)>;
          if constexpr (std::is_same_v<V, std::optional<double>>) {
            if (value) return *value;
            return nullptr;
          } else if constexpr (std::is_same_v<V, std::string>) {
            if (value.empty()) return nullptr;
            return value;
          } else if constexpr (std::is_same_v<V, bool> || std::is_same_v<V, double>) {
            return value;
          } else {
            return static_cast<std::int64_t>(value);
          }
        }
      },
      o.target);
}

std::string number_text(double v) {
  std::ostringstream s;
  s.precision(15);
  s << v;
  return s.str();
}

std::string one_line(std::string text) {
  for (char& ch : text)
    if (ch == '\n') ch = ' ';
  return text;
}

}  // namespace refine
