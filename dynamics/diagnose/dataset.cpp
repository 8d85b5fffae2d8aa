#include "dynamics/diagnose/dataset.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "common/error.hpp"
#include "common/format.hpp"

namespace diaphragm::diagnose {

namespace {

namespace fs = std::filesystem;

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t\r") - a + 1);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) out.push_back(trim(cell));
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}

// A column the model can compare with: its name in the dataset and the factor to the solver's unit.
struct Known {
  std::string signal;  // "t_s", "U_V", "x2_mm", ...
  double factor = 1;
};

// "x2_um" -> {"x2_mm", 1e-3}; none for a quantity the model does not predict.
bool known_column(const std::string& name, Known& k) {
  const auto u = name.find('_');
  const std::string base = name.substr(0, u), unit = name.substr(u + 1);
  static const std::map<std::string, std::pair<std::string, std::map<std::string, double>>> table = {
      {"t", {"t_s", {{"s", 1}, {"ms", 1e-3}}}},
      {"U", {"U_V", {{"V", 1}, {"mV", 1e-3}}}},
      {"I", {"I_A", {{"A", 1}, {"mA", 1e-3}}}},
      {"x1", {"x1_mm", {{"mm", 1}, {"um", 1e-3}, {"m", 1e3}}}},
      {"x2", {"x2_mm", {{"mm", 1}, {"um", 1e-3}, {"m", 1e3}}}},
      {"F1", {"F1_N", {{"N", 1}}}},
      {"F2", {"F2_N", {{"N", 1}}}},
  };
  const auto q = table.find(base);
  if (q == table.end()) return false;
  const auto f = q->second.second.find(unit);
  if (f == q->second.second.end()) return false;
  k = {q->second.first, f->second};
  return true;
}

std::string node_text(const toml::node& n) {
  if (auto s = n.value_exact<std::string>()) return *s;
  if (auto d = n.value<double>()) return num(*d, 12);
  if (auto b = n.value_exact<bool>()) return *b ? "true" : "false";
  std::ostringstream o;
  n.visit([&](const auto& v) { o << v; });  // arrays and tables as TOML
  return o.str();
}

}  // namespace

const std::vector<std::string>& signal_names() {
  static const std::vector<std::string> n = {"x2_mm", "I_A", "x1_mm", "F1_N", "F2_N"};
  return n;
}

Experiment read_experiment_csv(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open the measured data (does the file exist?)");
  Experiment e;
  e.file = path;
  std::string line;
  int lineno = 0;
  std::vector<std::string> header;
  std::vector<Known> known;  // per column; signal empty when ignored
  std::vector<std::vector<double>*> target;
  std::size_t time_col = 0;
  long rows = 0;
  auto fail = [&](const std::string& problem) -> void {
    throw ConfigError(path + ":" + std::to_string(lineno) + ": " + problem);
  };
  while (std::getline(in, line)) {
    ++lineno;
    const std::string s = trim(line);
    if (header.empty()) {
      if (s.empty() || s[0] == '#') continue;
      header = split(s);
      std::set<std::string> seen;
      for (std::size_t c = 0; c < header.size(); ++c) {
        const std::string& h = header[c];
        const auto u = h.find('_');
        if (h.empty() || u == std::string::npos || u == 0 || u + 1 == h.size())
          fail("column " + std::to_string(c + 1) + " '" + h +
               "': the header names each column with its unit (t_s, U_V, x2_mm, I_A, x1_mm, F1_N, F2_N)");
        Known k;
        if (known_column(h, k)) {
          if (!seen.insert(k.signal).second) fail("column '" + h + "': " + k.signal + " is given twice");
          if (k.signal != h) e.notes.push_back("column " + h + " read as " + k.signal);
        } else {
          e.notes.push_back("column " + h + " ignored (not a quantity the model predicts)");
        }
        known.push_back(k);
      }
      for (const char* required : {"t_s", "U_V", "x2_mm"})
        if (!seen.count(required))
          fail(std::string("missing column '") + required +
               "' (required: t_s, U_V, x2_mm; optional: I_A, x1_mm, "
               "F1_N, F2_N)");
      for (const Known& k : known) {
        if (k.signal.empty())
          target.push_back(nullptr);
        else if (k.signal == "t_s")
          time_col = target.size(), target.push_back(&e.t);
        else if (k.signal == "U_V")
          target.push_back(&e.U);
        else
          target.push_back(&e.signals[k.signal]);
      }
      continue;
    }
    if (s.empty()) continue;
    const auto cells = split(s);
    ++rows;
    if (cells.size() != header.size())
      fail("data row " + std::to_string(rows) + ": expected " + std::to_string(header.size()) + " columns, got " +
           std::to_string(cells.size()));
    for (std::size_t c = 0; c < cells.size(); ++c) {
      if (!target[c]) continue;
      const std::string& t = cells[c];
      char* end = nullptr;
      const double v = std::strtod(t.c_str(), &end);
      if (t.empty() || end != t.c_str() + t.size() || !std::isfinite(v))
        fail("column '" + header[c] + "' (data row " + std::to_string(rows) + "): not a finite number: '" + t + "'");
      target[c]->push_back(v * known[c].factor);
    }
    if (e.t.size() >= 2 && !(e.t.back() > e.t[e.t.size() - 2]))
      fail("column '" + header[time_col] + "' (data row " + std::to_string(rows) + "): time must increase, got " +
           num(e.t.back(), 12) + " after " + num(e.t[e.t.size() - 2], 12));
  }
  if (header.empty()) throw ConfigError(path + ": empty: expected a header row (t_s,U_V,x2_mm,...) and data rows");
  if (e.t.size() < 8) throw ConfigError(path + ": " + std::to_string(e.t.size()) + " data rows; at least 8 needed");
  return e;
}

namespace {

// A folder of `diaphragm dynamics` output (no dataset.toml): its time_<f>Hz.csv files as sine experiments at f.
void read_dynamics_output(const fs::path& root, const fs::path& toml_path, Dataset& d) {
  const std::regex pattern("time_([0-9.eE+-]+)Hz\\.csv");
  std::vector<std::pair<double, fs::path>> files;
  for (const auto& f : fs::directory_iterator(root)) {
    std::smatch m;
    const std::string name = f.path().filename().string();
    if (std::regex_match(name, m, pattern)) files.emplace_back(std::strtod(m[1].str().c_str(), nullptr), f.path());
  }
  if (files.empty())
    throw ConfigError(toml_path.string() +
                      ": cannot open (a dataset folder holds dataset.toml, or the "
                      "time_<f>Hz.csv files of `diaphragm dynamics`)");
  std::sort(files.begin(), files.end());
  d.name = root.filename().string();
  d.notes.push_back("no dataset.toml: read " + std::to_string(files.size()) +
                    " time_<f>Hz.csv files of `diaphragm dynamics` as sine experiments");
  for (const auto& [f, path] : files) {
    Experiment e = read_experiment_csv(path.string());
    e.id = path.stem().string();
    e.kind = "dynamic";
    e.frequency_hz = f;
    d.experiments.push_back(std::move(e));
  }
}

// dataset.toml parsed; a syntax error named by its line.
toml::table parse_dataset_toml(const std::string& src) {
  toml::table t;
  try {
    t = toml::parse_file(src);
  } catch (const toml::parse_error& e) {
    throw ConfigError(src + ":" + std::to_string(e.source().begin.line) +
                      ": malformed TOML: " + std::string(e.description()));
  }
  return t;
}

// A parsed dataset.toml read into a Dataset: its name, the uncertainties, the other keys as notes, the
// experiments (their CSV files relative to the dataset's folder).
class DatasetToml {
 public:
  DatasetToml(const fs::path& root, const std::string& src, Dataset& d) : root_(root), src_(src), d_(d) {}

  void read(const toml::table& t) {
    read_name(t);
    read_uncertainty(t);
    keep_other_keys(t);
    read_experiments(t);
  }

 private:
  // "dataset.toml:LINE" of a node, or the file alone when the node has no position.
  std::string where(const toml::node* n) const {
    return n && n->source().begin.line > 0 ? src_ + ":" + std::to_string(n->source().begin.line) : src_;
  }
  void read_name(const toml::table& t);
  void read_uncertainty(const toml::table& t);
  void keep_other_keys(const toml::table& t);
  void read_experiments(const toml::table& t);
  void read_experiment(const toml::node& node, const std::string& key, std::set<std::string>& ids);

  const fs::path& root_;
  const std::string& src_;
  Dataset& d_;
};

// The dataset's name: the file's, else the folder's.
void DatasetToml::read_name(const toml::table& t) {
  if (auto n = t.get("name")) {
    auto s = n->value_exact<std::string>();
    if (!s) throw ConfigError(where(n) + ": key 'name': must be a string");
    d_.name = *s;
  } else {
    d_.name = root_.filename().string();
    d_.notes.push_back("dataset.toml has no name; using the folder's");
  }
}

// The [uncertainty] table: NAME = "5%" or "x3", a bare number as a fraction.
void DatasetToml::read_uncertainty(const toml::table& t) {
  if (const toml::node* n = t.get("uncertainty")) {
    const toml::table* u = n->as_table();
    if (!u) throw ConfigError(where(n) + ": key 'uncertainty': must be a table of NAME = \"5%\" or \"x3\"");
    for (auto&& [k, v] : *u) {
      std::string text;
      if (auto s = v.value_exact<std::string>())
        text = *s;
      else if (auto d = v.value<double>())
        text = num(*d * 100, 12) + "%";  // a bare number is a fraction
      else
        throw ConfigError(where(&v) + ": key 'uncertainty." + std::string(k.str()) + "': must be \"5%\" or \"x3\"");
      d_.uncertainty.push_back({std::string(k.str()), text, where(&v)});
    }
  }
}

// Keys the workflow does not read, kept as notes.
void DatasetToml::keep_other_keys(const toml::table& t) {
  for (auto&& [k, v] : t)
    if (k.str() != "name" && k.str() != "experiment" && k.str() != "uncertainty")
      d_.notes.push_back("dataset.toml: key '" + std::string(k.str()) + "' kept as " + node_text(v));
}

// The [[experiment]] tables, each id once; at least one dynamic experiment.
void DatasetToml::read_experiments(const toml::table& t) {
  const toml::array* exps = t.get_as<toml::array>("experiment");
  if (!exps || exps->empty())
    throw ConfigError(src_ +
                      ": key 'experiment': missing: one [[experiment]] table per experiment (id, kind, "
                      "file, frequency_hz)");
  std::set<std::string> ids;
  for (std::size_t i = 0; i < exps->size(); ++i)
    read_experiment((*exps)[i], "experiment[" + std::to_string(i + 1) + "]", ids);
  if (d_.experiments.empty()) throw ConfigError(src_ + ": no dynamic experiment to diagnose");
}

// One [[experiment]] table (`key` in messages): a dynamic one's CSV file read, another kind skipped with a note.
void DatasetToml::read_experiment(const toml::node& node, const std::string& key, std::set<std::string>& ids) {
  const toml::table* x = node.as_table();
  if (!x) throw ConfigError(where(&node) + ": key '" + key + "': must be a table");
  auto text = [&](const char* k, bool required) -> std::string {
    const toml::node* n = x->get(k);
    if (!n) {
      if (required) throw ConfigError(where(x) + ": key '" + key + "." + k + "': missing");
      return "";
    }
    auto s = n->value_exact<std::string>();
    if (!s) throw ConfigError(where(n) + ": key '" + key + "." + k + "': must be a string");
    return *s;
  };
  Experiment e;
  const std::string id = text("id", true), kind = text("kind", true), file = text("file", true);
  if (!ids.insert(id).second) throw ConfigError(where(x->get("id")) + ": key '" + key + ".id': '" + id + "' repeats");
  if (kind != "dynamic") {
    d_.notes.push_back("experiment " + id + ": kind '" + kind + "' skipped (only dynamic experiments are diagnosed)");
    return;
  }
  const fs::path path = root_ / file;
  if (!fs::exists(path))
    throw ConfigError(where(x->get("file")) + ": key '" + key + ".file': '" + file + "' does not exist (" +
                      path.string() + ")");
  e = read_experiment_csv(path.string());
  e.id = id;
  e.kind = kind;
  if (const toml::node* n = x->get("frequency_hz")) {
    auto f = n->value<double>();
    if (!f || !(*f > 0) || !std::isfinite(*f))
      throw ConfigError(where(n) + ": key '" + key + ".frequency_hz': must be a number > 0 (Hz)");
    e.frequency_hz = *f;
  }
  for (auto&& [k, v] : *x)
    if (k.str() != "id" && k.str() != "kind" && k.str() != "file" && k.str() != "frequency_hz")
      e.extra.emplace_back(std::string(k.str()), node_text(v));
  d_.experiments.push_back(std::move(e));
}

}  // namespace

Dataset read_dataset(const std::string& dir) {
  Dataset d;
  d.dir = dir;
  const fs::path root(dir);
  if (!fs::is_directory(root)) throw ConfigError(dir + ": not a folder (the dataset folder holds dataset.toml)");
  const fs::path toml_path = root / "dataset.toml";
  if (!fs::exists(toml_path)) {
    read_dynamics_output(root, toml_path, d);
    return d;
  }
  const std::string src = toml_path.string();
  const toml::table t = parse_dataset_toml(src);
  DatasetToml(root, src, d).read(t);
  return d;
}

}  // namespace diaphragm::diagnose
