#include "studies/report.hpp"

#include <fcntl.h>
#include <limits.h>
#include <stdio.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/statfs.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <complex>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "base/error.hpp"
#include "base/hash.hpp"

#include "studies/gnuplot.hpp"
#include "studies/json_util.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/conversions.hpp"
#include "synthesis/realization.hpp"

namespace keel::studies {

namespace {

using cd = std::complex<double>;
using nlohmann::json;

// Largest relative difference of two SISO frequency responses over a log grid 0.01..1000 rad/s.
double max_tf_error(const StateSpace& a, const StateSpace& b) {
  double worst = 0.0;
  for (int k = 0; k <= 50; ++k) {
    const double w = std::pow(10.0, -2.0 + 5.0 * k / 50.0);
    const cd ga = a.frequency_response(w)(0, 0), gb = b.frequency_response(w)(0, 0);
    worst = std::max(worst, std::abs(ga - gb) / std::abs(gb));
  }
  return worst;
}

// Entries of X = [D C; B A] that are not exactly 0 or +-1 (they cost precision when rounded).
int nontrivial_parameters(const StateSpace& k) {
  const Eigen::MatrixXd X = controller_matrix(k);
  int count = 0;
  for (Eigen::Index j = 0; j < X.cols(); ++j)
    for (Eigen::Index i = 0; i < X.rows(); ++i)
      if (X(i, j) != 0.0 && std::abs(X(i, j)) != 1.0) ++count;
  return count;
}

std::string fmt(double v, int prec = 6) {
  std::ostringstream os;
  os << std::setprecision(prec) << v;
  return os.str();
}

std::string pole_str(const json& p) {
  const double re = p[0], im = p[1];
  if (im == 0.0) return fmt(re);
  return fmt(re) + (im < 0 ? " - " : " + ") + fmt(std::abs(im)) + "j";
}

std::string matrix_block(const json& M) {
  std::ostringstream os;
  for (const auto& row : M) {
    for (const auto& v : row) os << std::setw(14) << fmt(v.get<double>(), 7);
    os << "\n";
  }
  return os.str();
}

}  // namespace

std::vector<ControllerForm> uh60_controller_forms() {
  const TransferFunction ctf = models::uh60_pitch_controller();
  const StateSpace tf_form = controllable_companion(ctf);
  ModalOptions unit;
  unit.scaling = ModalScaling::UnitOutputGain;
  auto form = [](std::string name, const TransformedRealization& r) {
    return ControllerForm{std::move(name), r.system, r.structure_residual};
  };
  return {
      {"transfer-function (controllable companion)", tf_form, 0.0},
      {"observable companion (adjoint)", observable_companion(ctf), 0.0},
      form("modal (real Jordan, unscaled)", modal_form(tf_form)),
      form("normalized modal (equal input/output norm)", normalized_modal_form(tf_form)),
      form("modal, unit output gains", modal_form(tf_form, unit)),
      form("balanced (stable part) + normalized modal integrator", balanced_realization(tf_form)),
      form("ordered real Schur", schur_form(tf_form))};
}

json uh60_overview(models::Uh60Variant variant) {
  const StateSpace plant = models::uh60_plant(variant);
  const TransferFunction ctf = models::uh60_pitch_controller();
  const std::vector<ControllerForm> forms = uh60_controller_forms();
  const StateSpace& tf_form = forms.front().system;  // the reference for TF agreement

  json out;
  out["case"] = models::uh60_variant_name(variant);
  out["plant"] = {{"states", {"u (ft/s)", "q (rad/s)", "theta (rad)"}},
                  {"input", "B_lc"},
                  {"output", "theta"},
                  {"A", matrix_json(plant.A())},
                  {"B", matrix_json(plant.B())},
                  {"C", matrix_json(plant.C())},
                  {"D", matrix_json(plant.D())},
                  {"poles", poles_json(plant.poles())}};
  out["controller_tf"] = {{"num", ctf.num().coefficients()},
                          {"den", ctf.den().coefficients()},
                          {"order", "descending powers of s"}};
  json reals = json::array();
  for (const ControllerForm& f : forms) {
    const Eigen::MatrixXd Acl = form_closed_loop(plant, f.system).A_cl();
    reals.push_back({{"name", f.name},
                     {"A", matrix_json(f.system.A())},
                     {"B", matrix_json(f.system.B())},
                     {"C", matrix_json(f.system.C())},
                     {"D", matrix_json(f.system.D())},
                     {"tf_max_rel_error", max_tf_error(f.system, tf_form)},
                     {"structure_residual", f.structure_residual},
                     {"nontrivial_parameters", nontrivial_parameters(f.system)},
                     {"closed_loop_poles",
                      poles_json(Eigen::EigenSolver<Eigen::MatrixXd>(Acl).eigenvalues())}});
  }
  out["realizations"] = reals;
  out["closed_loop_poles"] = reals[0]["closed_loop_poles"];
  return out;
}

std::string uh60_overview_markdown(const json& o) {
  std::ostringstream md;
  md << "# keel: UH-60 hover pitch-hold loop (`" << o["case"].get<std::string>() << "`)\n\n";
  md << "Plant (seed eqs. 15-16): states u (ft/s), q (rad/s), theta (rad); input B_lc; output "
        "theta.\n\n```\nA =\n"
     << matrix_block(o["plant"]["A"]) << "B^T =\n"
     << matrix_block(
            json::array({o["plant"]["B"][0][0], o["plant"]["B"][1][0], o["plant"]["B"][2][0]}))
     << "```\n\nOpen-loop plant poles: ";
  bool first = true;
  for (const auto& p : o["plant"]["poles"]) {
    md << (first ? "" : ", ") << pole_str(p);
    first = false;
  }
  md << "\n\nController (seed eq. 17, realized map theta -> B_lc): "
        "625 (s + 2)^2 / (s (s + 50)^2).\n\n";
  md << "## Realizations of the controller\n\n";
  md << "| form | max rel. TF error vs TF form | structure residual | entries not 0/+-1 |\n";
  md << "|---|---|---|---|\n";
  for (const auto& r : o["realizations"]) {
    md << "| " << r["name"].get<std::string>() << " | " << fmt(r["tf_max_rel_error"], 3) << " | "
       << fmt(r["structure_residual"], 3) << " | " << r["nontrivial_parameters"] << " |\n";
  }
  md << "\nTF error: max over 51 log-spaced frequencies in [0.01, 1000] rad/s. Structure "
        "residual: how far exact canonical entries moved A from the computed similarity.\n\n";
  for (const auto& r : o["realizations"]) {
    md << "### " << r["name"].get<std::string>() << "\n\n```\nX = [D C; B A]\nA =\n"
       << matrix_block(r["A"]) << "B =\n"
       << matrix_block(r["B"]) << "C =\n"
       << matrix_block(r["C"]) << "D =\n"
       << matrix_block(r["D"]) << "```\n\n";
  }
  md << "## Closed-loop poles (continuous)\n\n";
  for (const auto& p : o["closed_loop_poles"]) md << "- " << pole_str(p) << "\n";
  md << "\nEvery realization gives the same closed-loop poles (to rounding); how much each "
        "one's poles move when its coefficients are rounded is the subject of the fragility "
        "measures.\n";
  return md.str();
}

std::string uh60_overview_text(const json& o) {
  std::ostringstream t;
  t << "case " << o["case"].get<std::string>() << "\nplant poles:";
  for (const auto& p : o["plant"]["poles"]) t << "  " << pole_str(p);
  t << "\nclosed-loop poles:";
  for (const auto& p : o["closed_loop_poles"]) t << "  " << pole_str(p);
  t << "\nrealizations (max rel. TF error vs TF form, entries not 0/+-1):\n";
  for (const auto& r : o["realizations"]) {
    t << "  " << std::left << std::setw(54) << r["name"].get<std::string>() << std::right
      << std::setw(11) << fmt(r["tf_max_rel_error"], 2) << std::setw(4)
      << r["nontrivial_parameters"].get<int>() << "\n";
  }
  return t.str();
}

namespace {

// The file in every report folder keel writes: one line per other file, "NAME\tHASH\tSIZE" (HASH
// the 64-bit FNV-1a of its bytes in hex, SIZE in bytes; markers of keel 0.x list bare names).
constexpr const char* kReportMarker = ".keel-report";

std::string hex64(std::uint64_t h) {
  std::ostringstream os;
  os << std::hex << std::setw(16) << std::setfill('0') << h;
  return os.str();
}

std::string content_stamp(const std::string& bytes) {
  return hex64(fnv1a(bytes.data(), bytes.size())) + "\t" + std::to_string(bytes.size());
}

// The name of the kernel (pseudo) file system `p` is on (proc, sysfs, ...), or "" for any other.
std::string kernel_file_system(const std::filesystem::path& p) {
  struct statfs s;
  if (::statfs(p.c_str(), &s) != 0) return "";
  static const std::pair<unsigned long, const char*> kinds[] = {
      {0x9fa0UL, "proc"},          {0x62656572UL, "sysfs"},      {0x27e0ebUL, "cgroup"},
      {0x63677270UL, "cgroup2"},   {0x64626720UL, "debugfs"},    {0x73636673UL, "securityfs"},
      {0x1cd1UL, "devpts"},        {0x74726163UL, "tracefs"},    {0xcafe4a11UL, "bpf"},
      {0x6165676cUL, "pstore"},    {0x62656570UL, "configfs"},   {0xde5e81e4UL, "efivarfs"},
      {0xf97cff8cUL, "selinuxfs"}, {0x42494e4dUL, "binfmt_misc"}};
  for (const auto& [magic, name] : kinds) {
    if (static_cast<unsigned long>(s.f_type) == magic) return name;
  }
  return "";
}

std::string what_is(const std::filesystem::file_status& st) {
  namespace fs = std::filesystem;
  switch (st.type()) {
    case fs::file_type::directory:
      return "a folder";
    case fs::file_type::symlink:
      return "a symbolic link";
    case fs::file_type::regular:
      return "a file";
    default:
      return "a special file (device, FIFO or socket)";
  }
}

}  // namespace

void require_sample_time(double h) {
  if (!(h > 0.0) || !std::isfinite(h)) {
    throw InvalidArgument("--h: sample time " + std::to_string(h) +
                          " s, expected a positive number of seconds");
  }
}

void check_report_target(const std::filesystem::path& dir, const std::string& field) {
  namespace fs = std::filesystem;
  const fs::path target = fs::absolute(dir).lexically_normal();
  const std::string advice = "; move it away or choose another " + field;
  // Room for the hidden temporaries and the file names inside them (".NAME.tmp-STAMP/FILE").
  constexpr std::size_t kMaxPath = PATH_MAX - 256;
  if (target.string().size() > kMaxPath) {
    throw InvalidArgument(field + ": the report folder's path has " +
                          std::to_string(target.string().size()) + " characters, more than " +
                          std::to_string(kMaxPath) + " (PATH_MAX " + std::to_string(PATH_MAX) +
                          " less room for the files in it); choose a shorter " + field);
  }
  for (const fs::path& part : target.parent_path()) {
    if (part.string().size() > NAME_MAX) {
      throw InvalidArgument(
          field + ": a folder name in " + target.parent_path().string().substr(0, 80) + "... has " +
          std::to_string(part.string().size()) + " characters, more than NAME_MAX " +
          std::to_string(NAME_MAX) + "; choose another " + field);
    }
  }
  // The hidden temporaries beside it add 26 characters ("." ".tmp-" and a 20-digit stamp).
  if (target.filename().string().size() > 200) {
    throw InvalidArgument(target.string() + ": the folder name has " +
                          std::to_string(target.filename().string().size()) +
                          " characters, expected at most 200");
  }
  std::error_code ec;
  // The folder it goes into must be creatable and writable: its nearest existing ancestor is a
  // directory keel may write in, not on a kernel file system (/proc, /sys: root may "write"
  // there, and what it writes is not a file). Nothing is created for the test (creating and
  // removing missing folders raced with a concurrent run's test of the same ones).
  {
    fs::path p = target.parent_path();
    while (p != p.parent_path() && !fs::exists(fs::symlink_status(p, ec))) p = p.parent_path();
    const std::string kernel = kernel_file_system(p);
    if (!kernel.empty()) {
      throw InvalidArgument(field + ": " + target.parent_path().string() + " is on the kernel's " +
                            kernel + " file system, not a place for reports; choose another " +
                            field);
    }
    std::string problem;
    if (!fs::is_directory(p, ec)) {
      problem = std::strerror(ENOTDIR);
    } else if (access(p.c_str(), W_OK | X_OK) != 0) {
      problem = std::strerror(errno);
    }
    if (!problem.empty()) {
      throw InvalidArgument(target.parent_path().string() + ": cannot write a report there (" +
                            problem + "); choose another " + field);
    }
  }
  const fs::file_status st = fs::symlink_status(target, ec);
  if (ec || st.type() == fs::file_type::not_found) return;
  if (st.type() != fs::file_type::directory) {
    throw InvalidArgument(target.string() + ": exists and is " + what_is(st) +
                          ", not a report folder keel wrote" + advice);
  }
  // What keel wrote: name -> "HASH\tSIZE" (empty for a marker line without them).
  std::map<std::string, std::string> listed;
  const fs::file_status marker_status = fs::symlink_status(target / kReportMarker, ec);
  const bool marked = marker_status.type() == fs::file_type::regular;
  if (marked) {
    std::ifstream in(target / kReportMarker);
    for (std::string line; std::getline(in, line);) {
      const std::size_t tab = line.find('\t');
      listed[line.substr(0, tab)] = tab == std::string::npos ? "" : line.substr(tab + 1);
    }
  }
  for (const fs::directory_entry& e : fs::directory_iterator(target, ec)) {
    const std::string name = e.path().filename().string();
    const fs::file_status est = fs::symlink_status(e.path(), ec);
    if (name == kReportMarker && marked) continue;
    const auto it = listed.find(name);
    if (it == listed.end()) {
      throw InvalidArgument(
          target.string() + ": holds " + name +
          (marked ? ", which keel did not write" : " and is not a report folder keel wrote") +
          advice);
    }
    // Under the name of a file keel wrote: only that file, unchanged. A folder, a link or a
    // file with other bytes there is someone else's (replacing the report would delete it).
    if (est.type() != fs::file_type::regular) {
      throw InvalidArgument(target.string() + ": holds " + name + ", which is " + what_is(est) +
                            " where keel wrote a file" + advice);
    }
    if (!it->second.empty()) {
      // The size first (a file grown to gigabytes is not read), then the hash, in blocks.
      const std::string size = it->second.substr(it->second.find('\t') + 1);
      std::string stamp;
      if (std::to_string(fs::file_size(e.path(), ec)) == size) {
        std::ifstream in(e.path(), std::ios::binary);
        std::uint64_t h = kFnv1aOffset;
        char block[65536];
        while (in.read(block, sizeof block) || in.gcount() > 0) {
          h = fnv1a(block, static_cast<std::size_t>(in.gcount()), h);
        }
        stamp = hex64(h) + "\t" + size;
      }
      if (stamp != it->second) {
        throw InvalidArgument(target.string() + ": holds " + name +
                              ", which changed since keel wrote it" + advice);
      }
    }
  }
  if (ec) throw InvalidArgument(target.string() + ": cannot read the folder: " + ec.message());
}

void check_own_file(const std::filesystem::path& path, const std::string& signature,
                    const std::string& what, const std::string& field) {
  struct stat st;
  const std::string advice = "; move it away or choose another " + field;
  if (::lstat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) return;
    throw InvalidArgument(field + ": " + path.string() + ": cannot check " + what + " (" +
                          std::strerror(errno) + "); choose another " + field);
  }
  const std::string head = field + ": " + path.string() + " is ";
  if (S_ISLNK(st.st_mode)) {
    throw InvalidArgument(head + "a symbolic link, not " + what +
                          " keel wrote (keel does not follow it)" + advice);
  }
  if (!S_ISREG(st.st_mode)) {
    throw InvalidArgument(head + (S_ISDIR(st.st_mode) ? "a folder" : "a special file") + ", not " +
                          what + " keel wrote" + advice);
  }
  if (st.st_nlink > 1) {
    throw InvalidArgument(head + "a file with " + std::to_string(st.st_nlink) +
                          " hard links, not " + what + " keel wrote" + advice);
  }
  if (st.st_size == 0) return;  // nothing in it to lose (keel leaves one when killed at once)
  std::string start(signature.size(), '\0');
  const int fd = ::open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC | O_NONBLOCK);
  const ssize_t n = fd < 0 ? -1 : ::read(fd, start.data(), start.size());
  if (fd >= 0) ::close(fd);
  if (n != static_cast<ssize_t>(signature.size()) || start != signature) {
    throw InvalidArgument(head + "not " + what + " keel wrote (it does not start as one)" + advice);
  }
}

// The lock is an abstract Unix socket (Linux): a name bound in the kernel, not a file, so it
// leaves nothing behind in any folder, even when the process is killed, and needs no TMPDIR.
ReportLock::ReportLock(const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  // Symbolic links resolved, so that two spellings of one folder share the lock.
  fs::path key = fs::weakly_canonical(fs::absolute(dir), ec);
  if (ec) key = fs::absolute(dir).lexically_normal();
  const std::string target = key.string();
  const std::string name = "keel-report-lock-" + hex64(fnv1a(target.data(), target.size()));
  fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) return;  // no lock possible: run unguarded
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::memcpy(address.sun_path + 1, name.data(), name.size());  // sun_path[0] = 0: abstract
  const auto length = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + 1 + name.size());
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&address), length) != 0) {
    const int error = errno;
    ::close(fd_);
    fd_ = -1;
    if (error == EADDRINUSE) {
      throw InvalidArgument(target + ": another keel run is writing this report now; wait for " +
                            "it or choose another --out");
    }
  }
}

ReportLock::~ReportLock() {
  if (fd_ >= 0) ::close(fd_);  // closing releases the name
}

void write_files_atomically(const std::filesystem::path& dir,
                            const std::map<std::string, std::string>& given) {
  namespace fs = std::filesystem;
  const fs::path target = fs::absolute(dir).lexically_normal();
  check_report_target(target);
  // Plots that could not be drawn (render_gnuplot): every Markdown page says so and why.
  std::map<std::string, std::string> noted;
  const auto missing = given.find(kPlotsMissing);
  if (missing != given.end()) {
    noted = given;
    for (auto& [name, contents] : noted) {
      if (name.size() > 3 && name.compare(name.size() - 3, 3, ".md") == 0) {
        contents += "\n> **Plots not drawn.** " + missing->second + "\n";
      }
    }
  }
  const std::map<std::string, std::string>& files = missing != given.end() ? noted : given;
  const fs::path parent = target.parent_path();
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) throw std::runtime_error(parent.string() + ": cannot create directory: " + ec.message());
  const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
  // Hidden sibling names; built with append (GCC 12 -O3 warns falsely on "." + string).
  auto sibling = [&](const char* kind) {
    std::string name(".");
    name.append(target.filename().string()).append(kind).append(std::to_string(stamp));
    return parent / name;
  };
  const fs::path tmp = sibling(".tmp-");
  fs::create_directory(tmp, ec);
  if (ec) throw std::runtime_error(tmp.string() + ": cannot create directory: " + ec.message());
  try {
    for (const auto& [name, contents] : files) {
      std::ofstream f(tmp / name, std::ios::binary);
      f << contents;
      f.close();
      if (!f) throw std::runtime_error((tmp / name).string() + ": write failed");
    }
    {
      std::ofstream marker(tmp / kReportMarker, std::ios::binary);
      for (const auto& [name, contents] : files) {
        marker << name << "\t" << content_stamp(contents) << "\n";
      }
      marker.close();
      if (!marker) throw std::runtime_error((tmp / kReportMarker).string() + ": write failed");
    }
    const bool had_old = fs::exists(fs::symlink_status(target, ec));
    // Linux: swap the two folders in one step, so that `dir` always holds a complete report
    // (the old or the new one), even if the process is killed right here.
    if (had_old &&
        renameat2(AT_FDCWD, tmp.c_str(), AT_FDCWD, target.c_str(), RENAME_EXCHANGE) == 0) {
      fs::remove_all(tmp, ec);  // now the previous report
      return;
    }
    const fs::path old = sibling(".old-");
    if (had_old) fs::rename(target, old);
    try {
      fs::rename(tmp, target);
    } catch (...) {
      if (had_old) fs::rename(old, target, ec);  // put the previous report back
      throw;
    }
    fs::remove_all(old, ec);
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
}

}  // namespace keel::studies
