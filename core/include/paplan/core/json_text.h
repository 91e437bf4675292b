// JSON text to a document, with the input limits and errors that name the place (SPEC §9).
//
// The parser half of reading input: the getters that check each field are json_reader.h. The
// parser keeps what strict JSON cannot hold (NaN, Infinity, -Infinity, literals beyond double
// range) as marker strings, so that the getter that reads one names its field
// (JsonTypeName), and it names the place of a duplicate key or of nesting deeper than
// limits::kMaxJsonDepth.
#pragma once

#include <cstddef>
#include <functional>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "paplan/core/status.h"

namespace paplan::core {

// An input error that names its field ("camera.fx: expected a number, got string"): thrown by the
// getters of json_reader.h and by an ElementSink, and turned into a Status at the API's edge.
struct FieldError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Parses JSON text. NaN, Infinity and -Infinity literals (as Python's json writes them), and
// number literals beyond double range (1e400), are accepted by the parser and then rejected by
// the getters with the field's name. A duplicate key is an error naming it ("planner.seed:
// duplicate key (path)"), and so is nesting deeper than limits::kMaxJsonDepth.
Expected<nlohmann::json> ParseJsonText(const std::string& text, const std::string& source);
// Reads and parses a file of at most limits::kMaxJsonBytes (checked before reading, and while
// reading a stream of unknown size such as a pipe); source errors name the path.
Expected<nlohmann::json> ReadJsonFile(const std::string& path);
// The same, handing each element of the top-level array `streamed_key` to `sink` as soon as it
// is parsed instead of keeping it: that array stays empty in the document, so a long array
// costs no more memory than one element. The sink may throw FieldError.
using ElementSink = std::function<void(std::size_t index, const nlohmann::json& element)>;
Expected<nlohmann::json> ReadJsonFile(const std::string& path, const char* streamed_key, const ElementSink* sink);

// What a parsed value is, for an error message: its JSON type, or the literal a marker stands for
// ("NaN", "Infinity", "-Infinity", "1e400 (out of double range)").
std::string JsonTypeName(const nlohmann::json& j);

}  // namespace paplan::core
