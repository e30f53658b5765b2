#pragma once
// Building a child process's command line by hand, option by option (tools/wifi/wifi_options.h,
// whose options depend on its subcommand): an option is written only when its value differs from
// the struct's default, so a command line says what was asked for. Options declared once with
// app/declare.h are written back by `argv_of` instead; both write values with `text`.
#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

#include <fmt/format.h>

namespace railsan::app {

class ArgvBuilder {
 public:
  // The value as the option parses it back: integers in decimal, doubles in their shortest form
  // that reads back to the same double.
  template <typename T>
  static std::string text(const T& v) {
    if constexpr (std::is_same_v<T, std::string>) return v;
    else return fmt::format("{}", v);
  }
  template <typename T>
  ArgvBuilder& value(const char* name, const T& v) {
    args_.insert(args_.end(), {name, text(v)});
    return *this;
  }
  template <typename T>
  ArgvBuilder& unless_default(const char* name, const T& v, const T& fallback) {
    if (!(v == fallback)) value(name, v);
    return *this;
  }
  ArgvBuilder& flag(const char* name, bool on) {
    if (on) args_.emplace_back(name);
    return *this;
  }
  template <typename T>
  ArgvBuilder& each(const char* name, const std::vector<T>& values) {
    for (const auto& v : values) value(name, v);
    return *this;
  }
  ArgvBuilder& positional(const std::string& v) {
    args_.push_back(v);
    return *this;
  }
  std::vector<std::string> take() { return std::move(args_); }

 private:
  std::vector<std::string> args_;
};

}  // namespace railsan::app
