// Tests for case files (sprung/case_file.h).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include "expect_error.h"
#include "sprung/case_file.h"
#include "sprung/errors.h"
#include "sprung/constants.h"

namespace sprung {
namespace {

using test::ErrorOf;
using test::Contains;

using sprung::kPi;

// Line numbers matter: the tests below name them.
constexpr const char* kCase = R"(# A small case file
title = "household compressor"
gravity = "[0, 0, -9.81] m/s^2"

[block]
mass = "3.8 kg"
cg = ["8 mm", "0 mm", "-45 mm"]
inertia = "[[0.011, 0, 0.0005], [0, 0.013, 0], [0.0005, 0, 0.01]] kg m^2"

[spring_law.axial]
stiffness = "6 N/mm"
damping = "2 N s/m"
kind = "linear"

[[spring]]
point = "[60, 55, -85] mm"
axis = [0, 0, 1]
installed_compression = "0 mm"

[[spring]]
point = "[-60, 55, -85] mm"
axis = [0, 0, 1]
installed_compression = "1.5 mm"

[motor]
sync_speed = "3000 rpm"
line_frequency = "50 Hz"
pole_pairs = 1
enabled = true
slip_ratio = 0.05
ramp = 5
)";



// Reads the whole case the way a model builder would.
void ReadAll(const CaseFile& f) {
  const CaseNode root = f.Root();
  root.String("title");
  root.Vector3("gravity", "m/s^2");
  const CaseNode block = root.Table("block");
  block.Scalar("mass", "kg");
  block.Vector3("cg", "m");
  block.Matrix3("inertia", "kg m^2");
  const CaseNode axial = root.Table("spring_law").Table("axial");
  axial.Scalar("stiffness", "N/m");
  axial.Scalar("damping", "N s/m");
  axial.Choice("kind", {"linear", "exponential", "table"});
  for (const CaseNode& s : root.Tables("spring")) {
    s.Vector3("point", "m");
    s.Vector3("axis", "");
    s.Scalar("installed_compression", "m");
  }
  const CaseNode motor = root.Table("motor");
  motor.Scalar("sync_speed", "rad/s");
  motor.Scalar("line_frequency", "Hz");
  motor.Integer("pole_pairs", 1, 8);
  motor.Bool("enabled");
  motor.Scalar("slip_ratio", "");
  motor.Scalar("ramp", "1");
}

TEST(CaseFile, ReadsValuesInSi) {
  const CaseFile f = CaseFile::Parse(kCase, "case.toml");
  const CaseNode root = f.Root();
  EXPECT_EQ(root.String("title"), "household compressor");
  EXPECT_NEAR(root.Vector3("gravity", "m/s^2").z(), -9.81, 1e-15);
  const CaseNode block = root.Table("block");
  EXPECT_EQ(block.path(), "block");
  EXPECT_NEAR(block.Scalar("mass", "kg"), 3.8, 1e-15);
  const Eigen::Vector3d cg = block.Vector3("cg", "m");
  EXPECT_NEAR(cg.x(), 0.008, 1e-15);
  EXPECT_NEAR(cg.z(), -0.045, 1e-15);
  const Eigen::Matrix3d j = block.Matrix3("inertia", "kg m^2");
  EXPECT_NEAR(j(0, 2), 0.0005, 1e-18);
  EXPECT_NEAR(j(1, 1), 0.013, 1e-18);
  const CaseNode axial = root.Table("spring_law").Table("axial");
  EXPECT_EQ(axial.path(), "spring_law.axial");
  EXPECT_NEAR(axial.Scalar("stiffness", "N/m"), 6000.0, 1e-9);
  EXPECT_NEAR(axial.ScalarInRange("stiffness", "N/m", 0.0, 1e6), 6000.0, 1e-9);
  const auto springs = root.Tables("spring");
  ASSERT_EQ(springs.size(), 2u);
  EXPECT_EQ(springs[1].path(), "spring[1]");
  EXPECT_NEAR(springs[1].Vector3("point", "m").x(), -0.060, 1e-15);
  EXPECT_EQ(springs[0].Vector3("axis", "").z(), 1.0);  // plain TOML array, dimensionless
  EXPECT_NEAR(springs[1].Scalar("installed_compression", "m"), 0.0015, 1e-15);
  const CaseNode motor = root.Table("motor");
  EXPECT_NEAR(motor.Scalar("sync_speed", "rad/s"), 100 * kPi, 1e-12);
  EXPECT_EQ(motor.Integer("pole_pairs", 1, 8), 1);
  EXPECT_TRUE(motor.Bool("enabled"));
  EXPECT_NEAR(motor.Scalar("slip_ratio", ""), 0.05, 1e-15);
  EXPECT_EQ(motor.Scalar("ramp", "1"), 5.0);  // TOML integer for a dimensionless double
  // Defaults for absent keys.
  EXPECT_EQ(motor.Scalar("t_on", "s", 0.25), 0.25);
  EXPECT_EQ(motor.Integer("phases", 1, 3, 1), 1);
  EXPECT_FALSE(motor.Bool("reverse", false));
  EXPECT_EQ(motor.String("model", "kloss"), "kloss");
  EXPECT_EQ(motor.Choice("mode", {"a", "b"}, "b"), "b");
  EXPECT_FALSE(root.OptionalTable("gas").has_value());
  EXPECT_TRUE(root.Tables("stopper").empty());
  EXPECT_TRUE(root.Has("motor"));
  EXPECT_FALSE(root.Has("gas"));
  const auto keys = root.Keys();  // document order
  ASSERT_GE(keys.size(), 3u);
  EXPECT_EQ(keys[0], "title");
  EXPECT_EQ(keys[1], "gravity");
}

TEST(CaseFile, AllKeysUsedPassesWhenEverythingIsRead) {
  const CaseFile f = CaseFile::Parse(kCase, "case.toml");
  ReadAll(f);
  EXPECT_NO_THROW(f.Root().CheckAllKeysUsed());
}

TEST(CaseFile, UnknownKeyWithSuggestionAndLine) {
  std::string text = kCase;
  text.replace(text.find("stiffness = "), 9, "stifness");
  const CaseFile f = CaseFile::Parse(text, "case.toml");
  const CaseNode axial = f.Root().Table("spring_law").Table("axial");
  EXPECT_EQ(axial.Scalar("stiffness", "N/m", 1000.0), 1000.0);  // optional: default
  axial.Scalar("damping", "N s/m");
  axial.String("kind");
  const std::string e = ErrorOf([&] { axial.CheckAllKeysUsed(); });
  EXPECT_TRUE(Contains(e,
                       "case.toml:11: unknown key 'stifness' in [spring_law.axial]; did you "
                       "mean 'stiffness'?"))
      << e;
  // From the root, every unread table is reported, first by line.
  const std::string r = ErrorOf([&] { f.Root().CheckAllKeysUsed(); });
  EXPECT_TRUE(Contains(r, "case.toml:2: unknown key 'title' at the top level")) << r;
  EXPECT_TRUE(Contains(r, "more unknown keys")) << r;
}

TEST(CaseFile, UnknownKeyInArrayOfTables) {
  std::string text = kCase;
  text.replace(text.find("installed_compression = \"1.5 mm\""), 21, "instaled_compression");
  const CaseFile f = CaseFile::Parse(text, "case.toml");
  const std::string e = ErrorOf([&] {
    for (const CaseNode& s : f.Root().Tables("spring")) {
      s.Vector3("point", "m");
      s.Vector3("axis", "");
      s.Scalar("installed_compression", "m", 0.0);
    }
    f.Root().Table("spring_law");  // not recursed into: its keys are not checked here
    f.Root().Table("block");
    f.Root().Table("motor");
    f.Root().String("title");
    f.Root().Vector3("gravity", "m/s^2");
    f.Root().CheckAllKeysUsed();
  });
  EXPECT_TRUE(Contains(e, "unknown key 'block.mass'") || Contains(e, "unknown key")) << e;
  EXPECT_TRUE(Contains(e, "instaled_compression")) << e;
}

TEST(CaseFile, MissingKeyWrongUnitNumbersWithoutUnits) {
  const CaseFile f = CaseFile::Parse(kCase, "case.toml");
  const CaseNode axial = f.Root().Table("spring_law").Table("axial");
  const std::string missing = ErrorOf([&] { axial.Scalar("preload", "N"); });
  EXPECT_TRUE(Contains(missing, "case.toml:10: missing key 'preload' in [spring_law.axial]"))
      << missing;
  EXPECT_TRUE(Contains(missing, "expected a quantity in N")) << missing;

  const std::string unit = ErrorOf([&] { axial.Scalar("stiffness", "N"); });
  EXPECT_TRUE(Contains(unit,
                       "case.toml:11: spring_law.axial.stiffness = \"6 N/mm\": expected a "
                       "quantity in N (kg m s^-2), got '6 N/mm' (kg s^-2)"))
      << unit;

  const CaseFile g = CaseFile::Parse("[spring]\nk = 5000\nangle = 30\nfrac = 5\n", "g.toml");
  const CaseNode s = g.Root().Table("spring");
  const std::string bare = ErrorOf([&] { s.Scalar("k", "N/m"); });
  EXPECT_TRUE(Contains(bare, "g.toml:2: spring.k = 5000:")) << bare;
  EXPECT_TRUE(Contains(bare, "units are required: write k = \"5000 N/m\"")) << bare;
  EXPECT_THROW(s.Scalar("angle", "deg"), InputError);  // angles need a unit too
  EXPECT_THROW(s.Scalar("frac", "%"), InputError);
  EXPECT_EQ(s.Scalar("frac", ""), 5.0);
}

TEST(CaseFile, TypeAndRangeErrors) {
  const CaseFile f = CaseFile::Parse(
      "n = 2.0\nb = \"yes\"\ns = 3\nc = \"klos\"\nr = \"500 N/mm\"\nv = \"[1, 2] mm\"\n"
      "m = \"[[1, 0], [0, 1]] kg m^2\"\nq = \"5 mm\"\nx = nan\nlst = \"[1, 2, 3] mm\"\n",
      "t.toml");
  const CaseNode r = f.Root();
  EXPECT_TRUE(Contains(ErrorOf([&] { r.Integer("n", 0, 10); }),
                       "t.toml:1: n = 2.0: expected an "
                       "integer from 0 to 10"));
  EXPECT_TRUE(Contains(ErrorOf([&] { r.Bool("b"); }), "expected true or false"));
  EXPECT_TRUE(Contains(ErrorOf([&] { r.String("s"); }), "expected a string"));
  const std::string choice = ErrorOf([&] { r.Choice("c", {"kloss", "table"}); });
  EXPECT_TRUE(Contains(choice,
                       "t.toml:4: c = \"klos\": expected one of 'kloss', 'table'; did "
                       "you mean 'kloss'?"))
      << choice;
  const std::string range = ErrorOf([&] { r.ScalarInRange("r", "N/mm", 0.0, 100e3); });
  EXPECT_TRUE(Contains(range, "expected between 0 and 100 N/mm, got 500 N/mm")) << range;
  EXPECT_TRUE(Contains(ErrorOf([&] { r.ScalarInRange("r", "N/m", 1e6, INFINITY); }), "at least"));
  EXPECT_TRUE(Contains(ErrorOf([&] { r.Vector3("v", "m"); }), "expected 3 values"));
  EXPECT_TRUE(Contains(ErrorOf([&] { r.Matrix3("m", "kg m^2"); }), "3x3"));
  EXPECT_TRUE(Contains(ErrorOf([&] { r.Vector3("q", "m"); }), "got a single value"));
  EXPECT_TRUE(Contains(ErrorOf([&] { r.Scalar("lst", "m"); }), "got a list of 3"));
  EXPECT_TRUE(Contains(ErrorOf([&] { r.Scalar("x", ""); }), "not a finite number"));
  EXPECT_TRUE(Contains(ErrorOf([&] { r.Table("q"); }), "expected a table [q], got a string"));
  EXPECT_TRUE(Contains(ErrorOf([&] { r.Tables("q"); }), "expected tables [[q]]"));
  EXPECT_TRUE(Contains(ErrorOf([&] { r.Fail("q", "too deep for this shell"); }),
                       "t.toml:8: q = \"5 mm\": too deep for this shell"));
  EXPECT_EQ(r.Vector("lst", "m").size(), 3u);
}

TEST(CaseFile, SyntaxErrorsAndDuplicateKeys) {
  const std::string dup = ErrorOf([] { CaseFile::Parse("a = 1\nb = 2\na = 3\n", "d.toml"); });
  EXPECT_TRUE(Contains(dup, "d.toml:3:")) << dup;
  EXPECT_TRUE(Contains(dup, "TOML syntax error")) << dup;
  const std::string syn = ErrorOf([] { CaseFile::Parse("[block]\nmass = \n", "s.toml"); });
  EXPECT_TRUE(Contains(syn, "s.toml:2:")) << syn;
  EXPECT_THROW(CaseFile::Parse("k = \"5 N/mm\nx = 1\n", "u.toml"), InputError);
  EXPECT_THROW(CaseFile::Parse(std::string("a = 1\0", 6), "z.toml"), InputError);
  EXPECT_TRUE(Contains(ErrorOf([] { CaseFile::Load("/nonexistent/x.toml"); }), "no such file"));
}

TEST(CaseFile, SetGetExistsWithWildcards) {
  CaseFile f = CaseFile::Parse(kCase, "case.toml");
  EXPECT_EQ(f.Get("spring_law.axial.stiffness"), "6 N/mm");
  EXPECT_EQ(f.Get("spring[1].installed_compression"), "1.5 mm");
  EXPECT_EQ(f.Get("motor.pole_pairs"), "1");
  EXPECT_EQ(f.Get("spring[*].axis"), "[0, 0, 1]");     // all equal: one answer
  EXPECT_THROW(f.Get("spring[*].point"), InputError);  // differ: ambiguous
  EXPECT_TRUE(f.Exists("spring[0].point"));
  EXPECT_TRUE(f.Exists("spring[*].point"));
  EXPECT_FALSE(f.Exists("spring[2].point"));
  EXPECT_FALSE(f.Exists("spring_law.lateral.k"));
  EXPECT_FALSE(f.Exists("bad..path"));

  f.Set("spring_law.axial.stiffness", "\"7.5 N/mm\"");
  EXPECT_NEAR(f.Root().Table("spring_law").Table("axial").Scalar("stiffness", "N/m"), 7500.0, 1e-9);
  f.Set("spring[*].installed_compression", "\"2 mm\"");
  for (const CaseNode& s : f.Root().Tables("spring")) {
    EXPECT_NEAR(s.Scalar("installed_compression", "m"), 0.002, 1e-15);
  }
  f.Set("spring[0].axis", "[0, 0.1, 1]");
  EXPECT_EQ(f.Get("spring[0].axis"), "[0, 0.1, 1]");
  f.SetQuantity("motor.sync_speed", 2900.5, "rpm");
  EXPECT_EQ(f.Get("motor.sync_speed"), "2900.5 rpm");
  f.SetString("title", "a \"quoted\" title\\ with\ttab");
  EXPECT_EQ(f.Root().String("title"), "a \"quoted\" title\\ with\ttab");
  f.Set("motor.enabled", "false");
  EXPECT_FALSE(f.Root().Table("motor").Bool("enabled"));

  // Nothing is created unless asked.
  const std::string e = ErrorOf([&] { f.Set("spring_law.axial.stifness", "\"1 N/m\""); });
  EXPECT_TRUE(Contains(e, "no key 'stifness' in [spring_law.axial] (did you mean 'stiffness'?)"))
      << e;
  EXPECT_THROW(f.Set("spring[5].point", "\"[0,0,0] m\""), InputError);
  EXPECT_THROW(f.Set("gas.p_case", "\"1 bar\""), InputError);
  // A failing Set with create leaves nothing behind.
  EXPECT_THROW(f.Set("gas.sub[0].x", "1", true), InputError);
  EXPECT_FALSE(f.Exists("gas"));
  f.Set("gas.p_case", "\"1 bar\"", true);
  EXPECT_NEAR(f.Root().Table("gas").Scalar("p_case", "Pa"), 1e5, 1e-9);
  // A literal that is not TOML, or is more than one value.
  EXPECT_THROW(f.Set("motor.pole_pairs", "5 N/mm"), InputError);
  EXPECT_THROW(f.Set("motor.pole_pairs", "1\nx = 2"), InputError);
  EXPECT_THROW(f.Set("title[0]", "\"x\""), InputError);  // a string is not an array

  // A wrong overridden value names the override instead of a misleading line.
  f.Set("block.mass", "\"3.8 N\"");
  const std::string o = ErrorOf([&] { f.Root().Table("block").Scalar("mass", "kg"); });
  EXPECT_TRUE(Contains(o, "case.toml (value set by an override): block.mass = \"3.8 N\"")) << o;
}

TEST(CaseFile, CopyKeepsLinesAndOverrides) {
  CaseFile f = CaseFile::Parse(kCase, "case.toml");
  f.Set("spring_law.axial.stiffness", "\"9 N/mm\"");
  const CaseFile g = f;  // deep copy, e.g. for one DoE run
  f.Set("spring_law.axial.stiffness", "\"1 N/mm\"");
  EXPECT_NEAR(g.Root().Table("spring_law").Table("axial").Scalar("stiffness", "N/m"), 9000.0, 1e-9);
  const std::string e = ErrorOf([&] { g.Root().Table("block").Scalar("mass", "N"); });
  EXPECT_TRUE(Contains(e, "case.toml:6: block.mass")) << e;
  CaseFile h = CaseFile::Parse("a = 1\n", "h.toml");
  h = g;
  EXPECT_EQ(h.Get("spring_law.axial.stiffness"), "9 N/mm");
  // Usage tracking is per copy.
  ReadAll(h);
  EXPECT_NO_THROW(h.Root().CheckAllKeysUsed());
  EXPECT_THROW(g.Root().CheckAllKeysUsed(), InputError);
}

TEST(CaseFile, CopyKeepsDocumentOrderAndUnknownKeyLines) {
  // The copy keeps the file positions in its own table (toml++ does not copy
  // them): keys come in document order (not toml++'s alphabetical order),
  // unknown keys name their line, also in a copy of a copy and after a Set
  // that replaced nodes of the copy.
  const CaseFile f = CaseFile::Parse(std::string(kCase) + "typo_key = 1\n", "case.toml");
  CaseFile g = f;
  g.Set("spring[*].installed_compression", "\"2 mm\"");
  g.Set("block.mass", "\"4 kg\"");
  const CaseFile h = g;
  EXPECT_EQ(h.Root().Keys(), f.Root().Keys());
  EXPECT_EQ(h.Root().Keys().front(), "title");
  EXPECT_EQ(h.Root().Table("motor").Keys(),
            (std::vector<std::string>{"sync_speed", "line_frequency", "pole_pairs", "enabled",
                                      "slip_ratio", "ramp", "typo_key"}));
  const std::string text = h.ToToml();
  EXPECT_LT(text.find("title"), text.find("gravity")) << text;
  EXPECT_LT(text.find("[spring_law.axial]"), text.find("[motor]")) << text;
  for (const CaseFile* c : std::vector<const CaseFile*>{&f, &g, &h}) {
    ReadAll(*c);
    const std::string e = ErrorOf([&] { c->Root().CheckAllKeysUsed(); });
    EXPECT_TRUE(Contains(e, "case.toml:32")) << e;
    EXPECT_TRUE(Contains(e, "unknown key 'typo_key' in [motor]")) << e;
    const std::string k =
        ErrorOf([&] { c->Root().Table("spring_law").Table("axial").Scalar("kind", "N"); });
    EXPECT_TRUE(Contains(k, "case.toml:13: spring_law.axial.kind")) << k;
  }
  // The replaced values are no longer from the file: no line for them.
  const std::string m = ErrorOf([&] { h.Root().Table("block").Scalar("mass", "N"); });
  EXPECT_TRUE(Contains(m, "case.toml (value set by an override): block.mass")) << m;
  const std::string m0 = ErrorOf([&] { f.Root().Table("block").Scalar("mass", "N"); });
  EXPECT_TRUE(Contains(m0, "case.toml:6: block.mass")) << m0;
}

TEST(CaseFile, SetStringEqualsSetOfTheQuotedText) {
  // SetString takes printable ASCII as it stands and sends other text through
  // the TOML parser: the stored value is the same either way.
  for (const std::string text : {"5.25 N/mm", "kloss", "", "a \"quoted\" \\ back", "5 \xc2\xb5m",
                                 "tab\there", "line\nbreak"}) {
    CaseFile a = CaseFile::Parse(kCase, "case.toml");
    CaseFile b = CaseFile::Parse(kCase, "case.toml");
    a.SetString("spring_law.axial.kind", text);
    std::string quoted = "\"";
    for (char c : text) {
      if (c == '"' || c == '\\') quoted += '\\';
      if (c == '\t') quoted += "\\t";
      else if (c == '\n') quoted += "\\n";
      else quoted += c;
    }
    b.Set("spring_law.axial.kind", quoted + "\"");
    EXPECT_EQ(a.Root().Table("spring_law").Table("axial").String("kind"), text);
    EXPECT_EQ(a.Get("spring_law.axial.kind"), b.Get("spring_law.axial.kind"));
    EXPECT_EQ(a.ToToml(), b.ToToml());
  }
  // Invalid UTF-8 is refused as by Set; path errors come first, as by Set.
  CaseFile f = CaseFile::Parse(kCase, "case.toml");
  EXPECT_THROW(f.SetString("spring_law.axial.kind", "bad \xff byte"), InputError);
  EXPECT_EQ(f.Get("spring_law.axial.kind"), "linear");
  const std::string e = ErrorOf([&] { f.SetString("spring_law.axial.knd", "x"); });
  EXPECT_TRUE(Contains(e, "no key 'knd' in [spring_law.axial] (did you mean 'kind'?)")) << e;
  EXPECT_THROW(f.SetString("spring_law..kind", "x"), InputError);
  // SetQuantity goes the same way: a number and its unit as a string.
  f.SetQuantity("block.mass", 4.25, "kg");
  EXPECT_EQ(f.Get("block.mass"), "4.25 kg");
  f.SetQuantity("block.cg", 0.5, "\xc2\xb5m");  // non-ASCII unit: through the parser
  EXPECT_EQ(f.Get("block.cg"), "0.5 \xc2\xb5m");
}

TEST(CaseFile, IsListTellsListsFromSingleValues) {
  const CaseFile f = CaseFile::Parse(kCase, "case.toml");
  const CaseNode root = f.Root();
  EXPECT_TRUE(root.IsList("gravity"));                       // "[0, 0, -9.81] m/s^2"
  EXPECT_TRUE(root.Table("block").IsList("cg"));             // TOML array of strings
  EXPECT_TRUE(root.Table("block").IsList("inertia"));        // matrix string
  EXPECT_FALSE(root.Table("block").IsList("mass"));          // "3.8 kg"
  EXPECT_FALSE(root.Table("motor").IsList("pole_pairs"));    // integer
  EXPECT_FALSE(root.Table("motor").IsList("no_such_key"));
  EXPECT_FALSE(root.IsList("block"));                        // a table
  // IsList does not count as reading the key.
  const CaseNode motor = root.Table("motor");
  motor.IsList("sync_speed");
  motor.Scalar("line_frequency", "Hz");
  motor.Integer("pole_pairs", 1, 8);
  motor.Bool("enabled");
  motor.Scalar("slip_ratio", "");
  motor.Scalar("ramp", "1");
  const std::string e = ErrorOf([&] { motor.CheckAllKeysUsed(); });
  EXPECT_TRUE(Contains(e, "case.toml:26: unknown key 'sync_speed' in [motor]")) << e;
}

TEST(CaseFile, ToTomlRoundTrip) {
  CaseFile f = CaseFile::Parse(kCase, "case.toml");
  f.SetQuantity("block.mass", 0.1 + 0.2, "kg");
  f.Set("motor.weights", "[0.1, 2.0, 1e-300]", true);
  f.Set("motor.\"odd key\"", "'x'", true);
  const std::string text = f.ToToml();
  const CaseFile g = CaseFile::Parse(text, "round.toml");
  EXPECT_EQ(g.ToToml(), text);
  EXPECT_EQ(g.Get("block.mass"), f.Get("block.mass"));
  EXPECT_EQ(g.Root().Table("block").Scalar("mass", "kg"), 0.1 + 0.2);  // exact
  EXPECT_EQ(g.Get("motor.weights"), "[0.1, 2.0, 1e-300]");
  EXPECT_EQ(g.Get("motor.\"odd key\""), "x");
  ReadAll(g);
  g.Root().Table("motor").Vector("weights", "");
  g.Root().Table("motor").String("odd key");
  EXPECT_NO_THROW(g.Root().CheckAllKeysUsed());
  // Document order is kept: title first, [block] before [motor].
  EXPECT_LT(text.find("title"), text.find("[block]"));
  EXPECT_LT(text.find("[block]"), text.find("[motor]"));
  EXPECT_NE(text.find("[[spring]]"), std::string::npos);
}

TEST(CaseFile, LoadAndRelativePaths) {
  const auto dir = std::filesystem::temp_directory_path() / "sprung_test_case_file";
  std::filesystem::create_directories(dir / "data");
  {
    std::ofstream(dir / "data" / "pmap.csv") << "crank_angle_deg,pressure_pa\n-180,1\n180,1\n";
    std::ofstream(dir / "case.toml") << "[gas]\nmap = \"data/pmap.csv\"\nmissing = \"nope.csv\"\n";
  }
  const CaseFile f = CaseFile::Load(dir / "case.toml");
  EXPECT_EQ(f.path(), dir / "case.toml");
  const CaseNode gas = f.Root().Table("gas");
  EXPECT_EQ(gas.file(), dir / "case.toml");
  EXPECT_EQ(gas.Path("map"), (dir / "data" / "pmap.csv").lexically_normal());
  const std::string e = ErrorOf([&] { gas.Path("missing"); });
  EXPECT_TRUE(Contains(e, "case.toml:3: gas.missing = \"nope.csv\": file not found")) << e;
  std::filesystem::remove_all(dir);
}

TEST(CaseFile, FuzzedTextNeverCrashes) {
  const std::string seed = kCase;
  const char alphabet[] = "[]{}\"'=.,#\n 0123456789eE+-_abkmN/\x00\xff";
  std::uint64_t state = 7;
  auto next = [&state] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<std::uint32_t>(state >> 33);
  };
  int parsed = 0;
  for (int iter = 0; iter < 400; ++iter) {
    std::string s = seed;
    for (int e = 0, n = 1 + next() % 5; e < n; ++e) {
      const std::size_t pos = next() % (s.size() + 1);
      const char c = alphabet[next() % (sizeof(alphabet) - 1)];
      if (next() % 2 == 0) {
        s.insert(s.begin() + static_cast<std::ptrdiff_t>(pos), c);
      } else if (pos < s.size()) {
        s[pos] = c;
      }
    }
    try {
      const CaseFile f = CaseFile::Parse(s, "fuzz.toml");
      ++parsed;
      ReadAll(f);
      f.Root().CheckAllKeysUsed();
    } catch (const InputError&) {
    }
  }
  EXPECT_GT(parsed, 0);
}

}  // namespace
}  // namespace sprung
