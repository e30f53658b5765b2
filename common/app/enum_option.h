#pragma once
// A command-line option spelled as a word and held as an enum: the help shows the words and the
// default word, as for a plain text option checked with CLI::IsMember.
#include <string>
#include <string_view>
#include <vector>

#include <CLI/CLI.hpp>

namespace railsan::app {

// `parse` turns a word into the enum; `to_string(E)` (found by argument lookup) turns it back.
template <typename E, typename Parse>
CLI::Option* add_enum_option(CLI::App& app, const std::string& name, E& value, const std::string& help,
                             const std::vector<std::string>& words, Parse parse) {
  return app.add_option_function<std::string>(name, [&value, parse](const std::string& s) { value = parse(s); }, help)
      ->check(CLI::IsMember(words))
      ->default_str(std::string(to_string(value)));
}

}  // namespace railsan::app
