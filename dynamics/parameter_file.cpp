#include "dynamics/parameter_file.hpp"

#include "common/json_file.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>

#include "common/error.hpp"
#include "dynamics/effects.hpp"

namespace diaphragm::dynamics {

namespace {

// 1-based line of the first `"key"` after the "dynamic_model" key in the file text; 0 when not found.
int line_of(const std::string& text, const std::string& key) {
  if (text.empty()) return 0;
  std::size_t from = text.find("\"dynamic_model\"");
  if (from == std::string::npos) return 0;
  if (!key.empty()) from = text.find("\"" + key + "\"", from);
  if (from == std::string::npos) return 0;
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(from), '\n'));
}

[[noreturn]] void fail(const std::string& source, const std::string& text, const std::string& key,
                       const std::string& problem) {
  const int line = line_of(text, key);
  const std::string where = line > 0 ? source + ":" + std::to_string(line) : source;
  throw ConfigError(where + ": key 'dynamic_model" + (key.empty() ? "" : "." + key) + "': " + problem);
}

}  // namespace

ParameterSet parameters_from_json(const nlohmann::json& root, const std::string& source, const std::string& text) {
  if (!root.is_object()) throw ConfigError(source + ": the parameter file must hold a JSON object");
  auto it = root.find("dynamic_model");
  if (it == root.end())
    throw ConfigError(source + ": key 'dynamic_model': missing (the lumped model's parameters, Table 6 symbols)");
  const nlohmann::json& m = *it;
  if (!m.is_object()) fail(source, text, "", "must be an object of Table 6 symbols");
  // The paper's parameters must all be there (named in Table 6 order, as the file lists them).
  for (const auto& s : parameter_catalogue())
    if (find_effect(s.effect)->paper && m.find(s.name) == m.end())
      fail(source, text, "", "missing key '" + s.name + "' (" + s.unit + ")");
  ParameterSet p;
  for (auto e = m.begin(); e != m.end(); ++e) {
    const ParameterSpec* s = find_parameter(e.key());
    if (!s) continue;
    if (!e->is_number()) fail(source, text, e.key(), "must be a number (" + s->unit + ")");
    p.set(e.key(), e->get<double>());
  }
  for (auto e = m.begin(); e != m.end(); ++e)
    if (!find_parameter(e.key())) {
      std::string added;
      for (const auto& id : added_effect_ids())
        for (const auto& n : find_effect(id)->parameters) added += (added.empty() ? "" : ", ") + n;
      fail(source, text, e.key(),
           "unknown key (expected the Table 6 symbols and ks, or an added effect's: " + added + ")");
    }
  try {
    validate(p);
  } catch (const InputError& e) {
    fail(source, text, e.key(), e.problem());
  }
  return canonical(p);
}

ParameterSet read_parameter_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open the parameter file");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  return parameters_from_json(parse_json_strict(text, path), path, text);
}

nlohmann::ordered_json to_json(const ParameterSet& p) {
  nlohmann::ordered_json m = nlohmann::ordered_json::object();
  const ParameterSet c = canonical(p);
  for (const auto& [name, value] : c.entries()) m[name] = value;
  nlohmann::ordered_json root = nlohmann::ordered_json::object();
  root["dynamic_model"] = m;
  return root;
}

}  // namespace diaphragm::dynamics
