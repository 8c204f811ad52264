#include <gtest/gtest.h>

#include <cmath>

#include "hourglass/analysis/json.hpp"
#include "hourglass/core/error.hpp"

using hourglass::analysis::Json;

TEST(Json, RoundTripPreservesNumbersAndOrder) {
  Json doc = Json::object();
  doc.set("geometry", "cylinder");
  doc.set("particle_radius", 0.015625);
  doc.set("dt", 1.0 / 3.0 * 1e-6);
  doc.set("n", 21400);
  doc.set("profile", std::vector<double>{1.5, std::nan(""), -2e-300});
  Json inner = Json::object();
  inner.set("ok", true);
  inner.set("text", "line\n\"quoted\"");
  doc.set("inner", inner);
  const Json back = Json::parse(doc.dump());
  EXPECT_EQ(back.members().front().first, "geometry");
  EXPECT_EQ(back.at("geometry").string(), "cylinder");
  EXPECT_EQ(back.at("dt").number(), 1.0 / 3.0 * 1e-6);
  EXPECT_EQ(back.at("n").number(), 21400.0);
  const auto p = back.at("profile").numbers();
  EXPECT_TRUE(std::isnan(p[1]));
  EXPECT_EQ(p[2], -2e-300);
  EXPECT_EQ(back.at("inner").at("text").string(), "line\n\"quoted\"");
  EXPECT_TRUE(back.at("inner").at("ok").boolean());
  EXPECT_EQ(Json::parse(doc.dump(-1)).dump(), back.dump());
}

TEST(Json, ErrorsNameFileAndLine) {
  try {
    Json::parse("{\n\"a\": 1,\n\"b\" 2}", "run_info.json");
    FAIL();
  } catch (const hourglass::IoError& e) {
    EXPECT_NE(std::string(e.what()).find("run_info.json: line 3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Json::parse("[1, 2"), hourglass::IoError);
  EXPECT_THROW(Json::parse("{} x"), hourglass::IoError);
  EXPECT_THROW(Json::parse("{}").at("missing"), hourglass::Error);
}
