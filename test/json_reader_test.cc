// Tests of core/json_reader.cc: each getter's checks, and that every error is one line naming
// its field.
#include "paplan/core/json_reader.h"

#include <gtest/gtest.h>

#include <string>

#include "paplan/core/json_text.h"

namespace paplan::core {
namespace {

nlohmann::json Parse(const std::string& text) {
  auto j = ParseJsonText(text, "test");
  EXPECT_TRUE(j.ok()) << j.status().message();
  return j.ok() ? *j : nlohmann::json();
}

// The FieldError message of `body`, or "" when it does not throw.
template <typename F>
std::string ErrorOf(F&& body) {
  try {
    body();
  } catch (const FieldError& e) {
    return e.what();
  }
  return "";
}

TEST(JsonReader, KeepsNaNInsideStringsAsText) {
  const auto j = ParseJsonText(R"({"name": "NaN Infinity", "x": NaN})", "t");
  ASSERT_TRUE(j.ok());
  EXPECT_EQ((*j)["name"], "NaN Infinity");
  const JsonObject o(*j, "root");
  try {
    (void)o.Number("x");
    FAIL() << "NaN accepted";
  } catch (const FieldError& e) {
    EXPECT_EQ(std::string(e.what()), "root.x: expected a number, got NaN");
  }
}

TEST(JsonReader, NumbersBeyondDoubleRangeNameTheirField) {
  const auto j = ParseJsonText(R"({"x": 1e400, "y": -2.5E+999, "z": 1e-400, "s": "1e400"})", "t");
  ASSERT_TRUE(j.ok()) << j.status().message();
  const JsonObject o(*j, "root");
  try {
    (void)o.Number("x");
    FAIL() << "1e400 accepted";
  } catch (const FieldError& e) {
    EXPECT_EQ(std::string(e.what()), "root.x: expected a number, got 1e400 (out of double range)");
  }
  EXPECT_THROW((void)o.Number("y"), FieldError);
  EXPECT_EQ(o.Number("z"), 0.0);  // underflow is not an error: it is 0 within double precision
  EXPECT_EQ((*j)["s"], "1e400");
}

TEST(JsonReader, EveryGetterNamesTheFieldAndWhatItGot) {
  const nlohmann::json j = Parse(R"({"n": "1", "i": 2.5, "big": 300, "neg": -1, "b": 1, "s": 3, "v": [1, 2],
                                     "w": [1, 2, 1e9], "o": 4, "a": {}})");
  const JsonObject o(j, "cam");
  EXPECT_EQ(ErrorOf([&] { (void)o.Number("n"); }), "cam.n: expected a number, got string");
  EXPECT_EQ(ErrorOf([&] { (void)o.Number("missing"); }), "cam.missing: missing required field");
  EXPECT_EQ(ErrorOf([&] { (void)o.Integer("i", 0, 0, 10); }), "cam.i: expected an integer, got number");
  EXPECT_EQ(ErrorOf([&] { (void)o.Integer("big", 0, 0, 255); }), "cam.big: must be in [0, 255], got 300");
  EXPECT_EQ(ErrorOf([&] { (void)o.Integer("neg", 0, 0, 255); }), "cam.neg: must be in [0, 255], got -1");
  EXPECT_EQ(ErrorOf([&] { (void)o.Bool("b", false); }), "cam.b: expected true or false, got number");
  EXPECT_EQ(ErrorOf([&] { (void)o.String("s", ""); }), "cam.s: expected a string, got number");
  EXPECT_EQ(ErrorOf([&] { (void)o.Vector3("v"); }), "cam.v: expected an array of 3 numbers, got 2 elements");
  EXPECT_EQ(ErrorOf([&] { (void)o.Vector3("w", 1e6); }), "cam.w[2]: must be in [-1e+06, 1e+06], got 1e+09");
  EXPECT_EQ(ErrorOf([&] { (void)o.Object("o"); }), "cam.o: expected an object, got number");
  EXPECT_EQ(ErrorOf([&] { (void)o.Array("a"); }), "cam.a: expected an array, got object");
  EXPECT_EQ(ErrorOf([&] { (void)o.PositiveNumber("neg", 1.0); }), "cam.neg: must be > 0, got -1");
  // Defaults apply only when the field is absent.
  EXPECT_EQ(o.Number("absent", 7.0), 7.0);
  EXPECT_EQ(o.Integer("absent", 3, 0, 10), 3);
  EXPECT_EQ(o.Integer("big", 0, 0, 1000), 300);
}

TEST(JsonReader, UnknownFieldsAreErrorsNamingThemAndNestedPathsAreDotted) {
  const nlohmann::json j = Parse(R"({"planner": {"v_max": 2, "v_mx": 3}})");
  const JsonObject top(j, "");
  const JsonObject planner = top.Object("planner");
  EXPECT_EQ(planner.path(), "planner");
  EXPECT_EQ(ErrorOf([&] { planner.RejectUnknown({"v_max"}); }), "planner.v_mx: unknown field");
  EXPECT_EQ(ErrorOf([&] { planner.RejectUnknown({"v_max", "v_mx"}); }), "");
  EXPECT_EQ(ErrorOf([&] { (void)JsonObject(j["planner"]["v_max"], "planner.v_max"); }),
            "planner.v_max: expected an object, got number");
  EXPECT_EQ(ErrorOf([&] { (void)JsonObject(nlohmann::json::array(), ""); }), "(top level): expected an object, got array");
}

TEST(JsonReader, CatchFieldErrorsTurnsTheThrowIntoOneStatusLine) {
  const auto bad = CatchFieldErrors<int>([]() -> int { throw FieldError("x.y: no"); });
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().message(), "x.y: no");
  const auto good = CatchFieldErrors<int>([] { return 4; });
  ASSERT_TRUE(good.ok());
  EXPECT_EQ(*good, 4);
}

}  // namespace
}  // namespace paplan::core
