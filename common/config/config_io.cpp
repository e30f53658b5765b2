#include "config/config_io.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <set>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

namespace railsan::config {
namespace fs = std::filesystem;
using sim::ConfigError;

namespace {

std::string known_keys(sim::SimConfig& c) {
  std::string out;
  for (const auto& f : sim::config_fields(c)) out += (out.empty() ? "" : ", ") + std::string(f.key);
  return out;
}

// Sets one field from its text form; the error says what was expected.
void set_field(const sim::ConfigField& field, const std::string& text, std::string_view origin) {
  auto bad = [&](std::string_view expected) {
    throw ConfigError(fmt::format("{}: {}: '{}' is not {}", origin, field.key, text, expected));
  };
  std::visit(
      [&](auto* target) {
        using T = std::remove_pointer_t<decltype(target)>;
        if constexpr (std::is_same_v<T, bool>) {
          if (text == "true") *target = true;
          else if (text == "false") *target = false;
          else bad("true or false");
        } else if constexpr (std::is_same_v<T, int>) {
          std::size_t used = 0;
          long long v = 0;
          try {
            v = std::stoll(text, &used);
          } catch (const std::exception&) {
            bad("an integer");
          }
          if (used != text.size()) bad("an integer");
          if (static_cast<double>(v) < field.min || static_cast<double>(v) > field.max) {
            throw ConfigError(fmt::format("{}: {} = {} is outside [{}, {}]", origin, field.key, v, field.min, field.max));
          }
          *target = static_cast<int>(v);
        } else {
          // strtod, not stod: stod refuses subnormal values that to_yaml can print.
          char* end = nullptr;
          errno = 0;
          const double v = std::strtod(text.c_str(), &end);
          if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v) ||
              (errno == ERANGE && std::fabs(v) > 1.0)) {
            bad("a finite number");
          }
          if (v < field.min || v > field.max) {
            throw ConfigError(fmt::format("{}: {} = {} is outside [{}, {}]", origin, field.key, v, field.min, field.max));
          }
          *target = v;
        }
      },
      field.value);
}

const sim::ConfigField* find_field(const std::vector<sim::ConfigField>& fields, std::string_view key) {
  for (const auto& f : fields)
    if (f.key == key) return &f;
  return nullptr;
}

sim::SimConfig from_node(const YAML::Node& root, std::string_view origin) {
  sim::SimConfig config;
  const auto fields = sim::config_fields(config);
  if (!root || root.IsNull()) return config;  // an empty file: all defaults
  if (!root.IsMap()) throw ConfigError(fmt::format("{}: expected a mapping of sections (clusters, spreading, ...)", origin));
  std::set<std::string> seen;
  auto name_of = [&](const YAML::Node& key) {
    if (!key.IsScalar()) {
      throw ConfigError(fmt::format("{}: line {}: a section or key must be a plain name", origin, key.Mark().line + 1));
    }
    return key.Scalar();
  };
  for (const auto& section : root) {
    const auto section_name = name_of(section.first);
    if (!section.second.IsMap()) {
      throw ConfigError(fmt::format("{}: '{}' (line {}) must be a section of keys, e.g. 'spreading:\\n  period_steps: 4'",
                                    origin, section_name, section.first.Mark().line + 1));
    }
    for (const auto& kv : section.second) {
      const std::string key = section_name + "." + name_of(kv.first);
      if (!seen.insert(key).second) {
        throw ConfigError(fmt::format("{}: {} is given twice (line {})", origin, key, kv.first.Mark().line + 1));
      }
      const sim::ConfigField* field = find_field(fields, key);
      if (!field) {
        throw ConfigError(fmt::format("{}: unknown key '{}' (line {}); known keys: {}", origin, key,
                                      kv.first.Mark().line + 1, known_keys(config)));
      }
      if (!kv.second.IsScalar()) throw ConfigError(fmt::format("{}: {} must be a single value", origin, key));
      set_field(*field, kv.second.Scalar(), origin);
    }
  }
  sim::require_valid(config);
  return config;
}

}  // namespace

sim::SimConfig parse_sim_config(const std::string& yaml_text, std::string_view origin) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(fmt::format("{}: not valid YAML (line {}: {})", origin, e.mark.line + 1, e.msg));
  }
  return from_node(root, origin);
}

sim::SimConfig load_sim_config(const fs::path& path) {
  std::ifstream in(path);
  std::error_code ec;
  if (!fs::is_regular_file(path, ec) || !in) throw ConfigError(fmt::format("{}: no such config file", path.string()));
  std::stringstream text;
  text << in.rdbuf();
  return parse_sim_config(text.str(), path.string());
}

void apply_override(sim::SimConfig& config, std::string_view assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string_view::npos) {
    throw ConfigError(fmt::format("--set {}: expected section.key=value", assignment));
  }
  const std::string_view key = assignment.substr(0, eq);
  const auto fields = sim::config_fields(config);
  const sim::ConfigField* field = find_field(fields, key);
  if (!field) throw ConfigError(fmt::format("--set: unknown key '{}'; known keys: {}", key, known_keys(config)));
  set_field(*field, std::string(assignment.substr(eq + 1)), "--set");
}

std::string to_yaml(const sim::SimConfig& config) {
  sim::SimConfig copy = config;
  std::string out = "# railsan simulation config (docs/simulation.md explains every value)\n";
  std::string section;
  for (const auto& f : sim::config_fields(copy)) {
    const auto dot = f.key.find('.');
    const std::string this_section(f.key.substr(0, dot));
    if (this_section != section) {
      out += this_section + ":\n";
      section = this_section;
    }
    const std::string value = std::visit(
        [](auto* p) -> std::string {
          using T = std::remove_pointer_t<decltype(p)>;
          if constexpr (std::is_same_v<T, bool>) return *p ? "true" : "false";
          else return fmt::format("{}", *p);
        },
        f.value);
    out += fmt::format("  {}: {}  # {} [{}, {}]\n", f.key.substr(dot + 1), value, f.doc, f.min, f.max);
  }
  return out;
}

}  // namespace railsan::config
