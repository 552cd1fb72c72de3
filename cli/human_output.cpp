#include "cli/human_output.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <vector>

namespace mecanumd::cli {
namespace {

using nlohmann::json;

// Fixed-point with `decimals` digits; rounding noise never shows as "-0.0000".
std::string Fixed(double v, int decimals = 4) {
  if (std::abs(v) < 0.5 * std::pow(10.0, -decimals)) v = 0.0;
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

// Shortest faithful form for single values in sentences ("0.769231").
std::string Short(double v) {
  if (std::abs(v) < 1e-12) v = 0.0;
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string Twist(const json& t) {
  return "wz = " + Short(t["wz_rad_s"]) + " rad/s, vx = " + Short(t["vx_m_s"]) + " m/s, vy = " + Short(t["vy_m_s"]) + " m/s";
}

std::string Names(const json& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n.get<std::string>();
  return s.empty() ? "none" : s;
}

// Columns: the first left-aligned (names), the others right-aligned (numbers)
// unless listed in `text_columns` (lists of names, markers).
class Table {
 public:
  explicit Table(std::vector<std::string> header, std::vector<std::size_t> text_columns = {})
      : text_columns_(std::move(text_columns)) {
    rows_.push_back(std::move(header));
  }
  void Add(std::vector<std::string> row) { rows_.push_back(std::move(row)); }
  [[nodiscard]] std::string Render() const {
    std::vector<std::size_t> width;
    for (const auto& row : rows_) {
      width.resize(std::max(width.size(), row.size()), 0);
      for (std::size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
    }
    std::ostringstream os;
    for (const auto& row : rows_) {
      std::string line;
      for (std::size_t c = 0; c < row.size(); ++c) {
        const std::string pad(width[c] - row[c].size(), ' ');
        const bool text = c == 0 || std::find(text_columns_.begin(), text_columns_.end(), c) != text_columns_.end();
        line += (c == 0 ? "" : "  ") + (text ? row[c] + pad : pad + row[c]);
      }
      while (!line.empty() && line.back() == ' ') line.pop_back();
      os << line << '\n';
    }
    return os.str();
  }

 private:
  std::vector<std::size_t> text_columns_;
  std::vector<std::vector<std::string>> rows_;
};

std::string Header(const json& r) {
  return "robot " + r["robot"].get<std::string>() + " (" + r["config"].get<std::string>() + "), " +
         std::to_string(r["wheel_count"].get<int>()) + " wheels\n";
}

std::string Inverse(const json& r) {
  std::ostringstream os;
  os << Header(r);
  if (r["frame"] == "world") {
    os << "request twist_W: " << Twist(r["request"]["twist_W"]) << "  at theta = " << Short(r["theta_rad"]) << " rad\n";
    os << "      = twist_B: " << Twist(r["request"]["twist_B"]) << "\n\n";
  } else {
    os << "request twist_B: " << Twist(r["request"]["twist_B"]) << "\n\n";
  }
  Table t({"wheel", "raw_rad_s", "saturated_rad_s", "limit_rad_s", ""}, {4});
  for (const auto& w : r["wheels"]) {
    const bool limiting = r["limiting_wheel"].is_string() && r["limiting_wheel"] == w["name"];
    t.Add({w["name"], Fixed(w["raw_rad_s"]), Fixed(w["saturated_rad_s"]), Fixed(w["limit_rad_s"]), limiting ? "<- limiting" : ""});
  }
  os << t.Render() << '\n';
  if (r["limiting_wheel"].is_null()) {
    os << "scale k = 1 (every wheel within its limit; no limiting wheel)\n";
  } else {
    os << "scale k = " << Short(r["scale"]) << " (limiting wheel: " << r["limiting_wheel"].get<std::string>() << ")\n";
  }
  os << "saturated twist_B: " << Twist(r["saturated"]["twist_B"]) << '\n';
  if (r["saturated"].contains("twist_W")) os << "saturated twist_W: " << Twist(r["saturated"]["twist_W"]) << '\n';
  return os.str();
}

std::string Forward(const json& r) {
  std::ostringstream os;
  os << Header(r) << '\n';
  Table t({"wheel", "speed_rad_s", "residual_rad_s"});
  for (const auto& w : r["wheels"]) t.Add({w["name"], Fixed(w["speed_rad_s"]), Fixed(w["residual_rad_s"], 6)});
  os << t.Render() << '\n';
  os << "twist_B: " << Twist(r["twist_B"]) << '\n';
  os << "residual |u - H(0) V_b| = " << Short(r["residual_norm_rad_s"]) << " rad/s ("
     << (r["consistent"].get<bool>() ? "consistent: the wheels agree" : "inconsistent: some wheels slip") << ")\n";
  return os.str();
}

std::string MaxTwist(const json& r) {
  std::ostringstream os;
  os << Header(r);
  os << "direction_B: " << Twist(r["direction_B"]) << "\n\n";
  Table t({"wheel", "speed_rad_s", "limit_rad_s", ""}, {3});
  for (const auto& w : r["wheels"]) {
    const auto& lim = r["limiting_wheels"];
    const bool binding = std::find(lim.begin(), lim.end(), w["name"]) != lim.end();
    t.Add({w["name"], Fixed(w["speed_rad_s"]), Fixed(w["limit_rad_s"]), binding ? "<- binding" : ""});
  }
  os << t.Render() << '\n';
  os << "largest scale k = " << Short(r["scale"]) << '\n';
  os << "max twist_B: " << Twist(r["twist_B"]) << '\n';
  os << "binding wheels: " << Names(r["limiting_wheels"]) << '\n';
  return os.str();
}

std::string Region(const json& r) {
  std::ostringstream os;
  os << Header(r);
  os << "feasible (vx, vy) at wz = " << Short(r["wz_rad_s"]) << " rad/s";
  if (!r["max_abs_wz_rad_s"].is_null()) os << " (|wz| <= " << Short(r["max_abs_wz_rad_s"]) << " rad/s)";
  os << '\n';
  if (r["empty"].get<bool>()) {
    os << "empty: the yaw rate alone exceeds the limit of " << Names(r["wheels_over_limit"]) << '\n';
    return os.str();
  }
  os << r["vertices"].size() << " vertices, counter-clockwise:\n\n";
  Table t({"#", "vx_m_s", "vy_m_s", "wheels_at_limit"}, {3});
  int i = 1;
  for (const auto& v : r["vertices"]) t.Add({std::to_string(i++), Fixed(v["vx_m_s"]), Fixed(v["vy_m_s"]), Names(v["limiting_wheels"])});
  os << t.Render();
  return os.str();
}

std::string Info(const json& r) {
  std::ostringstream os;
  os << Header(r);
  if (!r["description"].get<std::string>().empty()) os << r["description"].get<std::string>() << '\n';
  os << '\n';
  Table w({"wheel", "x_m", "y_m", "beta_deg", "gamma_deg", "radius_m", "limit_rad_s"});
  for (const auto& x : r["wheels"]) {
    w.Add({x["name"], Fixed(x["x_m"]), Fixed(x["y_m"]), Fixed(x["beta_deg"], 2), Fixed(x["gamma_deg"], 2), Fixed(x["radius_m"]),
           Fixed(x["max_wheel_speed_rad_s"], 2)});
  }
  os << w.Render() << '\n';
  os << "H(0) (rad/s of each wheel per unit twist; paper eq. 12, 14):\n";
  Table h({"wheel", "wz", "vx", "vy"});
  for (std::size_t i = 0; i < r["H"].size(); ++i) {
    const auto& row = r["H"][i];
    h.Add({r["wheels"][i]["name"], Fixed(row[0]), Fixed(row[1]), Fixed(row[2])});
  }
  os << h.Render() << '\n';
  os << "F = H(0)^+ (twist per rad/s of each wheel):\n";
  std::vector<std::string> header{""};
  for (const auto& x : r["wheels"]) header.push_back(x["name"]);
  Table f(header);
  const char* comp[] = {"wz", "vx", "vy"};
  for (std::size_t c = 0; c < 3; ++c) {
    std::vector<std::string> row{comp[c]};
    for (const auto& v : r["F"][c]) row.push_back(Fixed(v, 6));
    f.Add(row);
  }
  os << f.Render() << '\n';
  std::string sv;
  for (const auto& s : r["singular_values"]) sv += (sv.empty() ? "" : ", ") + Short(s);
  os << "rank " << r["rank"].get<int>() << " (singular values " << sv << ")\n";
  return os.str();
}

}  // namespace

std::string RenderHuman(const json& report) {
  const std::string command = report["command"];
  if (command == "inverse") return Inverse(report);
  if (command == "forward") return Forward(report);
  if (command == "max-twist") return MaxTwist(report);
  if (command == "region") return Region(report);
  return Info(report);
}

}  // namespace mecanumd::cli
