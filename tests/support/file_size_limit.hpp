#pragma once
// A write that fails half-way, for the tests of what survives one: `body` runs in a child process
// whose file-size limit (RLIMIT_FSIZE) is `limit_bytes`, so that write() fails with EFBIG past
// it (as a full disk fails it) and the limit does not outlive the test. SIGXFSZ is ignored in the
// child, so the write returns the error instead of killing the process.

#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstddef>

namespace ctracc::test {

/// The exit status of `body()` (an int) run under the limit; -1 when the child did not exit
/// normally (a crash) and -2 when it could not be started.
template <typename Body>
int exit_status_under_file_size_limit(std::size_t limit_bytes, Body body) {
  const pid_t child = ::fork();
  if (child < 0) return -2;
  if (child == 0) {
    ::signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{limit_bytes, limit_bytes};
    if (::setrlimit(RLIMIT_FSIZE, &limit) != 0) _exit(99);
    _exit(body());
  }
  int status = 0;
  if (::waitpid(child, &status, 0) != child || !WIFEXITED(status)) return -1;
  return WEXITSTATUS(status);
}

}  // namespace ctracc::test
