// guarded_main: what a program's own handling lets escape ends it with one line and status 1.
#include "ctracc/app/guarded_main.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <new>
#include <stdexcept>

namespace {

using ctracc::app::guarded_main;
using ::testing::HasSubstr;

int returns_7(int argc, char**) {
  return 7 + argc - 1;
}
int throws_runtime_error(int, char**) {
  throw std::runtime_error("the disk left");
}
int throws_bad_alloc(int, char**) {
  throw std::bad_alloc();
}
int throws_an_int(int, char**) {
  throw 42;
}

TEST(GuardedMain, ReturnsTheBodysStatus) {
  char name[] = "prog";
  char* argv[] = {name, nullptr};
  EXPECT_EQ(guarded_main("prog", returns_7, 1, argv), 7);
}

TEST(GuardedMain, AnEscapingExceptionIsOneLineAndStatus1) {
  char name[] = "prog";
  char* argv[] = {name, nullptr};
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(guarded_main("ctraccd", throws_runtime_error, 1, argv), 1);
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "ctraccd: internal error: the disk left\n");
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(guarded_main("ctraccctl", throws_bad_alloc, 1, argv), 1);
  EXPECT_THAT(::testing::internal::GetCapturedStderr(),
              HasSubstr("ctraccctl: internal error: std::bad_alloc"));
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(guarded_main("ctracc", throws_an_int, 1, argv), 1);
  EXPECT_EQ(::testing::internal::GetCapturedStderr(),
            "ctracc: internal error: an exception that is not a std::exception\n");
}

}  // namespace
