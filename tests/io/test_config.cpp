#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <map>
#include <string>

#include "hourglass/core/error.hpp"
#include "hourglass/io/config.hpp"

using namespace hourglass;

namespace {
std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Config, ReadsValuesAndDefaults) {
  auto file = ConfigFile::parse("a = 2\n[contact]\nkn = 1e8\nmodel = 'hooke'\n", "t.toml");
  auto root = file.root();
  EXPECT_EQ(root.integer("a", 0, 0, 10), 2);
  auto contact = root.section("contact");
  EXPECT_DOUBLE_EQ(contact.number("kn", 1.0, Range::positive(), "N/m"), 1e8);
  EXPECT_DOUBLE_EQ(contact.number("kt", 5.0, Range::positive(), "N/m"), 5.0);
  EXPECT_EQ(contact.string("model", "", {"hooke", "hertz"}), "hooke");
  EXPECT_NO_THROW(file.reject_unknown_keys());
}

TEST(Config, UnknownKeyNamesKeyAndLine) {
  auto file = ConfigFile::parse("[contact]\nkn = 1e8\nknn = 3\n", "t.toml");
  file.root().section("contact").number("kn", 1.0, Range::positive(), "N/m");
  const auto msg = message_of([&] { file.reject_unknown_keys(); });
  EXPECT_NE(msg.find("unknown key 'contact.knn'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("line 3"), std::string::npos) << msg;
}

TEST(Config, OutOfRangeAndWrongType) {
  auto file = ConfigFile::parse("kn = -1.0\nname = 3\n", "t.toml");
  auto msg = message_of([&] { file.root().number("kn", 1.0, Range::positive(), "N/m"); });
  EXPECT_NE(msg.find("'kn' (line 1) = -1 is out of range: allowed (0, inf) N/m"), std::string::npos) << msg;
  msg = message_of([&] { file.root().string("name", ""); });
  EXPECT_NE(msg.find("must be a string"), std::string::npos) << msg;
}

TEST(Config, SyntaxErrorHasLine) {
  const auto msg = message_of([] { ConfigFile::parse("a = 1\nb = = 2\n", "bad.toml"); });
  EXPECT_NE(msg.find("bad.toml:2:"), std::string::npos) << msg;
}

TEST(Config, ArraysOfTablesAreCheckedForUnknownKeys) {
  auto file = ConfigFile::parse("[[wall]]\ntype='plane'\n[[wall]]\ntype='cylinder'\nradius=1\n", "t.toml");
  auto walls = file.root().section_list("wall");
  ASSERT_EQ(walls.size(), 2u);
  walls[0].string("type", "");
  walls[1].string("type", "");
  const auto msg = message_of([&] { file.reject_unknown_keys(); });
  EXPECT_NE(msg.find("'wall[1].radius'"), std::string::npos) << msg;
}

// Issue 22: the canonical values behind `analyze`'s comparison of two runs' decks.
TEST(Config, ValuesAreCanonicalForComparison) {
  const auto a = hourglass::ConfigFile::parse("seed = 2\n[run]\ngravity = 9.810\nname = \"x\"\nlist = [1, 2.5]\n"
                                              "[[walls]]\nkind = \"plane\"\n[[walls]]\nz = 1e-3\n", "a.toml").values();
  const std::map<std::string, std::string> expected = {{"seed", "2"},         {"run.gravity", "9.81"},
                                                       {"run.name", "\"x\""}, {"run.list", "[1, 2.5]"},
                                                       {"walls[0].kind", "\"plane\""}, {"walls[1].z", "0.001"}};
  EXPECT_EQ(a, expected);
  // 2 and 2.0 are one number; 0.1 + 0.2 is not 0.3.
  EXPECT_EQ(hourglass::ConfigFile::parse("seed = 2.0", "b").values().at("seed"), "2");
  EXPECT_NE(hourglass::ConfigFile::parse("x = 0.30000000000000004", "c").values().at("x"),
            hourglass::ConfigFile::parse("x = 0.3", "d").values().at("x"));
}

// Issue 22: inf and nan parse as TOML numbers but are never a valid setting.
TEST(Config, NonFiniteNumbersAreRejectedWhateverTheRange) {
  auto file = ConfigFile::parse("g = inf\nh = -inf\nk = nan\nlist = [1.0, inf]\n", "t.toml");
  const auto root = file.root();
  for (const char* key : {"g", "h", "k"}) {
    const auto msg = message_of([&] { root.number(key, 1.0, Range::any(), "m/s^2"); });
    EXPECT_NE(msg.find(std::string("'") + key + "' (line"), std::string::npos) << msg;
    EXPECT_NE(msg.find("is not a finite number"), std::string::npos) << msg;
  }
  const auto msg = message_of([&] { root.number_list("list", {}, Range::any(), "m"); });
  EXPECT_NE(msg.find("element 1 = inf is not a finite number"), std::string::npos) << msg;
}

// The effective config: every key read, defaults included, numbers in one canonical form.
TEST(Config, EffectiveValuesHoldDefaultsAndCanonicalNumbers) {
  auto a = ConfigFile::parse("[c]\nkn = 1e6\nname = 'x'\n", "a.toml");
  auto b = ConfigFile::parse("[c]\nkn = 1000000\nname = \"x\"\non = false\n", "b.toml");
  for (auto* f : {&a, &b}) {
    const auto c = f->root().section("c");
    c.number("kn", 1.0, Range::positive(), "N/m");
    c.number("kt", 0.25, Range::positive(), "N/m");
    c.string("name", "");
    c.boolean("on", false);
    c.integer("n", 7, 0, 10);
  }
  EXPECT_EQ(a.effective(), b.effective());
  EXPECT_EQ(a.effective().at("c.kn"), "1000000");
  EXPECT_EQ(a.effective().at("c.kt"), "0.25");
  EXPECT_EQ(a.effective().at("c.name"), "\"x\"");
  EXPECT_EQ(a.effective().at("c.on"), "false");
  EXPECT_EQ(a.effective().at("c.n"), "7");
  auto c = ConfigFile::parse("[c]\nkn = 2e6\n", "c.toml");
  c.root().section("c").number("kn", 1.0, Range::positive(), "N/m");
  EXPECT_NE(c.effective().at("c.kn"), a.effective().at("c.kn"));
}

// Messages about a line that came from elsewhere (a --set) name where it came from.
TEST(Config, LineLabelsReplaceLineNumbersInMessages) {
  auto file = ConfigFile::parse("# header\n[c]\nkn = -1\nknn = 2\n", "user.toml", {"", "line 1", "--set c.kn=-1", "line 7"});
  auto msg = message_of([&] { file.root().section("c").number("kn", 1.0, Range::positive(), "N/m"); });
  EXPECT_NE(msg.find("user.toml: key 'c.kn' (--set c.kn=-1) = -1 is out of range"), std::string::npos) << msg;
  msg = message_of([&] { file.reject_unknown_keys(); });
  EXPECT_NE(msg.find("unknown key 'c.knn' (line 7)"), std::string::npos) << msg;
  msg = message_of([] { ConfigFile::parse("[c]\nkn = = 1\n", "user.toml", {"line 1", "--set c.kn==1"}); });
  EXPECT_NE(msg.find("syntax error (--set c.kn==1)"), std::string::npos) << msg;
}

TEST(Config, ADirectoryIsNotAConfigFile) {
  try {
    (void)ConfigFile::load(std::filesystem::temp_directory_path().string());
    FAIL() << "a directory was loaded as a config";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("is a directory"), std::string::npos) << e.what();
  }
}

// Lengths in grain diameters: "<number> d" once the file knows d, recorded in metres; anything else
// is an error naming the key and the form.
TEST(Config, LengthsInGrainDiameters) {
  auto file = ConfigFile::parse("[silo]\nr = \"12 d\"\nh = 0.5\nw = \"1.5d\"\nbad = \"3 dm\"\nneg = \"-1 d\"\n"
                                "empty = \" d\"\n",
                                "t.toml");
  const ConfigSection silo = file.root().section("silo");
  EXPECT_NE(message_of([&] { silo.length("r", 0.0, Range::positive()); }).find("not known here"), std::string::npos);
  file.set_grain_diameter(0.004);
  EXPECT_EQ(silo.length("r", 0.0, Range::positive()), 12 * 0.004);
  EXPECT_EQ(silo.required_length("h", Range::positive()), 0.5);  // metres as before
  EXPECT_EQ(silo.length("w", 0.0, Range::positive()), 1.5 * 0.004);
  EXPECT_EQ(silo.length("absent", 0.25, Range::positive()), 0.25);
  const std::string bad = message_of([&] { silo.length("bad", 0.0, Range::positive()); });
  EXPECT_NE(bad.find("'silo.bad'"), std::string::npos) << bad;
  EXPECT_NE(bad.find("\"12 d\""), std::string::npos) << bad;  // the form, with an example
  EXPECT_NE(bad.find("d = 2 r_p = 0.004 m"), std::string::npos) << bad;
  EXPECT_NE(message_of([&] { silo.length("empty", 0.0, Range::positive()); }).find("'silo.empty'"), std::string::npos);
  const std::string neg = message_of([&] { silo.length("neg", 0.0, Range::positive()); });
  EXPECT_NE(neg.find("(= -0.004 m) is out of range"), std::string::npos) << neg;
  EXPECT_NE(message_of([&] { silo.required_length("missing", Range::positive()); }).find("\"<number> d\""),
            std::string::npos);
  EXPECT_EQ(std::stod(file.effective().at("silo.r")), 12 * 0.004);  // recorded in metres
}
