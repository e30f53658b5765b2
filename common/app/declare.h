#pragma once
// One declaration per option, read two ways. A process's options are one function template,
// `declare(V& v, Options& o)`, one line per option (`v.option(...)`, `v.flag(...)`,
// `v.choice(...)`, then its CLI11 settings). `AddTo` turns each line into a CLI11 option;
// `argv_of` turns a set of values back into the arguments that parse into it, writing an option
// only when its value differs from the struct's default (or the option is required), so that a
// child's command line says what was asked for and nothing else.
#include <algorithm>
#include <deque>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "app/argv.h"
#include "app/enum_option.h"

namespace railsan::app {

// The CLI11 settings of one declared option: applied to the option when it is put on a command
// line; for writing the option back only `required` counts (a required option is always written).
class OptionSettings {
 public:
  OptionSettings(CLI::Option* option, bool* required) : option_(option), required_(required) {}
  OptionSettings& check(const CLI::Validator& v) {
    if (option_) option_->check(v);
    return *this;
  }
  OptionSettings& capture_default_str() {
    if (option_) option_->capture_default_str();
    return *this;
  }
  OptionSettings& required() {
    if (option_) option_->required();
    if (required_) *required_ = true;
    return *this;
  }
  OptionSettings& needs(const std::string& other) {
    if (option_) option_->needs(other);
    return *this;
  }

 private:
  CLI::Option* option_;
  bool* required_;
};

// A whole number written in decimal digits only: CLI11 reads "-1" into an unsigned option as its
// largest value, which a seed must refuse rather than wrap. (No description: the help stays "UINT".)
inline CLI::Validator decimal_digits() {
  return CLI::Validator(
      [](std::string& text) {
        const bool digits = !text.empty() && text.find_first_not_of("0123456789") == std::string::npos;
        return digits ? std::string() : fmt::format("{} is not a whole number of decimal digits", text);
      },
      "");
}

// Puts the declared options on a CLI11 app: all of them, or with `only` just the ones named there
// (a command that shares some of a process's options), in the order they are declared.
class AddTo {
 public:
  explicit AddTo(CLI::App& app) : app_(app) {}
  AddTo(CLI::App& app, std::vector<std::string> only) : app_(app), only_(std::move(only)), filtered_(true) {}

  template <typename T>
  OptionSettings option(const std::string& name, T& value, const std::string& help) {
    return {wanted(name) ? app_.add_option(name, value, help) : nullptr, nullptr};
  }
  OptionSettings flag(const std::string& name, bool& on, const std::string& help) {
    return {wanted(name) ? app_.add_flag(name, on, help) : nullptr, nullptr};
  }
  template <typename E, typename Parse>
  OptionSettings choice(const std::string& name, E& value, const std::string& help, const std::vector<std::string>& words,
                        Parse parse) {
    return {wanted(name) ? add_enum_option(app_, name, value, help, words, parse) : nullptr, nullptr};
  }
  // Throws std::logic_error when `only` names an option the declaration does not have.
  void require_all_found() const {
    for (const auto& name : only_) {
      if (std::find(found_.begin(), found_.end(), name) == found_.end()) {
        throw std::logic_error(fmt::format("{}: no such option in this declaration", name));
      }
    }
  }

 private:
  bool wanted(const std::string& name) {
    if (!filtered_) return true;
    if (std::find(only_.begin(), only_.end(), name) == only_.end()) return false;
    found_.push_back(name);
    return true;
  }
  CLI::App& app_;
  std::vector<std::string> only_, found_;
  bool filtered_ = false;
};

// Records each declared option's value as command-line text (ArgvBuilder::text).
class ArgvRecorder {
 public:
  template <typename T>
  OptionSettings option(const std::string& name, const T& value, const std::string&) {
    Entry& e = add(name);
    if constexpr (is_vector<T>::value) {
      for (const auto& v : value) e.texts.push_back(ArgvBuilder::text(v));
    } else {
      e.texts = {ArgvBuilder::text(value)};
    }
    return {nullptr, &e.required};
  }
  OptionSettings flag(const std::string& name, const bool& on, const std::string&) {
    Entry& e = add(name);
    e.flag = true;
    if (on) e.texts = {"on"};
    return {nullptr, &e.required};
  }
  template <typename E, typename Parse>
  OptionSettings choice(const std::string& name, const E& value, const std::string&, const std::vector<std::string>&, Parse) {
    Entry& e = add(name);
    e.texts = {std::string(to_string(value))};
    return {nullptr, &e.required};
  }

  // The arguments for the options whose value differs from `defaults` (a record of the same
  // declaration over a default-made struct), and for the required ones.
  std::vector<std::string> differing_from(const ArgvRecorder& defaults) const {
    std::vector<std::string> args;
    for (std::size_t i = 0; i < entries_.size(); ++i) {
      const Entry& e = entries_[i];
      if (!e.required && e.texts == defaults.entries_.at(i).texts) continue;
      if (e.flag) {
        if (!e.texts.empty()) args.push_back(e.name);
        continue;
      }
      for (const auto& t : e.texts) args.insert(args.end(), {e.name, t});
    }
    return args;
  }

 private:
  template <typename T>
  struct is_vector : std::false_type {};
  template <typename T>
  struct is_vector<std::vector<T>> : std::true_type {};
  struct Entry {
    std::string name;
    std::vector<std::string> texts;
    bool flag = false, required = false;
  };
  Entry& add(const std::string& name) {
    entries_.push_back({name, {}, false, false});
    return entries_.back();
  }
  std::deque<Entry> entries_;  // stable addresses: OptionSettings points into an entry
};

// Puts the options that `declare(v, options)` declares on `app`: all of them, or with `only` just
// those (throwing std::logic_error for a name the declaration does not have).
template <typename Options, typename Declare>
void add_declared(CLI::App& app, Options& options, Declare declare) {
  AddTo v(app);
  declare(v, options);
}
template <typename Options, typename Declare>
void add_declared(CLI::App& app, Options& options, Declare declare, const std::vector<std::string>& only) {
  AddTo v(app, only);
  declare(v, options);
  v.require_all_found();
}

// The arguments (without the program) that parse back into `options`, given the declaration
// `declare(recorder, options)` of its type.
template <typename Options, typename Declare>
std::vector<std::string> argv_of(const Options& options, Declare declare) {
  Options asked = options, defaults{};
  ArgvRecorder now, fallback;
  declare(now, asked);
  declare(fallback, defaults);
  return now.differing_from(fallback);
}

}  // namespace railsan::app
