#include <catch2/catch.hpp>

#include <gyroarray/io/yaml.hpp>

using namespace gyroarray::io;

TEST_CASE("yaml: unknown keys name file, line, column and suggest the closest key",
          "[studies][yaml]") {
  const YNode n = YNode::load_string("a: 1\nsigam_dps: 2\n", "s.yaml");
  try {
    n.expect_keys({"a", "sigma_dps"});
    FAIL("expected YamlError");
  } catch (const YamlError& e) {
    CHECK(e.line() == 2);
    CHECK(e.column() == 1);
    CHECK(e.key_path() == "sigam_dps");
    CHECK(std::string(e.what()) ==
          "s.yaml:2:1: sigam_dps: unknown key 'sigam_dps'; did you mean 'sigma_dps'?");
  }
}

TEST_CASE("yaml: wrong types and ranges report the key path", "[studies][yaml]") {
  const YNode n = YNode::load_string("run:\n  trials: many\n  sigma: -1\n", "t.yaml");
  CHECK_THROWS_WITH(n["run"].get_int("trials", 1),
                    "t.yaml:2:11: run.trials: expected an integer, got 'many'");
  CHECK_THROWS_WITH(n["run"].positive("sigma", 1.0),
                    "t.yaml:3:10: run.sigma: expected a number > 0, got -1");
  CHECK_THROWS_WITH(n.required("missing"), Catch::Contains("missing required key 'missing'"));
}

TEST_CASE("yaml: syntax errors carry the position", "[studies][yaml]") {
  CHECK_THROWS_WITH(YNode::load_string("a: [1, 2\n", "bad.yaml"), Catch::StartsWith("bad.yaml:"));
  CHECK_THROWS_WITH(YNode::load_file("/nonexistent/x.yaml"), "/nonexistent/x.yaml: no such file");
  CHECK_THROWS_WITH(YNode::load_file("/dev/zero"), Catch::Contains("not a regular file"));
}

TEST_CASE("yaml: choices list the allowed values and suggest one", "[studies][yaml]") {
  const YNode n = YNode::load_string("kind: analytc\n", "c.yaml");
  CHECK_THROWS_WITH(n.get_choice("kind", {"analytic", "monte_carlo"}, ""),
                    Catch::Contains("did you mean 'analytic'?"));
  CHECK(edit_distance("kitten", "sitting") == 3);
  CHECK(closest_match("xyzzy", {"analytic", "monte_carlo"}).empty());
}

TEST_CASE("yaml: an alias inside its own anchor (a cycle) is refused, not followed (fuzzing reproducer)",
          "[studies][yaml][hostile]") {
  // fuzz/regressions/study/alias_inside_own_anchor: `b: &b [*b]` made the duplicate-key
  // walk recurse until the stack overflowed.
  CHECK_THROWS_WITH(YNode::load_string("a: 1\nb: &b [*b]\nstudy: x\n", "cycle.yaml"),
                    Catch::StartsWith("cycle.yaml:") &&
                        Catch::Contains("nested more than 64 levels deep (an alias inside its own anchor?); refused"));
  // 64 levels of honest nesting still load.
  std::string deep = "a: ";
  for (int i = 0; i < 60; ++i) deep += "[";
  for (int i = 0; i < 60; ++i) deep += "]";
  CHECK_NOTHROW(YNode::load_string(deep + "\n", "deep.yaml"));
}
