#pragma once
// Strict JSON reading for input files: a syntax error, a number out of range (1e999) or a key given twice in
// one object is a ConfigError "SOURCE:LINE: ..." naming what is wrong (nlohmann's parser alone would throw its
// own exception text for the first two and silently keep the last value for the third).
#include <nlohmann/json.hpp>

#include <string>

namespace diaphragm {

nlohmann::json parse_json_strict(const std::string& text, const std::string& source);

}  // namespace diaphragm
