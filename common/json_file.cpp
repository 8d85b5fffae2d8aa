#include "common/json_file.hpp"

#include "common/error.hpp"

#include <algorithm>
#include <cctype>
#include <set>
#include <vector>

namespace diaphragm {

namespace {

int line_at(const std::string& text, std::size_t byte) {
  const std::size_t at = std::min(byte, text.size());
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n'));
}

// The dotted path of the member whose value starts at or covers `byte` ("dynamic_model.Kf"), found by a
// scan of the text (strings skipped): the keys of the open objects, then the last key read.
std::string path_at(const std::string& text, std::size_t byte) {
  std::vector<std::string> open;  // key of each open object/array ("" for the root and array elements)
  std::string last;
  bool after_colon = false;
  for (std::size_t i = 0; i < text.size() && i < byte; ++i) {
    const char c = text[i];
    if (c == '"') {
      std::string str;
      for (++i; i < text.size() && text[i] != '"'; ++i) {
        if (text[i] == '\\' && i + 1 < text.size()) ++i;
        str += text[i];
      }
      std::size_t j = i + 1;
      while (j < text.size() && std::isspace(static_cast<unsigned char>(text[j]))) ++j;
      if (j < text.size() && text[j] == ':') last = str;
      continue;
    }
    if (c == ':') after_colon = true;
    if (c == '{' || c == '[') open.push_back(after_colon ? last : ""), last.clear();
    if ((c == '}' || c == ']') && !open.empty()) open.pop_back(), last.clear();
    if (c == ',') last.clear(), after_colon = false;
    if (c == '{' || c == '[') after_colon = false;
  }
  std::string path;
  for (const auto& k : open)
    if (!k.empty()) path += (path.empty() ? "" : ".") + k;
  if (!last.empty()) path += (path.empty() ? "" : ".") + last;
  return path;
}

// nlohmann's message without its "[json.exception.parse_error.101] " prefix.
std::string clean(const char* what) {
  std::string s = what;
  const auto close = s.find("] ");
  if (s.rfind("[json.exception.", 0) == 0 && close != std::string::npos) s = s.substr(close + 2);
  return s;
}

}  // namespace

nlohmann::json parse_json_strict(const std::string& text, const std::string& source) {
  // Duplicate keys: the parser reports every key before its value; one set of keys per open object.
  std::vector<std::set<std::string>> open;
  std::string duplicate;
  auto callback = [&](int depth, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
    (void)depth;
    using E = nlohmann::json::parse_event_t;
    if (event == E::object_start) open.emplace_back();
    if (event == E::object_end && !open.empty()) open.pop_back();
    if (event == E::key && !open.empty() && duplicate.empty() && !open.back().insert(parsed.get<std::string>()).second)
      duplicate = parsed.get<std::string>();
    return true;
  };
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text, callback);
  } catch (const nlohmann::json::parse_error& e) {
    throw ConfigError(source + ":" + std::to_string(line_at(text, e.byte)) + ": malformed JSON: " + clean(e.what()));
  } catch (const nlohmann::json::out_of_range& e) {
    // "number overflow parsing '1e999'": find the literal for its line.
    std::string msg = clean(e.what());
    int line = 0;
    std::string key;
    const auto a = msg.find('\''), b = msg.rfind('\'');
    if (a != std::string::npos && b > a) {
      const auto at = text.find(msg.substr(a + 1, b - a - 1));
      if (at != std::string::npos) line = line_at(text, at), key = path_at(text, at);
    }
    throw ConfigError(source + (line ? ":" + std::to_string(line) : "") + ": " + (key.empty() ? "" : "key '" + key + "': ") +
                      msg + ": the number is beyond the range of a double");
  }
  if (!duplicate.empty()) {
    const auto at = text.find("\"" + duplicate + "\"", text.find("\"" + duplicate + "\"") + 1);
    const std::string key = at != std::string::npos ? path_at(text, at + duplicate.size() + 3) : duplicate;
    throw ConfigError(source + (at != std::string::npos ? ":" + std::to_string(line_at(text, at)) : "") + ": key '" +
                      (key.empty() ? duplicate : key) + "': given twice in one object (which one is meant?)");
  }
  return j;
}

}  // namespace diaphragm
