#include "studies/gnuplot.hpp"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <random>
#include <sstream>
#include <stdexcept>

namespace keel::studies {

namespace {

std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) {
    std::string msg("cannot read ");
    msg += p.string();
    throw std::runtime_error(msg);
  }
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

}  // namespace

void render_gnuplot(std::map<std::string, std::string>& files, const std::string& script,
                    const std::vector<std::string>& pngs) {
  // Render in a private temporary folder.
  std::mt19937_64 rng(std::random_device{}());
  std::string folder("keel-gnuplot-");
  folder += std::to_string(rng());
  const std::filesystem::path tmp = std::filesystem::temp_directory_path() / folder;
  std::filesystem::create_directories(tmp);
  for (const auto& [name, text] : files) std::ofstream(tmp / name, std::ios::binary) << text;
  std::ostringstream cmd;
  cmd << "cd '" << tmp.string() << "' && gnuplot '" << script << "' > gnuplot.log 2>&1";
  const int rc = std::system(cmd.str().c_str());
  if (rc != 0) {
    const std::string log = read_file(tmp / "gnuplot.log");
    std::filesystem::remove_all(tmp);
    std::ostringstream msg;
    msg << "gnuplot failed (exit " << rc << "): " << log.substr(0, log.find('\n'));
    throw std::runtime_error(msg.str());
  }
  try {
    for (const std::string& png : pngs) files[png] = read_file(tmp / png);
  } catch (...) {
    std::filesystem::remove_all(tmp);
    throw;
  }
  std::filesystem::remove_all(tmp);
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
