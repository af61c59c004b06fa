#include "process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <thread>

namespace vrquad {

namespace fs = std::filesystem;

ProcessResult run_process(const std::vector<std::string>& argv, const fs::path& out, const fs::path& err,
                          double timeout_seconds, const std::function<void(double)>& poll, double poll_seconds) {
  if (argv.empty()) throw std::invalid_argument("run_process: no command");
  // Everything the child needs is prepared before fork: after it only async-signal-safe calls.
  std::vector<std::string> args = argv;
  std::vector<char*> cargv;
  for (auto& a : args) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  const bool shared = out == err;
  const int out_fd = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  const int err_fd = shared ? out_fd : ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (out_fd < 0 || err_fd < 0) {
    const std::string why = std::strerror(errno);
    if (out_fd >= 0) ::close(out_fd);
    if (err_fd >= 0 && !shared) ::close(err_fd);
    throw std::runtime_error("run_process: cannot open '" + out.string() + "' or '" + err.string() + "': " + why);
  }
  std::fflush(nullptr);  // the child would otherwise print again anything still buffered
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(out_fd);
    if (!shared) ::close(err_fd);
    throw std::runtime_error(std::string("run_process: fork failed: ") + std::strerror(errno));
  }
  const bool own_group = timeout_seconds > 0;
  if (pid == 0) {
    if (own_group) ::setpgid(0, 0);
    const int null_fd = ::open("/dev/null", O_RDONLY);
    if (null_fd < 0 || ::dup2(null_fd, STDIN_FILENO) < 0 || ::dup2(out_fd, STDOUT_FILENO) < 0 ||
        ::dup2(err_fd, STDERR_FILENO) < 0)
      ::_exit(127);
    ::execv(cargv[0], cargv.data());
    const char* why = std::strerror(errno);
    const char* head = "vrquad: cannot run ";
    [[maybe_unused]] ssize_t w = ::write(STDERR_FILENO, head, std::strlen(head));
    w = ::write(STDERR_FILENO, cargv[0], std::strlen(cargv[0]));
    w = ::write(STDERR_FILENO, ": ", 2);
    w = ::write(STDERR_FILENO, why, std::strlen(why));
    w = ::write(STDERR_FILENO, "\n", 1);
    ::_exit(127);
  }
  if (own_group) ::setpgid(pid, pid);  // also here: the parent may signal the group before the child's setpgid
  ::close(out_fd);
  if (!shared) ::close(err_fd);

  ProcessResult r;
  const auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  // Short sleeps first, so that a renderer taking milliseconds is not charged half a second.
  double nap = 1e-3, last_poll = 0;
  int status = 0;
  for (;;) {
    const pid_t done = ::waitpid(pid, &status, WNOHANG);
    r.seconds = elapsed();
    if (done == pid) break;
    if (done < 0 && errno != EINTR) throw std::runtime_error(std::string("run_process: waitpid: ") + std::strerror(errno));
    if (timeout_seconds > 0 && r.seconds > timeout_seconds && !r.timed_out) {
      r.timed_out = true;
      ::kill(-pid, SIGTERM);
      std::this_thread::sleep_for(std::chrono::seconds(1));
      ::kill(-pid, SIGKILL);
    }
    if (poll && r.seconds - last_poll >= poll_seconds) poll(r.seconds), last_poll = r.seconds;
    std::this_thread::sleep_for(std::chrono::duration<double>(nap));
    nap = std::min(nap * 2, std::min(poll_seconds, 0.1));
  }
  if (own_group) ::kill(-pid, SIGKILL);  // whatever the command left behind in its group
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string file_tail(const fs::path& file, std::size_t max_bytes) {
  std::ifstream in(file, std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (text.size() > max_bytes) {
    text = text.substr(text.size() - max_bytes);
    const auto nl = text.find('\n');
    if (nl != std::string::npos && nl + 1 < text.size()) text = "..." + text.substr(nl);
  }
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  return text;
}

}  // namespace vrquad
