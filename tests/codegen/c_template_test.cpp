#include "codegen/c_template.hpp"

#include <gtest/gtest.h>

#include <map>
#include <string>

#include "empc/core/atomic_file.hpp"
#include "empc/core/error.hpp"

namespace empc::codegen {
namespace {

const std::map<std::string, bool> kAb = {{"A", true}, {"B", false}};

std::string specialise_ab(const std::string& body) {
  return specialise_c_template("/* preamble */\n/* --- */\n" + body, kAb, {}, "ctl", "CTL");
}

TEST(CTemplate, DropsThePreambleAndKeepsTheBranchesTaken) {
  EXPECT_EQ(specialise_ab("x\n"), "x\n");
  EXPECT_EQ(specialise_c_template("a\nb\n/* ------ */\nc\n", kAb, {}, "p", "P"), "c\n");
  EXPECT_EQ(specialise_ab("#if A\n1\n#else\n2\n#endif\n3\n"), "1\n3\n");
  EXPECT_EQ(specialise_ab("#if B\n1\n#else\n2\n#endif\n"), "2\n");
  EXPECT_EQ(specialise_ab("#if !B\n1\n#endif\n"), "1\n");
  EXPECT_EQ(specialise_ab("#if !A\n1\n#endif\n"), "");
  // Nested: an inner branch counts only inside a taken outer one.
  EXPECT_EQ(specialise_ab("#if B\n#if A\n1\n#else\n2\n#endif\n#else\n#if A\n3\n#else\n4\n#endif\n#endif\n"), "3\n");
  EXPECT_EQ(specialise_ab("  #if A\n  in\n  #endif\n"), "  in\n");   // indented directives
  EXPECT_EQ(specialise_ab("#include <x.h>\n"), "#include <x.h>\n");  // other directives stay
}

TEST(CTemplate, RenamesIdentifiersAtTheirStart) {
  const std::map<std::string, std::string> values = {{"EMPC_COUNT", "7"}};
  EXPECT_EQ(specialise_c_template("/* --- */\nempc_f(EMPC_N, empc_real) empc my_empc_x XEMPC_Y i < EMPC_COUNT;\n", kAb,
                                  values, "ctl", "CTL"),
            "ctl_f(CTL_N, ctl_real) empc my_empc_x XEMPC_Y i < 7;\n");
  EXPECT_EQ(specialise_c_template("/* --- */\n(unsigned long)empc_t[1u]\n", kAb, {}, "a_b", "A_B"),
            "(unsigned long)a_b_t[1u]\n");
}

TEST(CTemplate, RefusesMalformedTemplates) {
  EXPECT_THROW(specialise_c_template("no preamble line\n", kAb, {}, "p", "P"), Error);
  EXPECT_THROW(specialise_ab("#if C\n#endif\n"), Error);  // not a feature
  EXPECT_THROW(specialise_ab("#else\n"), Error);
  EXPECT_THROW(specialise_ab("#endif\n"), Error);
  EXPECT_THROW(specialise_ab("#if A\n"), Error);
  EXPECT_THROW(specialise_ab("#if A\n#else\n#else\n#endif\n"), Error);
}

// The evaluator of the generated code: for every feature combination, directives resolved, no name of
// the template left, braces balanced.
TEST(CTemplate, EvaluatorSpecialisesForEveryFeatureCombination) {
  const std::string templ = read_file(std::string(EMPC_SOURCE_DIR) + "/src/codegen/c/evaluator.c");
  const char* names[] = {"EMPC_TREE", "EMPC_DIRECT", "EMPC_MIRRORED", "EMPC_LATTICE", "EMPC_CLAMP", "EMPC_LIMITS"};
  for (int bits = 0; bits < 64; ++bits) {
    std::map<std::string, bool> features;
    for (int k = 0; k < 6; ++k) features[names[k]] = (bits >> k) & 1;
    if (features["EMPC_DIRECT"] && !features["EMPC_TREE"]) continue;
    const std::string c =
        specialise_c_template(templ, features, {{"EMPC_ROOT_LEAF", "3"}, {"EMPC_N_LIMITS", "2"}}, "ctl", "CTL");
    SCOPED_TRACE(bits);
    EXPECT_EQ(c.find('#'), std::string::npos);
    EXPECT_EQ(c.find("empc"), std::string::npos);
    EXPECT_EQ(c.find("EMPC"), std::string::npos);
    long depth = 0;
    for (char ch : c) {
      depth += ch == '{' ? 1 : ch == '}' ? -1 : 0;
      ASSERT_GE(depth, 0);
    }
    EXPECT_EQ(depth, 0);
    EXPECT_EQ(c.find("ctl_locate_half") != std::string::npos, features["EMPC_MIRRORED"]);
    EXPECT_EQ(c.find("ctl_leaf_start") != std::string::npos, !features["EMPC_DIRECT"]);
    EXPECT_EQ(c.find("ctl_node_test") != std::string::npos, features["EMPC_TREE"]);
    EXPECT_EQ(c.find("leaf = 3;") != std::string::npos, !features["EMPC_TREE"]);
    EXPECT_EQ(c.find("ctl_term_mask") != std::string::npos, features["EMPC_LATTICE"]);
    EXPECT_EQ(c.find("ctl_out_min") != std::string::npos, features["EMPC_CLAMP"]);
    EXPECT_EQ(c.find("i < 2;") != std::string::npos, features["EMPC_LIMITS"]);
    // (the text after the line of dashes: the node test, with a tree, else the region test)
    EXPECT_EQ(c.compare(0, 10, features["EMPC_TREE"] ? "/* Whether" : "/* How far"), 0);
  }
}

}  // namespace
}  // namespace empc::codegen
