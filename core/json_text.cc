#include "paplan/core/json_text.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <unordered_set>
#include <vector>

#include "paplan/core/limits.h"

namespace paplan::core {

namespace {


// Markers as decoded strings, and as they are written into the JSON text (escaped U+0001).
constexpr const char* kNan = "\x01paplan:NaN";
constexpr const char* kInf = "\x01paplan:Infinity";
constexpr const char* kNegInf = "\x01paplan:-Infinity";
constexpr const char* kNanText = "\"\\u0001paplan:NaN\"";
constexpr const char* kInfText = "\"\\u0001paplan:Infinity\"";
constexpr const char* kNegInfText = "\"\\u0001paplan:-Infinity\"";
// A number literal beyond double range (e.g. 1e400) becomes this marker followed by its text,
// so that the getter that reads it names its field instead of the parser failing on it.
constexpr const char* kOverflow = "\x01paplan:overflow:";
constexpr const char* kOverflowText = "\"\\u0001paplan:overflow:";

bool IsDigit(char c) { return c >= '0' && c <= '9'; }

// The length of the JSON number literal at in[i] (0 if there is none).
std::size_t NumberLength(const std::string& in, std::size_t i) {
  std::size_t k = i;
  if (k < in.size() && in[k] == '-') ++k;
  const std::size_t digits = k;
  while (k < in.size() && IsDigit(in[k])) ++k;
  if (k == digits) return 0;
  if (k < in.size() && in[k] == '.') {
    ++k;
    while (k < in.size() && IsDigit(in[k])) ++k;
  }
  if (k < in.size() && (in[k] == 'e' || in[k] == 'E')) {
    std::size_t e = k + 1;
    if (e < in.size() && (in[e] == '+' || in[e] == '-')) ++e;
    const std::size_t exp_digits = e;
    while (e < in.size() && IsDigit(in[e])) ++e;
    if (e > exp_digits) k = e;
  }
  return k - i;
}

// Replaces bare NaN / Infinity / -Infinity tokens (outside strings), and number literals beyond
// double range, by marker strings.
std::string MarkNonFinite(const std::string& in) {
  std::string out;
  out.reserve(in.size());
  bool in_str = false;
  for (std::size_t i = 0; i < in.size(); ++i) {
    const char c = in[i];
    if (in_str) {
      out += c;
      if (c == '\\' && i + 1 < in.size()) out += in[++i];
      else if (c == '"') in_str = false;
      continue;
    }
    if (c == '"') {
      in_str = true;
      out += c;
      continue;
    }
    auto match = [&](const char* tok) { return in.compare(i, std::char_traits<char>::length(tok), tok) == 0; };
    if (match("NaN")) {
      out += kNanText;
      i += 2;
    } else if (match("-Infinity")) {
      out += kNegInfText;
      i += 8;
    } else if (match("Infinity")) {
      out += kInfText;
      i += 7;
    } else if (const std::size_t n = (c == '-' || IsDigit(c)) ? NumberLength(in, i) : 0; n > 0) {
      const std::string token = in.substr(i, n);
      const double v = std::strtod(token.c_str(), nullptr);
      if (std::isinf(v)) {
        out += kOverflowText;
        out += token;
        out += '"';
      } else {
        out += token;
      }
      i += n - 1;
    } else {
      out += c;
    }
  }
  return out;
}

// Follows the parser through the document to name the place of a duplicate key, and bounds
// the nesting depth.
class KeyTracker {
 public:
  KeyTracker(const char* streamed_key, const ElementSink* sink) : streamed_key_(streamed_key), sink_(sink) {}

  bool operator()(int depth, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
    using E = nlohmann::json::parse_event_t;
    switch (event) {
      case E::object_start:
      case E::array_start:
        if (depth >= limits::kMaxJsonDepth)
          throw FieldError(Path() + ": nesting deeper than " + std::to_string(limits::kMaxJsonDepth) + " levels");
        frames_.push_back(Frame{event == E::array_start, 0, {}, {}});
        break;
      case E::key: {
        Frame& f = frames_.back();
        const std::string& key = parsed.get_ref<const std::string&>();
        if (!f.keys.insert(key).second) {
          f.key = key;
          throw FieldError(Path() + ": duplicate key");
        }
        f.key = key;
        break;
      }
      case E::object_end:
      case E::array_end:
        frames_.pop_back();
        return Complete(parsed);
      case E::value:
        return Complete(parsed);
    }
    return true;
  }

 private:
  struct Frame {
    bool array;
    std::size_t index;
    std::string key;
    std::unordered_set<std::string> keys;
  };

  // A value is complete: an element of the streamed array goes to the sink and is dropped from
  // the document (the callback's false).
  bool Complete(const nlohmann::json& parsed) {
    if (frames_.empty() || !frames_.back().array) return true;
    const bool streamed = sink_ != nullptr && frames_.size() == 2 && !frames_[0].array && frames_[0].key == streamed_key_;
    if (streamed) (*sink_)(frames_.back().index, parsed);
    ++frames_.back().index;
    return !streamed;
  }

  std::string Path() const {
    std::string p;
    for (const Frame& f : frames_) {
      if (f.array) {
        p += "[" + std::to_string(f.index) + "]";
      } else if (!f.key.empty() || !f.keys.empty()) {
        if (!p.empty()) p += ".";
        p += f.key;
      }
    }
    return p.empty() ? "(top level)" : p;
  }

  const char* streamed_key_;
  const ElementSink* sink_;
  std::vector<Frame> frames_;
};

Expected<nlohmann::json> Parse(std::string text, const std::string& source, const char* streamed_key,
                               const ElementSink* sink) {
  if (text.size() > limits::kMaxJsonBytes)
    return Status::InvalidArgument(source + ": larger than the limit of " + std::to_string(limits::kMaxJsonBytes) +
                                   " bytes");
  try {
    std::string marked = MarkNonFinite(text);
    std::string().swap(text);  // one copy of the text at a time
    KeyTracker tracker(streamed_key, sink);
    return nlohmann::json::parse(marked, std::ref(tracker));
  } catch (const FieldError& e) {
    return Status::InvalidArgument(std::string(e.what()) + " (" + source + ")");
  } catch (const nlohmann::json::exception& e) {
    std::string what = e.what();
    // "[json.exception.parse_error.101] parse error at line 1, column 2: ..." → drop the tag.
    const auto pos = what.find("] ");
    if (pos != std::string::npos) what = what.substr(pos + 2);
    return Status::InvalidArgument(source + ": invalid JSON: " + what);
  }
}

}  // namespace

std::string JsonTypeName(const nlohmann::json& j) {
  if (j.is_string()) {
    const auto& s = j.get_ref<const std::string&>();
    if (s == kNan) return "NaN";
    if (s == kInf) return "Infinity";
    if (s == kNegInf) return "-Infinity";
    if (s.rfind(kOverflow, 0) == 0)
      return s.substr(std::char_traits<char>::length(kOverflow)) + " (out of double range)";
  }
  return j.type_name();
}

Expected<nlohmann::json> ParseJsonText(const std::string& text, const std::string& source) {
  return Parse(text, source, nullptr, nullptr);
}

Expected<nlohmann::json> ReadJsonFile(const std::string& path) { return ReadJsonFile(path, "", nullptr); }

Expected<nlohmann::json> ReadJsonFile(const std::string& path, const char* streamed_key, const ElementSink* sink) {
  // The size is checked before anything is read; a stream without one (a pipe, /dev/zero) is
  // read in blocks and given up as soon as it passes the limit.
  const std::string too_large = path + ": larger than the limit of " + std::to_string(limits::kMaxJsonBytes) + " bytes";
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return Status::InvalidArgument(path + ": is a directory, not a file");
  if (std::filesystem::is_regular_file(path, ec)) {
    const std::uintmax_t size = std::filesystem::file_size(path, ec);
    if (!ec && size > limits::kMaxJsonBytes) return Status::InvalidArgument(too_large);
  }
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return Status::NotFound(path + ": cannot open file");
  std::string text;
  std::vector<char> block(1 << 20);
  bool failed = false, too_big = false;
  for (;;) {
    const ssize_t n = ::read(fd, block.data(), block.size());
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) failed = true;
    if (n <= 0) break;
    if (text.size() + static_cast<std::size_t>(n) > limits::kMaxJsonBytes) {
      too_big = true;
      break;
    }
    text.append(block.data(), static_cast<std::size_t>(n));
  }
  ::close(fd);
  if (too_big) return Status::InvalidArgument(too_large);
  if (failed) return Status::InvalidArgument(path + ": cannot read file");
  return Parse(std::move(text), path, streamed_key, sink);
}

}  // namespace paplan::core
