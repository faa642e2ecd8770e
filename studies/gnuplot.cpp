#include "studies/gnuplot.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <stdexcept>

extern char** environ;

namespace keel::studies {

namespace {

// Reads the bytes of file p into out; false when it cannot be opened.
bool read_file(const std::filesystem::path& p, std::string& out) {
  std::ifstream in(p, std::ios::binary);
  if (!in) return false;
  std::ostringstream os;
  os << in.rdbuf();
  out = os.str();
  return true;
}

bool writable_folder(const char* p) {
  struct stat st;
  return p != nullptr && p[0] == '/' && ::stat(p, &st) == 0 && S_ISDIR(st.st_mode) &&
         ::access(p, W_OK | X_OK) == 0;
}

// Runs gnuplot on `script` in `folder`; "" when it exited with status 0, else why not.
std::string run_gnuplot(const std::filesystem::path& folder, const std::string& script) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addchdir_np(&actions, folder.c_str());
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, "gnuplot.log", O_WRONLY | O_CREAT | O_TRUNC, 0600);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  std::string program("gnuplot");
  std::string argument(script);
  char* argv[] = {program.data(), argument.data(), nullptr};
  pid_t pid = -1;
  const int spawn_error = posix_spawnp(&pid, "gnuplot", &actions, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawn_error != 0) {
    return std::string("cannot run gnuplot (") + std::strerror(spawn_error) + ")";
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return std::string("waiting for gnuplot: ") + std::strerror(errno);
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return "";
  std::string log;
  read_file(folder / "gnuplot.log", log);
  std::string first = log.substr(0, log.find('\n'));
  if (first.size() > 200) first = first.substr(0, 200) + "...";
  std::ostringstream why;
  if (WIFSIGNALED(status)) {
    why << "gnuplot was killed by signal " << WTERMSIG(status);
  } else {
    why << "gnuplot exited with status " << WEXITSTATUS(status);
  }
  if (!first.empty()) why << ": " << first;
  return why.str();
}

// Draws the plots in a private folder under `base`; "" or why they could not be drawn.
std::string render_in(const char* base, std::map<std::string, std::string>& files,
                      const std::string& script, const std::vector<std::string>& pngs) {
  namespace fs = std::filesystem;
  std::string pattern(base);
  pattern += "/keel-gnuplot-XXXXXX";
  if (::mkdtemp(pattern.data()) == nullptr) {
    return std::string("cannot create a temporary folder in ") + base + " (" +
           std::strerror(errno) + ")";
  }
  const fs::path tmp(pattern);
  std::string why;
  for (const auto& [name, text] : files) {
    std::ofstream f(tmp / name, std::ios::binary);
    f << text;
    f.close();
    if (!f) {
      why = "cannot write " + name + " into the temporary folder " + tmp.string();
      break;
    }
  }
  if (why.empty()) why = run_gnuplot(tmp, script);
  std::map<std::string, std::string> drawn;
  for (const std::string& png : pngs) {
    if (!why.empty()) break;
    if (!read_file(tmp / png, drawn[png])) why = "gnuplot wrote no " + png;
  }
  std::error_code ec;
  fs::remove_all(tmp, ec);
  if (why.empty()) {
    for (auto& [name, bytes] : drawn) files[name] = std::move(bytes);
  }
  return why;
}

}  // namespace

void render_gnuplot(std::map<std::string, std::string>& files, const std::string& script,
                    const std::vector<std::string>& pngs) {
  // TMPDIR when it is a folder keel can make a private folder in, else /tmp.
  const char* tmpdir = std::getenv("TMPDIR");
  std::string why;
  if (writable_folder(tmpdir)) why = render_in(tmpdir, files, script, pngs);
  if (!writable_folder(tmpdir) || why.rfind("cannot create a temporary folder", 0) == 0) {
    why = writable_folder("/tmp")
              ? render_in("/tmp", files, script, pngs)
              : std::string("no writable temporary folder (TMPDIR ") +
                    (tmpdir == nullptr ? "unset" : "'" + std::string(tmpdir) + "' is not one") +
                    ", nor /tmp)";
  }
  if (why.empty()) return;
  std::string list;
  for (const std::string& png : pngs) list += (list.empty() ? "" : ", ") + png;
  std::string& note = files[kPlotsMissing];
  note += list + ": " + why + ". Run `gnuplot " + script + "` in this folder to draw them.\n";
  std::cerr << "keel: warning: plots " << list << " not drawn: " << why << "\n";
}

std::string quadrotor_trajectory_csv(const models::QuadrotorTrajectory& tr) {
  std::ostringstream os;
  os << "t,x,xd,y,yd,z,zd,phi,phid,theta,thetad,psi,psid,u1,u2,u3,u4,omega1,omega2,omega3,"
        "omega4\n"
     << std::setprecision(10);
  for (std::size_t i = 0; i < tr.t.size(); ++i) {
    os << tr.t[i];
    for (int k = 0; k < 12; ++k) os << "," << tr.X[i][k];
    for (int k = 0; k < 4; ++k) os << "," << tr.u[i][k];
    for (int k = 0; k < 4; ++k) os << "," << tr.omega[i][k];
    os << "\n";
  }
  return os.str();
}

}  // namespace keel::studies
