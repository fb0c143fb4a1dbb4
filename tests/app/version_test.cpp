// Every executable answers --version with its name, the project's version and the git revision
// it was built from, on stdout, exit 0, before any other option is looked at (ctraccctl needs
// no command for it, ctraccd no configuration).

#include <gtest/gtest.h>

#include <string>

#include "ctracc/app/build_info.hpp"
#include "run_command.hpp"

namespace {

TEST(Version, EveryExecutableNamesItsVersionAndRevision) {
  const std::string revision = ctracc::app::git_revision();
  // 12 hex digits (optionally -dirty) in a checkout, "unknown" outside one.
  const std::string hex = revision.substr(0, 12);
  const bool is_commit = hex.size() == 12 &&
                         hex.find_first_not_of("0123456789abcdef") == std::string::npos &&
                         (revision.size() == 12 || revision.substr(12) == "-dirty");
  EXPECT_TRUE(is_commit || revision == "unknown") << revision;
  EXPECT_STREQ(ctracc::app::version(), CTRACC_EXPECTED_VERSION);
  for (const std::string program :
       {"app/ctraccd", "app/ctraccctl", "app/ctracc", "app/ctracc-plantd", "scope/ctracc-scope"}) {
    const auto r =
        ctracc::test::run_command(std::string(CTRACC_BINARY_DIR "/src/") + program + " --version");
    EXPECT_EQ(r.status, 0) << program << ": " << r.err;
    const std::string name = program.substr(program.find('/') + 1);
    EXPECT_EQ(r.out, name + " " + CTRACC_EXPECTED_VERSION + " (git " + revision + ")\n") << program;
    EXPECT_EQ(r.err, "") << program;
  }
}

TEST(Version, TheRevisionIsTheCheckoutsHead) {
  const std::string revision = ctracc::app::git_revision();
  if (revision == "unknown") GTEST_SKIP() << "not built from a git checkout";
  const auto head = ctracc::test::run_command(std::string("git -C ") + CTRACC_SOURCE_DIR +
                                              " rev-parse --short=12 HEAD");
  ASSERT_EQ(head.status, 0) << head.err;
  // The build names the commit it was configured at; CMake configures again when HEAD moves.
  EXPECT_EQ(revision.substr(0, 12), head.out.substr(0, 12));
}

}  // namespace
