#include "common/config.hpp"
#include "common/format.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace diaphragm {

bool Range::contains(double x) const {
  if (std::isnan(x)) return false;
  if (std::isinf(x) && !allow_infinite) return false;
  if (lo_open ? !(x > lo) : !(x >= lo)) return false;
  if (hi_open ? !(x < hi) : !(x <= hi)) return false;
  return true;
}


std::string Range::describe() const {
  bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  if (has_lo && !has_hi) return (lo_open ? "> " : ">= ") + num(lo, 12);
  if (!has_lo && has_hi) return (hi_open ? "< " : "<= ") + num(hi, 12);
  if (has_lo && has_hi)
    return std::string("in ") + (lo_open ? "(" : "[") + num(lo, 12) + ", " + num(hi, 12) + (hi_open ? ")" : "]");
  return "finite";
}

std::string Range::problem(double x) const {
  if (std::isnan(x) || (std::isinf(x) && !allow_infinite)) return "must be a finite number, got " + num(x, 12);
  return "must be " + describe() + ", got " + num(x, 12);
}

std::string ResolvedConfig::to_toml() const {
  std::string out;
  for (const auto& [k, v] : values) out += k + " = " + v + "\n";
  return out;
}

ConfigTable::ConfigTable(std::shared_ptr<void> doc, const toml::table* t, std::string path,
                         std::shared_ptr<std::string> file, std::shared_ptr<std::string> text,
                         std::shared_ptr<ResolvedConfig> resolved,
                         std::shared_ptr<const std::vector<Override>> overrides)
    : doc_(std::move(doc)),
      table_(t),
      path_(std::move(path)),
      file_(std::move(file)),
      text_(std::move(text)),
      resolved_(std::move(resolved)),
      overrides_(std::move(overrides)),
      used_(std::make_shared<std::map<std::string, bool>>()) {}

ConfigTable::~ConfigTable() = default;

Override parse_override(std::string_view arg) {
  const std::size_t eq = arg.find('=');
  if (eq == std::string_view::npos)
    throw ConfigError("--set " + std::string(arg) + ": expected KEY=VALUE, e.g. rd.wall_thickness=0.7");
  Override o{std::string(arg.substr(0, eq)), std::string(arg.substr(eq + 1))};
  auto trim = [](std::string& s) {
    const auto a = s.find_first_not_of(" \t"), b = s.find_last_not_of(" \t");
    s = a == std::string::npos ? "" : s.substr(a, b - a + 1);
  };
  trim(o.key), trim(o.value);
  if (o.key.empty()) throw ConfigError("--set " + std::string(arg) + ": the key is empty");
  if (o.value.empty()) throw ConfigError("--set " + std::string(arg) + ": the value is empty");
  return o;
}

Override numeric_override(std::string key, double value) { return {std::move(key), diaphragm::num(value, 17)}; }

namespace {

struct KeyPart {
  std::string name;
  std::vector<std::size_t> indices;  // "segments[2]" -> name "segments", {2}
};

bool bare_key_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
}

// "a.b[2].c" -> {a}, {b, [2]}, {c}; throws on anything that is not bare keys and indices.
std::vector<KeyPart> split_key(const std::string& key, const std::string& where) {
  std::vector<KeyPart> parts;
  std::size_t i = 0;
  auto bad = [&](const std::string& why) -> ConfigError { return ConfigError(where + ": " + why); };
  while (i <= key.size()) {
    KeyPart p;
    while (i < key.size() && bare_key_char(key[i])) p.name += key[i++];
    if (p.name.empty()) throw bad("'" + key + "' is not a key (dotted names, e.g. rd.wall_thickness)");
    while (i < key.size() && key[i] == '[') {
      const std::size_t close = key.find(']', i);
      if (close == std::string::npos || close == i + 1) throw bad("unclosed or empty index in '" + key + "'");
      std::size_t v = 0;
      for (std::size_t k = i + 1; k < close; ++k) {
        if (key[k] < '0' || key[k] > '9') throw bad("index '" + key.substr(i, close - i + 1) + "' is not a number");
        v = 10 * v + static_cast<std::size_t>(key[k] - '0');
        if (v > 1000000) throw bad("index in '" + key + "' is too large");
      }
      p.indices.push_back(v);
      i = close + 1;
    }
    parts.push_back(std::move(p));
    if (i == key.size()) break;
    if (key[i] != '.') throw bad("unexpected '" + std::string(1, key[i]) + "' in '" + key + "'");
    ++i;
  }
  return parts;
}

// The value as a TOML node whose source is the override itself, so later errors name it.
toml::table parse_value(const std::string& dotted, const std::string& value, const std::string& where) {
  try {
    return toml::parse(dotted + " = " + value, where);
  } catch (const toml::parse_error&) {
  }
  // A bare word (trapezoidal, odt, HNBR70) is a string.
  const bool word = !value.empty() && std::all_of(value.begin(), value.end(), [](char c) {
    return bare_key_char(c) || c == '.' || c == '+';
  });
  if (word) {
    try {
      return toml::parse(dotted + " = \"" + value + "\"", where);
    } catch (const toml::parse_error&) {
    }
  }
  throw ConfigError(where + ": '" + value + "' is not a value (a number, true/false, a \"string\" or an array)");
}

// Merge src into dst: tables merge, everything else replaces.
void merge(toml::table& dst, toml::table& src, const std::string& prefix, const std::string& where) {
  for (auto&& [k, v] : src) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    toml::node* existing = dst.get(k.str());
    if (v.is_table() && existing) {
      if (!existing->is_table()) throw ConfigError(where + ": '" + key + "' is not a table in the file");
      merge(*existing->as_table(), *v.as_table(), key, where);
      continue;
    }
    if (existing && existing->is_table() && !v.is_table())
      throw ConfigError(where + ": '" + key + "' is a table; set one of its keys instead");
    dst.insert_or_assign(k.str(), std::move(v));
  }
}

void apply_override(toml::table& root, const Override& o) {
  const std::string where = "--set " + o.text();
  const std::vector<KeyPart> parts = split_key(o.key, where);
  // Walk the parts that index arrays by hand (TOML dotted keys cannot); the rest is a dotted-key snippet.
  std::size_t last_indexed = parts.size();
  for (std::size_t i = 0; i < parts.size(); ++i)
    if (!parts[i].indices.empty()) last_indexed = i;
  toml::table* cur = &root;
  std::string path;
  if (last_indexed < parts.size()) {
    for (std::size_t i = 0; i <= last_indexed; ++i) {
      const KeyPart& p = parts[i];
      path += (path.empty() ? "" : ".") + p.name;
      toml::node* n = cur->get(p.name);
      if (!n) throw ConfigError(where + ": '" + path + "' is not in the file (an indexed key must exist)");
      for (std::size_t k = 0; k < p.indices.size(); ++k) {
        toml::array* a = n->as_array();
        if (!a) throw ConfigError(where + ": '" + path + "' is not an array");
        if (p.indices[k] >= a->size())
          throw ConfigError(where + ": '" + path + "' has " + std::to_string(a->size()) + " elements, no [" +
                            std::to_string(p.indices[k]) + "]");
        path += "[" + std::to_string(p.indices[k]) + "]";
        if (i == parts.size() - 1 && k == p.indices.size() - 1) {
          // The value replaces an array element.
          toml::table v = parse_value("v", o.value, where);
          a->replace(a->begin() + static_cast<std::ptrdiff_t>(p.indices[k]), std::move(*v.get("v")));
          return;
        }
        n = a->get(p.indices[k]);
      }
      if (i < parts.size() - 1) {
        cur = n->as_table();
        if (!cur) throw ConfigError(where + ": '" + path + "' is not a table");
      }
    }
  }
  std::string dotted;
  for (std::size_t i = last_indexed < parts.size() ? last_indexed + 1 : 0; i < parts.size(); ++i)
    dotted += (dotted.empty() ? "" : ".") + parts[i].name;
  toml::table snippet = parse_value(dotted, o.value, where);
  merge(*cur, snippet, path, where);
}

// The dotted key a line of TOML text assigns ("[rd]" above, "bore_diameter = 1e999" on it -> "rd.bore_diameter"),
// or "" when the line assigns none: so that a syntax error can name the key the user wrote.
std::string key_on_line(const std::string& text, std::size_t line) {
  std::string table, key;
  std::size_t n = 1, pos = 0;
  while (pos <= text.size() && n <= line) {
    const std::size_t end = std::min(text.find('\n', pos), text.size());
    std::string l = text.substr(pos, end - pos);
    const std::size_t a = l.find_first_not_of(" \t");
    l = a == std::string::npos ? "" : l.substr(a);
    if (n < line && !l.empty() && l[0] == '[') {
      const std::size_t close = l.find(']');
      table = close == std::string::npos ? "" : l.substr(l[1] == '[' ? 2 : 1, close - (l[1] == '[' ? 2 : 1));
    }
    if (n == line) {
      std::size_t k = 0;
      while (k < l.size() && (bare_key_char(l[k]) || l[k] == '.')) ++k;
      std::size_t e = l.find_first_not_of(" \t", k);
      if (k > 0 && e != std::string::npos && l[e] == '=') key = l.substr(0, k);
    }
    pos = end + 1;
    ++n;
  }
  if (key.empty()) return {};
  return table.empty() ? key : table + "." + key;
}

}  // namespace

ConfigTable ConfigTable::parse_string(std::string_view text, std::string source_name,
                                      const std::vector<Override>& overrides) {
  auto file = std::make_shared<std::string>(std::move(source_name));
  auto copy = std::make_shared<std::string>(text);
  std::shared_ptr<toml::table> doc;
  try {
    doc = std::make_shared<toml::table>(toml::parse(*copy, *file));
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    const std::string key = key_on_line(*copy, b.line);
    throw ConfigError(*file + ":" + std::to_string(b.line) + ":" + std::to_string(b.column) + ": " +
                      (key.empty() ? "" : "key '" + key + "': ") + "malformed TOML: " + std::string(e.description()));
  }
  for (const Override& o : overrides) apply_override(*doc, o);
  const toml::table* t = doc.get();
  return ConfigTable(doc, t, "", file, copy, std::make_shared<ResolvedConfig>(),
                     std::make_shared<const std::vector<Override>>(overrides));
}

ConfigTable ConfigTable::parse_file(const std::string& path, const std::vector<Override>& overrides) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open the file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_string(ss.str(), path, overrides);
}

std::string ConfigTable::full_key(std::string_view key) const {
  return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
}

std::string ConfigTable::location(const toml::node* n) const {
  // A value an override set: name the override, it has no line in the file.
  auto from_override = [&](const toml::node* m) { return m && m->source().path && *m->source().path != *file_; };
  if (from_override(n)) return *n->source().path;
  if (!n && from_override(table_)) return *table_->source().path;
  if (n && n->source().begin.line > 0) return *file_ + ":" + std::to_string(n->source().begin.line);
  if (table_ && table_->source().begin.line > 0) return *file_ + ":" + std::to_string(table_->source().begin.line);
  return *file_;
}

const toml::node* ConfigTable::node(std::string_view key) const { return table_ ? table_->get(key) : nullptr; }

void ConfigTable::fail(std::string_view key, std::string_view problem) const {
  throw ConfigError(location(node(key)) + ": key '" + full_key(key) + "': " + std::string(problem));
}

// The deepest node of a relative key path ("a.b[2][0].c") present under t, or nullptr when even the first
// component is absent. Malformed paths stop the walk where they stop making sense.
static const toml::node* deepest_node(const toml::table* t, std::string_view key) {
  const toml::node* found = nullptr;
  const toml::node* cur = t;
  std::size_t i = 0;
  while (cur && i < key.size()) {
    if (key[i] == '.' && ++i == key.size()) break;
    if (key[i] == '[') {
      const std::size_t close = key.find(']', i);
      if (close == std::string_view::npos) break;
      const toml::array* a = cur->as_array();
      std::size_t index = 0;
      bool digits = close > i + 1;
      for (std::size_t k = i + 1; k < close; ++k) {
        if (key[k] < '0' || key[k] > '9') digits = false;
        index = 10 * index + static_cast<std::size_t>(key[k] - '0');
      }
      if (!a || !digits || index >= a->size()) break;
      cur = a->get(index);
      i = close + 1;
    } else {
      const std::size_t end = std::min(key.find_first_of(".[", i), key.size());
      const toml::table* tt = cur->as_table();
      if (!tt || end == i) break;
      cur = tt->get(key.substr(i, end - i));
      i = end;
    }
    if (cur) found = cur;
  }
  return found;
}

void ConfigTable::rethrow(const InputError& e) const {
  throw ConfigError(location(deepest_node(table_, e.key())) + ": key '" + full_key(e.key()) + "': " + e.problem());
}

void ConfigTable::mark(std::string_view key, const std::string& value) {
  (*used_)[std::string(key)] = true;
  resolved_->values[full_key(key)] = value;
}

bool ConfigTable::has(std::string_view key) const { return node(key) != nullptr; }

std::vector<std::string> ConfigTable::keys() const {
  std::vector<std::string> out;
  if (!table_) return out;
  for (const auto& [k, v] : *table_) out.emplace_back(k.str());
  return out;
}

static std::string type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a number";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::array: return "an array";
    case toml::node_type::table: return "a table";
    default: return "a date/time";
  }
}

static std::optional<double> as_number(const toml::node& n) {
  if (auto v = n.value_exact<double>()) return *v;
  if (auto v = n.value_exact<int64_t>()) return static_cast<double>(*v);
  return std::nullopt;
}

namespace {
thread_local KeyCatalogue* recording = nullptr;

// "profile[0].segments[2].end" -> "profile[].segments[].end"
std::string generic_key(const std::string& key) {
  std::string out;
  for (std::size_t i = 0; i < key.size(); ++i) {
    out += key[i];
    if (key[i] == '[') {
      while (i + 1 < key.size() && key[i + 1] != ']') ++i;
    }
  }
  return out;
}

std::string range_text(const Range& r) {
  const std::string d = r.describe();
  return d == "finite" ? "" : d;
}

std::string numbers_text(const std::vector<double>& v) {
  std::string t = "[";
  for (std::size_t i = 0; i < v.size(); ++i) t += (i ? ", " : "") + num(v[i], 12);
  return t + "]";
}

std::string strings_text(const std::vector<std::string>& v) {
  std::string t = "[";
  for (std::size_t i = 0; i < v.size(); ++i) t += (i ? ", " : "") + ("\"" + v[i] + "\"");
  return t + "]";
}

std::string choices_text(const std::vector<std::string>& c) {
  std::string s;
  for (std::size_t i = 0; i < c.size(); ++i) s += (i ? " | " : "") + c[i];
  return s;
}
}  // namespace

KeyCatalogue::Recording::Recording(KeyCatalogue& catalogue) : previous_(recording) { recording = &catalogue; }
KeyCatalogue::Recording::~Recording() { recording = previous_; }
KeyCatalogue::Paused::Paused() : previous_(recording) { recording = nullptr; }
KeyCatalogue::Paused::~Paused() { recording = previous_; }
KeyCatalogue* KeyCatalogue::active() { return recording; }

void KeyCatalogue::add(KeyDeclaration d) {
  auto it = std::lower_bound(keys_.begin(), keys_.end(), d.key,
                             [](const KeyDeclaration& a, const std::string& k) { return a.key < k; });
  if (it != keys_.end() && it->key == d.key) {
    if (it->default_value != d.default_value) it->default_value = "(varies)";
    return;
  }
  keys_.insert(it, std::move(d));
}

std::string KeyCatalogue::text() const {
  std::string out;
  for (const auto& k : keys_) {
    out += k.key + "  " + k.type + "  " + k.default_value;
    if (!k.range.empty()) out += "  (" + k.range + ")";
    out += "  " + k.doc + "\n";
  }
  return out;
}

std::string KeyCatalogue::markdown() const {
  auto cell = [](std::string s) {
    std::string o;
    for (char c : s) o += c == '|' ? std::string("\\|") : std::string(1, c);
    return o;
  };
  std::string out = "| key | type | default | accepts | description |\n|---|---|---|---|---|\n";
  for (const auto& k : keys_)
    out += "| `" + k.key + "` | " + k.type + " | `" + cell(k.default_value) + "` | " + cell(k.range) + " | " +
           cell(k.doc) + " |\n";
  return out;
}

void ConfigTable::declare(std::string_view key, const char* type, const std::string& def, const std::string& range,
                          std::string_view doc) const {
  recording->add({generic_key(full_key(key)), type, def, range, std::string(doc)});
}

std::optional<double> ConfigTable::optional_number(std::string_view key, std::string_view doc, Range range) {
  if (recording) declare(key, "number", "(none)", range_text(range), doc);
  return read_number(key, range);
}

std::optional<double> ConfigTable::read_number(std::string_view key, Range range) {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  auto v = as_number(*n);
  if (!v) fail(key, "must be a number, got " + type_name(*n));
  if (!range.contains(*v)) fail(key, range.problem(*v));
  mark(key, num(*v, 12));
  return v;
}

double ConfigTable::get_number(std::string_view key, double def, std::string_view doc, Range range) {
  if (recording) declare(key, "number", num(def, 12), range_text(range), doc);
  auto v = read_number(key, range);
  if (v) return *v;
  mark(key, num(def, 12));
  return def;
}

double ConfigTable::require_number(std::string_view key, std::string_view doc, Range range) {
  if (recording) declare(key, "number", "(required)", range_text(range), doc);
  auto v = read_number(key, range);
  if (!v) fail(key, std::string("missing (") + std::string(doc) + ")");
  return *v;
}

long ConfigTable::get_int(std::string_view key, long def, std::string_view doc, Range range) {
  // A 32-bit integer's own bounds are no range worth listing.
  if (recording) {
    const bool int32 = range.lo <= -2147483648.0 && range.hi >= 2147483647.0;
    declare(key, "integer", std::to_string(def), int32 ? "" : range_text(range), doc);
  }
  const toml::node* n = node(key);
  if (!n) {
    mark(key, std::to_string(def));
    return def;
  }
  auto v = n->value_exact<int64_t>();
  if (!v) fail(key, "must be an integer, got " + type_name(*n));
  if (!range.contains(static_cast<double>(*v)))
    fail(key, "must be an integer " + range.describe() + ", got " + std::to_string(*v));
  mark(key, std::to_string(*v));
  return static_cast<long>(*v);
}

bool ConfigTable::get_bool(std::string_view key, bool def, std::string_view doc) {
  if (recording) declare(key, "boolean", def ? "true" : "false", "", doc);
  const toml::node* n = node(key);
  if (!n) {
    mark(key, def ? "true" : "false");
    return def;
  }
  auto v = n->value_exact<bool>();
  if (!v) fail(key, "must be true or false, got " + type_name(*n));
  mark(key, *v ? "true" : "false");
  return *v;
}

static std::string choice_list(const std::vector<std::string>& c) {
  std::string s;
  for (std::size_t i = 0; i < c.size(); ++i) s += (i ? ", " : "") + ("'" + c[i] + "'");
  return s;
}

std::string ConfigTable::get_string(std::string_view key, std::string def, std::string_view doc,
                                    const std::vector<std::string>& choices) {
  if (recording) declare(key, "string", "\"" + def + "\"", choices_text(choices), doc);
  return read_string(key, def, choices);
}

std::string ConfigTable::read_string(std::string_view key, const std::string& def,
                                     const std::vector<std::string>& choices) {
  const toml::node* n = node(key);
  std::string v = def;
  if (n) {
    auto s = n->value_exact<std::string>();
    if (!s) fail(key, "must be a string, got " + type_name(*n));
    v = *s;
    if (!choices.empty() && std::find(choices.begin(), choices.end(), v) == choices.end())
      fail(key, "'" + v + "' is not one of " + choice_list(choices));
  }
  mark(key, "\"" + v + "\"");
  return v;
}

std::string ConfigTable::require_string(std::string_view key, std::string_view doc,
                                        const std::vector<std::string>& choices) {
  if (recording) declare(key, "string", "(required)", choices_text(choices), doc);
  if (!node(key)) fail(key, std::string("missing (") + std::string(doc) + ")");
  return read_string(key, "", choices);
}

std::vector<double> ConfigTable::get_numbers(std::string_view key, std::vector<double> def, std::string_view doc,
                                             Range range) {
  if (recording) declare(key, "numbers", numbers_text(def), range_text(range), doc);
  const toml::node* n = node(key);
  std::vector<double> out = def;
  if (n) {
    const toml::array* a = n->as_array();
    if (!a) fail(key, "must be an array of numbers, got " + type_name(*n));
    out.clear();
    for (std::size_t i = 0; i < a->size(); ++i) {
      auto v = as_number((*a)[i]);
      std::string k = std::string(key) + "[" + std::to_string(i) + "]";
      if (!v) fail(key, "element " + std::to_string(i) + " must be a number, got " + type_name((*a)[i]));
      if (!range.contains(*v)) fail(key, "element " + std::to_string(i) + " " + range.problem(*v));
      out.push_back(*v);
    }
  }
  std::string text = "[";
  for (std::size_t i = 0; i < out.size(); ++i) text += (i ? ", " : "") + num(out[i], 12);
  mark(key, text + "]");
  return out;
}

std::vector<std::string> ConfigTable::get_strings(std::string_view key, std::vector<std::string> def,
                                                  std::string_view doc) {
  if (recording) declare(key, "strings", strings_text(def), "", doc);
  const toml::node* n = node(key);
  std::vector<std::string> out = def;
  if (n) {
    const toml::array* a = n->as_array();
    if (!a) fail(key, "must be an array of strings, got " + type_name(*n));
    out.clear();
    for (std::size_t i = 0; i < a->size(); ++i) {
      auto v = (*a)[i].value_exact<std::string>();
      if (!v) fail(key, "element " + std::to_string(i) + " must be a string, got " + type_name((*a)[i]));
      out.push_back(*v);
    }
  }
  std::string text = "[";
  for (std::size_t i = 0; i < out.size(); ++i) text += (i ? ", " : "") + ("\"" + out[i] + "\"");
  mark(key, text + "]");
  return out;
}

std::optional<std::array<double, 2>> ConfigTable::optional_pair(std::string_view key, std::string_view doc,
                                                                Range range) {
  if (recording) declare(key, "pair", "(none)", range_text(range), doc);
  return read_pair(key, doc, range);
}

std::optional<std::array<double, 2>> ConfigTable::read_pair(std::string_view key, std::string_view doc, Range range) {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  const toml::array* a = n->as_array();
  if (!a || a->size() != 2) fail(key, "must be an array of two numbers (" + std::string(doc) + ")");
  std::array<double, 2> out{};
  for (std::size_t i = 0; i < 2; ++i) {
    auto v = as_number((*a)[i]);
    if (!v) fail(key, "element " + std::to_string(i) + " must be a number, got " + type_name((*a)[i]));
    if (!range.contains(*v))
      fail(key, "element " + std::to_string(i) + " " + range.problem(*v));
    out[i] = *v;
  }
  mark(key, "[" + num(out[0], 12) + ", " + num(out[1], 12) + "]");
  return out;
}

std::array<double, 2> ConfigTable::require_pair(std::string_view key, std::string_view doc, Range range) {
  if (recording) declare(key, "pair", "(required)", range_text(range), doc);
  auto v = read_pair(key, doc, range);
  if (!v) fail(key, "missing (" + std::string(doc) + ")");
  return *v;
}

std::optional<ConfigTable> ConfigTable::subtable(std::string_view key) {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  const toml::table* t = n->as_table();
  if (!t) fail(key, "must be a table, got " + type_name(*n));
  (*used_)[std::string(key)] = true;
  return ConfigTable(doc_, t, full_key(key), file_, text_, resolved_, overrides_);
}

ConfigTable ConfigTable::require_subtable(std::string_view key) {
  auto t = subtable(key);
  if (!t) fail(key, "missing table [" + full_key(key) + "]");
  return *t;
}

std::vector<ConfigTable> ConfigTable::array_of_tables(std::string_view key) {
  std::vector<ConfigTable> out;
  const toml::node* n = node(key);
  if (!n) return out;
  const toml::array* a = n->as_array();
  if (!a) fail(key, "must be an array of tables, got " + type_name(*n));
  (*used_)[std::string(key)] = true;
  for (std::size_t i = 0; i < a->size(); ++i) {
    const toml::table* t = (*a)[i].as_table();
    if (!t) fail(key, "element " + std::to_string(i) + " must be a table");
    out.push_back(ConfigTable(doc_, t, full_key(key) + "[" + std::to_string(i) + "]", file_, text_, resolved_, overrides_));
  }
  return out;
}

namespace {
// Levenshtein distance (insertions, deletions, substitutions), for "did you mean".
std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}
}  // namespace

void ConfigTable::finish() const {
  if (!table_) return;
  for (const auto& [k, v] : *table_) {
    const std::string key(k.str());
    if (used_->count(key)) continue;
    // The nearest declared key of this table, if it is near enough to be the one meant.
    std::string best;
    std::size_t best_d = std::max<std::size_t>(2, key.size() / 3) + 1;
    for (const auto& [declared, read] : *used_) {
      (void)read;
      const std::size_t d = edit_distance(key, declared);
      if (d < best_d) best_d = d, best = declared;
    }
    throw ConfigError(location(&v) + ": key '" + full_key(key) + "': unknown key" +
                      (best.empty() ? std::string() : " (did you mean '" + full_key(best) + "'?)"));
  }
}

std::string hash_hex(std::string_view bytes) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

}  // namespace diaphragm
