#pragma once
// Schema-checked access to TOML configuration files (toml++).
//
// Every parameter is declared where it is read, with a default, a valid range and a one-line description
// (as deal.II's ParameterHandler does), so that:
//   - a wrong type, an out-of-range value or a missing required key is one clear line naming file, line, key;
//   - finish() rejects keys that nobody read (typos), naming them;
//   - the resolved configuration (defaults included) can be echoed for provenance.
#include "common/error.hpp"

#include <toml++/toml.h>

#include <array>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>


namespace diaphragm {

// The values a key accepts. Safe by construction: NaN never passes, and +-infinity passes only a range that
// says allow_infinite, whatever its bounds (an unbounded range means "any finite number").
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false, hi_open = false;
  bool allow_infinite = false;
  static Range positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false}; }
  static Range non_negative() { return {0.0, std::numeric_limits<double>::infinity(), false, false}; }
  static Range closed(double a, double b) { return {a, b, false, false}; }
  static Range open(double a, double b) { return {a, b, true, true}; }
  bool contains(double x) const;
  std::string describe() const;  // e.g. "> 0", "in [0, 1]"
  // Why x is not contained: "must be a finite number, got inf", "must be > 0, got -1".
  std::string problem(double x) const;
};

// A value set from outside the file (`--set key=value` on the command line, or a study varying a named
// parameter): `key` is a dotted path with optional array indices ("rd.wall_thickness", "cd.mesh.size",
// "profile[0].segments[2].end"); `value` is a TOML value ("0.7", "true", "[1, 2]", "\"odt\""; a bare word
// such as odt is taken as a string). It is applied to the parsed document before anything is read, so it is
// checked exactly like the file: an unknown key, a wrong type or a value out of range is an error naming it.
struct Override {
  std::string key, value;
  std::string text() const { return key + "=" + value; }  // as the user would write it after --set
};
// "key=value" -> Override; throws ConfigError "--set ARG: ..." when there is no '=' or no key.
Override parse_override(std::string_view arg);
// A numeric override with every digit kept (%.17g), so that it reproduces the double exactly.
Override numeric_override(std::string key, double value);

// The resolved parameters of a run: dotted key -> value as text, defaults included. Shared by all tables
// of one file.
struct ResolvedConfig {
  std::map<std::string, std::string> values;
  std::string to_toml() const;  // flat "key = value" listing
};

// Every key the readers declare as they read it (ConfigTable's getters), for `diaphragm config-keys`: the
// reference of docs/configuration.md is generated from these declarations, so it cannot go stale. Off unless
// a KeyCatalogue::Recording lives on the calling thread.
struct KeyDeclaration {
  std::string key;            // dotted, array elements as [] ("profile[].segments[].end")
  std::string type;           // number, integer, boolean, string, numbers, strings, pair
  std::string default_value;  // as TOML; "(required)" or "(none)" where there is no default
  std::string range;          // the accepted values: a range, the choices, or ""
  std::string doc;            // the reader's description (with the unit)
};

class KeyCatalogue {
 public:
  // While alive, the calling thread's ConfigTable getters add their declarations to `catalogue`.
  class Recording {
   public:
    explicit Recording(KeyCatalogue& catalogue);
    ~Recording();
    Recording(const Recording&) = delete;
    Recording& operator=(const Recording&) = delete;

   private:
    KeyCatalogue* previous_;
  };
  // While alive, nothing is recorded on the calling thread (a built-in table read as data, not configuration).
  class Paused {
   public:
    Paused();
    ~Paused();
    Paused(const Paused&) = delete;
    Paused& operator=(const Paused&) = delete;

   private:
    KeyCatalogue* previous_;
  };
  static KeyCatalogue* active();
  // A key declared again keeps its first declaration (readers run in a fixed order: deterministic), but a
  // default that differs between declarations (one computed from other values) is shown as "(varies)".
  void add(KeyDeclaration d);
  const std::vector<KeyDeclaration>& keys() const { return keys_; }  // sorted by key
  std::string text() const;      // one key per line: key  type  default  range  description
  std::string markdown() const;  // a table

 private:
  std::vector<KeyDeclaration> keys_;
};

class ConfigTable {
 public:
  // Parse a TOML file, then apply the overrides in order; malformed TOML throws ConfigError
  // "FILE:LINE:COL: malformed TOML: ...", a bad override "--set KEY=VALUE: ...". Errors about a value an
  // override set name the override ("--set rd.wall_thickness=abc: key 'rd.wall_thickness': must be ...").
  static ConfigTable parse_file(const std::string& path, const std::vector<Override>& overrides = {});
  static ConfigTable parse_string(std::string_view text, std::string source_name,
                                  const std::vector<Override>& overrides = {});

  ConfigTable(const ConfigTable&) = default;
  ConfigTable& operator=(const ConfigTable&) = default;
  ~ConfigTable();

  double get_number(std::string_view key, double def, std::string_view doc, Range range = {});
  double require_number(std::string_view key, std::string_view doc, Range range = {});
  std::optional<double> optional_number(std::string_view key, std::string_view doc, Range range = {});
  long get_int(std::string_view key, long def, std::string_view doc, Range range = {});
  bool get_bool(std::string_view key, bool def, std::string_view doc);
  // `choices` empty means any string.
  std::string get_string(std::string_view key, std::string def, std::string_view doc,
                         const std::vector<std::string>& choices = {});
  std::string require_string(std::string_view key, std::string_view doc, const std::vector<std::string>& choices = {});
  std::vector<double> get_numbers(std::string_view key, std::vector<double> def, std::string_view doc,
                                  Range range = {});
  std::vector<std::string> get_strings(std::string_view key, std::vector<std::string> def, std::string_view doc);
  // A pair of numbers written as a two-element array, e.g. a point `start = [r, z]`; each element checked
  // against `range`.
  std::optional<std::array<double, 2>> optional_pair(std::string_view key, std::string_view doc, Range range = {});
  std::array<double, 2> require_pair(std::string_view key, std::string_view doc, Range range = {});

  bool has(std::string_view key) const;
  std::vector<std::string> keys() const;  // in file order
  std::optional<ConfigTable> subtable(std::string_view key);
  ConfigTable require_subtable(std::string_view key);
  // `[[key]]` tables or an array of inline tables `key = [{...}, {...}]` (both are arrays of tables in TOML);
  // element i has the path "key[i]". Empty when the key is absent.
  std::vector<ConfigTable> array_of_tables(std::string_view key);

  // Throw ConfigError naming this file, the key's line (or the table's) and the problem.
  [[noreturn]] void fail(std::string_view key, std::string_view problem) const;
  // Rethrow an InputError from a physics module, whose key is relative to this table. The key may be a path
  // ("segments[2].radius"): the line is that of the deepest part of it present in the file (the radius, else
  // the segment's table, else the array), or the table's when none is.
  [[noreturn]] void rethrow(const InputError& e) const;
  // Reject every key of this table (not of its subtables) that was never read.
  void finish() const;

  std::string path() const { return path_; }            // dotted path of this table ("" for the root)
  const std::string& file() const { return *file_; }
  std::string full_key(std::string_view key) const;
  std::shared_ptr<ResolvedConfig> resolved() const { return resolved_; }
  std::string source_text() const { return *text_; }   // the file's bytes (for the input hash)
  const std::vector<Override>& overrides() const { return *overrides_; }  // as applied, in order

 private:
  ConfigTable(std::shared_ptr<void> doc, const toml::table* t, std::string path, std::shared_ptr<std::string> file,
              std::shared_ptr<std::string> text, std::shared_ptr<ResolvedConfig> resolved,
              std::shared_ptr<const std::vector<Override>> overrides);
  const toml::node* node(std::string_view key) const;
  void mark(std::string_view key, const std::string& value);
  // Records the key's declaration into the recording catalogue (callers check that one is alive first: the
  // texts are built only then).
  void declare(std::string_view key, const char* type, const std::string& def, const std::string& range,
               std::string_view doc) const;
  std::optional<double> read_number(std::string_view key, Range range);
  std::string read_string(std::string_view key, const std::string& def, const std::vector<std::string>& choices);
  std::optional<std::array<double, 2>> read_pair(std::string_view key, std::string_view doc, Range range);
  std::string location(const toml::node* n) const;

  std::shared_ptr<void> doc_;  // keeps the parsed document alive
  const toml::table* table_;
  std::string path_;
  std::shared_ptr<std::string> file_, text_;
  std::shared_ptr<ResolvedConfig> resolved_;
  std::shared_ptr<const std::vector<Override>> overrides_;
  std::shared_ptr<std::map<std::string, bool>> used_;  // keys of this table read so far
};

// FNV-1a 64-bit hash of a byte string as 16 hex digits (input hashes for provenance).
std::string hash_hex(std::string_view bytes);

}  // namespace diaphragm
