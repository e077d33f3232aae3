#include "harness/exec_estimator.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <thread>

#include "core/error.h"

extern char** environ;

namespace rbpsim::harness {
namespace {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

std::vector<double> Numbers(const json& v, size_t count, const char* name,
                            const std::string& where) {
  if (!v.is_array() || v.size() != count)
    ThrowInputError("{}: \"{}\" must be a list of {} numbers", where, name, count);
  std::vector<double> out;
  for (const json& x : v) {
    if (!x.is_number()) ThrowInputError("{}: \"{}\" must hold numbers", where, name);
    out.push_back(x.get<double>());
  }
  return out;
}

std::string Excerpt(const std::string& line) {
  return line.size() <= 120 ? line : line.substr(0, 120) + "...";
}

std::string ExitStatus(int status) {
  if (WIFEXITED(status)) return fmt::format("exited with status {}", WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return fmt::format("was killed by signal {}", WTERMSIG(status));
  return "stopped";
}

}  // namespace

std::string ExecRequest(int64_t id, const ObjectSample& s) {
  std::string out = fmt::format(
      R"({{"id": {}, "frame": {}, "instance": {}, "category": "{}", "category_id": {}, "points": [)",
      id, s.frame, s.instance, CategoryName(s.category), CategoryId(s.category));
  for (Eigen::Index i = 0; i < s.points.rows(); ++i)
    out += fmt::format("{}[{}, {}, {}]", i ? ", " : "", s.points(i, 0), s.points(i, 1),
                       s.points(i, 2));
  return out + "]}";
}

PoseEstimate ParseExecAnswer(const std::string& line, int64_t id, const std::string& where) {
  json j;
  try {
    j = json::parse(line);
  } catch (const json::exception&) {  // parse_error, or out_of_range: "1e309"
    ThrowInputError("{}: the answer is not JSON: \"{}\"", where, Excerpt(line));
  }
  if (!j.is_object())
    ThrowInputError("{}: the answer is not a JSON object: \"{}\"", where, Excerpt(line));
  if (!j.contains("id") || !j["id"].is_number_integer() || j["id"].get<int64_t>() != id)
    ThrowInputError("{}: the answer must carry \"id\": {} (got \"{}\")", where, id, Excerpt(line));
  PoseEstimate e;
  if (j.contains("failure")) {
    if (!j["failure"].is_string()) ThrowInputError("{}: \"failure\" must be a string", where);
    e.failure = j["failure"].get<std::string>();
    if (e.failure.empty()) e.failure = "no estimate";
    return e;
  }
  for (const char* key : {"R", "t", "s"})
    if (!j.contains(key))
      ThrowInputError("{}: the answer has no \"{}\" (nor \"failure\")", where, key);
  const json& R = j["R"];
  if (!R.is_array() || R.size() != 3)
    ThrowInputError("{}: \"R\" must be 3 rows of 3 numbers", where);
  Mat3d rot;
  for (int r = 0; r < 3; ++r) {
    const std::vector<double> row = Numbers(R[r], 3, "R", where);
    for (int c = 0; c < 3; ++c) rot(r, c) = row[c];
  }
  const std::vector<double> t = Numbers(j["t"], 3, "t", where), s = Numbers(j["s"], 3, "s", where);
  e.score = 1.0;
  if (j.contains("score")) {
    if (!j["score"].is_number()) ThrowInputError("{}: \"score\" must be a number", where);
    e.score = j["score"].get<double>();
  }
  const double ortho = (rot.transpose() * rot - Mat3d::Identity()).norm();
  if (!(ortho <= 1e-3) || rot.determinant() < 0)
    ThrowInputError("{}: \"R\" is not a rotation (|R^T R - I| = {:.3g}, det = {:.3g})", where,
                    ortho, rot.determinant());
  if (!(s[0] > 0 && s[1] > 0 && s[2] > 0))
    ThrowInputError("{}: \"s\" must be positive (got {}, {}, {})", where, s[0], s[1], s[2]);
  e.ok = true;
  e.box.camera_from_object.R = rot;
  e.box.camera_from_object.t = Vec3d(t[0], t[1], t[2]);
  e.box.size = Vec3d(s[0], s[1], s[2]);
  return e;
}

struct ExecEstimator::Impl {
  ExecOptions options;
  pid_t pid = -1;
  int to_child = -1, from_child = -1;
  std::string buffer;  // bytes read past the last answer line
  int64_t next_id = 0;
  std::string first_error;  // why the child was stopped

  std::string Name() const { return "exec:" + options.command; }

  // Reaps the child (killing it first unless it already exited) and says how it ended.
  std::string Stop(bool kill_first) {
    if (to_child >= 0) close(to_child), to_child = -1;
    if (from_child >= 0) close(from_child), from_child = -1;
    if (pid < 0) return "was not running";
    int status = 0;
    // The whole group: `sh -c` may have forked the estimator rather than exec'd it.
    if (kill_first) kill(-pid, SIGKILL);
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    pid = -1;
    return ExitStatus(status);
  }

  // Every protocol error ends here: the child is stopped and the message kept, so
  // frames still queued on the estimator report the first error, not a later one.
  [[noreturn]] void Fail(const std::string& message) {
    if (pid >= 0) Stop(true);
    if (first_error.empty()) first_error = message;
    throw InputError(message);
  }

  [[noreturn]] void Died(const std::string& where) {
    // The child closed its end: give it a moment to exit, so the status is its own.
    int status = 0;
    for (int i = 0; i < 50; ++i) {
      if (waitpid(pid, &status, WNOHANG) == pid) {
        pid = -1;
        Stop(false);
        Fail(fmt::format("{}: the estimator {} before answering", where, ExitStatus(status)));
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    Fail(fmt::format("{}: the estimator closed its output before answering (killed)", where));
  }

  [[noreturn]] void TimedOut(const std::string& where) {
    Fail(fmt::format("{}: no answer within {} s (--exec-timeout); the estimator was killed", where,
                     options.timeout_s));
  }

  int Remaining(Clock::time_point deadline) const {
    const auto ms =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
    return static_cast<int>(std::clamp<int64_t>(ms, 0, 1 << 30));
  }

  void WriteAll(const std::string& data, Clock::time_point deadline, const std::string& where) {
    size_t done = 0;
    while (done < data.size()) {
      pollfd p{to_child, POLLOUT, 0};
      const int ready = poll(&p, 1, Remaining(deadline));
      if (ready < 0 && errno == EINTR) continue;
      if (ready == 0) TimedOut(where);
      if (p.revents & (POLLERR | POLLHUP)) Died(where);
      const ssize_t n = write(to_child, data.data() + done, data.size() - done);
      if (n < 0 && (errno == EAGAIN || errno == EINTR)) continue;
      if (n < 0) Died(where);  // EPIPE: the child is gone
      done += static_cast<size_t>(n);
    }
  }

  std::string ReadLine(Clock::time_point deadline, const std::string& where) {
    for (;;) {
      const size_t eol = buffer.find('\n');
      if (eol != std::string::npos) {
        std::string line = buffer.substr(0, eol);
        buffer.erase(0, eol + 1);
        return line;
      }
      pollfd p{from_child, POLLIN, 0};
      const int ready = poll(&p, 1, Remaining(deadline));
      if (ready < 0 && errno == EINTR) continue;
      if (ready == 0) TimedOut(where);
      char chunk[65536];
      const ssize_t n = read(from_child, chunk, sizeof chunk);
      if (n < 0 && (errno == EAGAIN || errno == EINTR)) continue;
      if (n <= 0) Died(where);
      buffer.append(chunk, static_cast<size_t>(n));
      if (buffer.size() > (64u << 20)) Fail(fmt::format("{}: answer longer than 64 MiB", where));
    }
  }
};

ExecEstimator::ExecEstimator(const ExecOptions& options) : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
  if (options.command.empty()) ThrowInputError("--estimator exec:COMMAND: COMMAND is missing");
  if (!(options.timeout_s > 0))
    ThrowInputError("--exec-timeout must be > 0 (got {})", options.timeout_s);
  // A child that dies while we write must give EPIPE, not kill rbpsim.
  signal(SIGPIPE, SIG_IGN);
  int in[2], out[2];
  if (pipe2(in, O_CLOEXEC) != 0 || pipe2(out, O_CLOEXEC) != 0)
    ThrowInputError("{}: cannot create pipes ({})", impl_->Name(), std::strerror(errno));
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, in[0], STDIN_FILENO);
  posix_spawn_file_actions_adddup2(&actions, out[1], STDOUT_FILENO);
  // Its own process group, so that killing a hung estimator kills what the
  // shell started too (and no orphan keeps running).
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attr, 0);
  const char* argv[] = {"sh", "-c", options.command.c_str(), nullptr};
  const int rc =
      posix_spawn(&impl_->pid, "/bin/sh", &actions, &attr, const_cast<char* const*>(argv), environ);
  posix_spawnattr_destroy(&attr);
  posix_spawn_file_actions_destroy(&actions);
  close(in[0]);
  close(out[1]);
  impl_->to_child = in[1];
  impl_->from_child = out[0];
  if (rc != 0) {
    impl_->pid = -1;
    impl_->Stop(false);
    ThrowInputError("{}: cannot start /bin/sh ({})", impl_->Name(), std::strerror(rc));
  }
  fcntl(impl_->to_child, F_SETFL, fcntl(impl_->to_child, F_GETFL) | O_NONBLOCK);
  fcntl(impl_->from_child, F_SETFL, fcntl(impl_->from_child, F_GETFL) | O_NONBLOCK);
}

ExecEstimator::~ExecEstimator() {
  if (impl_->pid < 0) return;
  close(impl_->to_child), impl_->to_child = -1;  // end of input: the child should exit
  int status = 0;
  for (int i = 0; i < 100; ++i) {
    if (waitpid(impl_->pid, &status, WNOHANG) == impl_->pid) {
      impl_->pid = -1;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  impl_->Stop(true);
}

std::string ExecEstimator::Name() const { return impl_->Name(); }

std::vector<PoseEstimate> ExecEstimator::Estimate(const std::vector<ObjectSample>& batch) {
  std::vector<PoseEstimate> result;
  for (const ObjectSample& s : batch) {
    const std::string where = fmt::format("{}: frame {} instance {} ({})", impl_->Name(), s.frame,
                                          s.instance, CategoryName(s.category));
    if (impl_->pid < 0) throw InputError(impl_->first_error);
    const int64_t id = impl_->next_id++;
    const auto t0 = Clock::now();
    const auto deadline = t0 + std::chrono::duration_cast<Clock::duration>(
                                   std::chrono::duration<double>(impl_->options.timeout_s));
    impl_->WriteAll(ExecRequest(id, s) + "\n", deadline, where);
    const std::string line = impl_->ReadLine(deadline, where);
    PoseEstimate e;
    try {
      e = ParseExecAnswer(line, id, where);
    } catch (const InputError& error) {
      impl_->Fail(error.what());
    }
    e.latency_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    result.push_back(std::move(e));
  }
  return result;
}

}  // namespace rbpsim::harness
