// Tests of core/json_text.cc: the parser's errors and limits, the non-finite markers, and the
// streamed array of ReadJsonFile.
#include "paplan/core/json_text.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

namespace paplan::core {
namespace {

// A file in the test's temporary directory holding `text`; removed with the object.
class TempFile {
 public:
  explicit TempFile(const std::string& text)
      : path_((std::filesystem::temp_directory_path() /
               ("paplan_json_text_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
                ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".json"))
                  .string()) {
    std::ofstream(path_) << text;
  }
  ~TempFile() { std::remove(path_.c_str()); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

TEST(JsonText, ReportsInvalidJsonWithItsPosition) {
  const auto j = ParseJsonText("{\"a\": 1,\n \"b\": }", "scene.json");
  ASSERT_FALSE(j.ok());
  EXPECT_EQ(j.status().message().rfind("scene.json: invalid JSON", 0), 0u) << j.status().message();
  EXPECT_NE(j.status().message().find("line 2"), std::string::npos) << j.status().message();
}

TEST(JsonText, DuplicateKeysAreErrorsNamingTheKey) {
  auto j = ParseJsonText(R"({"planner": {"seed": 1, "k_perc": 2, "seed": 3}})", "frame.json");
  ASSERT_FALSE(j.ok());
  EXPECT_EQ(j.status().message(), "planner.seed: duplicate key (frame.json)");
  j = ParseJsonText(R"({"candidates": [{"T": 1}, {"T": 1, "pf": [0, 0, 0], "T": 2}]})", "s.json");
  ASSERT_FALSE(j.ok());
  EXPECT_EQ(j.status().message(), "candidates[1].T: duplicate key (s.json)");
  j = ParseJsonText(R"({"a": 1, "a": 1})", "s.json");
  ASSERT_FALSE(j.ok());
  EXPECT_EQ(j.status().message(), "a: duplicate key (s.json)");
  // The same key in different objects is fine.
  EXPECT_TRUE(ParseJsonText(R"({"a": {"x": 1}, "b": {"x": 2}, "c": [{"x": 1}, {"x": 2}]})", "t").ok());
}

TEST(JsonText, NestingIsBounded) {
  const auto j = ParseJsonText(std::string(1000, '[') + std::string(1000, ']'), "deep.json");
  ASSERT_FALSE(j.ok());
  EXPECT_NE(j.status().message().find("nesting deeper than"), std::string::npos) << j.status().message();
}

TEST(JsonText, FilesBeyondTheSizeLimitAreRejectedWhileReading) {
  const auto j = ReadJsonFile("/dev/zero");
  ASSERT_FALSE(j.ok());
  EXPECT_EQ(j.status().message().rfind("/dev/zero: larger than the limit", 0), 0u) << j.status().message();
  const auto d = ReadJsonFile("/tmp");
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.status().message().rfind("/tmp:", 0), 0u) << d.status().message();
}

TEST(JsonText, TheNamedTopLevelArrayGoesToTheSinkElementByElementAndStaysEmpty) {
  const TempFile f(R"({"goal": [1, 2, 3], "candidates": [{"T": 1}, {"T": 2}, {"T": 3}],
                      "other": {"candidates": [{"T": 9}]}})");
  std::vector<std::pair<std::size_t, double>> seen;
  const ElementSink sink = [&](std::size_t i, const nlohmann::json& e) { seen.emplace_back(i, e.at("T").get<double>()); };
  const auto doc = ReadJsonFile(f.path(), "candidates", &sink);
  ASSERT_TRUE(doc.ok()) << doc.status().message();
  ASSERT_EQ(seen.size(), 3u);
  for (std::size_t i = 0; i < seen.size(); ++i) {
    EXPECT_EQ(seen[i].first, i);
    EXPECT_EQ(seen[i].second, static_cast<double>(i + 1));
  }
  EXPECT_TRUE((*doc)["candidates"].is_array());
  EXPECT_TRUE((*doc)["candidates"].empty());
  // Only the top level's array is streamed; the rest of the document is kept as it is.
  EXPECT_EQ((*doc)["other"]["candidates"].size(), 1u);
  EXPECT_EQ((*doc)["goal"].size(), 3u);
  // Without a sink the same file keeps its array.
  const auto whole = ReadJsonFile(f.path());
  ASSERT_TRUE(whole.ok());
  EXPECT_EQ((*whole)["candidates"].size(), 3u);
}

TEST(JsonText, AnErrorOfTheSinkNamesItsFieldAndTheFile) {
  const TempFile f(R"({"candidates": [{"T": 1}, {"T": -1}, {"T": 3}]})");
  int calls = 0;
  const ElementSink sink = [&](std::size_t i, const nlohmann::json& e) {
    ++calls;
    if (e.at("T").get<double>() < 0) throw FieldError("candidates[" + std::to_string(i) + "].T: must be > 0");
  };
  const auto doc = ReadJsonFile(f.path(), "candidates", &sink);
  ASSERT_FALSE(doc.ok());
  EXPECT_EQ(doc.status().message(), "candidates[1].T: must be > 0 (" + f.path() + ")");
  EXPECT_EQ(calls, 2);  // parsing stops at the error
}

TEST(JsonText, NonFiniteLiteralsBecomeMarkersThatNameWhatTheyWere) {
  const auto j = ParseJsonText(R"({"a": NaN, "b": Infinity, "c": -Infinity, "d": 1e400, "e": "x", "f": 2})", "t");
  ASSERT_TRUE(j.ok()) << j.status().message();
  EXPECT_EQ(JsonTypeName((*j)["a"]), "NaN");
  EXPECT_EQ(JsonTypeName((*j)["b"]), "Infinity");
  EXPECT_EQ(JsonTypeName((*j)["c"]), "-Infinity");
  EXPECT_EQ(JsonTypeName((*j)["d"]), "1e400 (out of double range)");
  EXPECT_EQ(JsonTypeName((*j)["e"]), "string");
  EXPECT_EQ(JsonTypeName((*j)["f"]), "number");
  EXPECT_FALSE((*j)["a"].is_number());  // a getter that wants a number refuses it
}

TEST(JsonText, MissingFilesAndDirectoriesAreErrorsNamingThePath) {
  const auto missing = ReadJsonFile("/nonexistent/paplan.json");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().message(), "/nonexistent/paplan.json: cannot open file");
  const auto dir = ReadJsonFile(std::filesystem::temp_directory_path().string());
  ASSERT_FALSE(dir.ok());
  EXPECT_NE(dir.status().message().find("is a directory"), std::string::npos) << dir.status().message();
}

}  // namespace
}  // namespace paplan::core
