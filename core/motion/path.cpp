#include "core/motion/path.hpp"

#include "core/kinematics/odometry.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace mecanumd::motion {
namespace {

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string WaypointField(std::size_t i, const char* leaf) {
  return "waypoints/" + std::to_string(i) + (leaf[0] != '\0' ? std::string("/") + leaf : std::string());
}

// sin(x)/x, exact near 0.
double Sinc(double x) { return std::abs(x) < 1e-6 ? 1.0 - x * x / 6.0 : std::sin(x) / x; }

struct Corner {
  double tangent_m{0.0};  // distance from the corner to each tangent point (0: no arc)
  double radius_m{0.0};
  double turn_rad{0.0};   // signed turning angle (CCW +)
  bool sharp{false};      // the direction jumps here: the robot stops
};

}  // namespace

Path Path::Build(const Pose2d& start_WB, const PathRequest& request) {
  if (!std::isfinite(start_WB.x_m) || !std::isfinite(start_WB.y_m) || !std::isfinite(start_WB.theta_rad)) {
    throw MotionError("invalid_state", "", "The odometry pose is not finite; reset it before planning.");
  }
  const auto& wps = request.waypoints;
  if (wps.empty()) throw MotionError("missing_field", "waypoints", "\"waypoints\" needs at least one waypoint.");
  if (wps.size() > kMaxWaypoints) {
    throw MotionError("too_many_waypoints", "waypoints",
                      "At most " + std::to_string(kMaxWaypoints) + " waypoints are allowed, got " + std::to_string(wps.size()) + ".");
  }
  if (!std::isfinite(request.corner_tolerance_m) || request.corner_tolerance_m < 0.0 ||
      request.corner_tolerance_m > kMaxCornerTolerance_m) {
    throw MotionError("out_of_range", "corner_tolerance_m",
                      "corner_tolerance_m must be between 0 and " + Num(kMaxCornerTolerance_m) + " m, got " +
                          Num(request.corner_tolerance_m) + ".");
  }
  for (std::size_t i = 0; i < wps.size(); ++i) {
    if (!std::isfinite(wps[i].x_m)) throw MotionError("not_finite", WaypointField(i, "x_m"), WaypointField(i, "x_m") + " must be a finite number.");
    if (!std::isfinite(wps[i].y_m)) throw MotionError("not_finite", WaypointField(i, "y_m"), WaypointField(i, "y_m") + " must be a finite number.");
    if (wps[i].theta_rad) {
      if (!std::isfinite(*wps[i].theta_rad)) {
        throw MotionError("not_finite", WaypointField(i, "theta_rad"), WaypointField(i, "theta_rad") + " must be a finite number.");
      }
      if (request.heading != HeadingMode::kWaypoints) {
        throw MotionError("not_allowed", WaypointField(i, "theta_rad"),
                          WaypointField(i, "theta_rad") + " is used only with \"heading\": \"waypoints\"; with \"path\" or \"fixed\" the heading is not taken from the waypoints.");
      }
    }
  }

  Path path;
  const double phi0 = start_WB.theta_rad;
  std::vector<Eigen::Vector2d> points;
  points.emplace_back(start_WB.x_m, start_WB.y_m);
  for (const Waypoint& w : wps) points.emplace_back(w.x_m, w.y_m);
  const std::size_t n = wps.size();  // segments

  // One waypoint at the start position: a turn in place (or nothing at all).
  if (n == 1 && (points[1] - points[0]).norm() < kMinPathLength_m) {
    const double target = wps[0].theta_rad ? phi0 + WrapAngle(*wps[0].theta_rad - phi0) : phi0;
    const double turn = target - phi0;
    if (std::abs(turn) < kMinRotation_rad) {
      throw MotionError("zero_length", "waypoints",
                        "The path through \"waypoints\" has zero length and no rotation: the goal is where the robot already is (within " +
                            Num(kMinPathLength_m) + " m and " + Num(kMinRotation_rad) + " rad).");
    }
    Piece p;
    p.kind = PieceKind::kTurnInPlace;
    p.length = std::abs(turn);
    p.p0 = points[0];
    path.pieces_.push_back(p);
    const double slope = turn > 0 ? 1.0 : -1.0;
    path.heading_.push_back(HeadingSegment{0.0, p.length, phi0, target, slope, slope});
    path.length_ = p.length;
    path.waypoint_s_ = {p.length};
    path.stop_points_ = {0.0, p.length};
    path.breakpoints_ = {0.0, p.length};
    return path;
  }

  std::vector<double> seg_len(n + 1, 0.0);
  std::vector<Eigen::Vector2d> seg_dir(n + 1, Eigen::Vector2d::Zero());
  for (std::size_t k = 1; k <= n; ++k) {
    const Eigen::Vector2d d = points[k] - points[k - 1];
    seg_len[k] = d.norm();
    const double min_len = n == 1 ? kMinPathLength_m : kMinWaypointSpacing_m;
    if (seg_len[k] < min_len) {
      throw MotionError("waypoint_too_close", WaypointField(k - 1, ""),
                        WaypointField(k - 1, "") + " is " + Num(seg_len[k]) + " m from the " +
                            (k == 1 ? std::string("robot's position") : "previous waypoint") + "; consecutive points must be at least " +
                            Num(min_len) + " m apart.");
    }
    seg_dir[k] = d / seg_len[k];
  }

  // Corner blends at the inner points 1..n-1.
  std::vector<Corner> corners(n + 1);
  for (std::size_t k = 1; k < n; ++k) {
    const Eigen::Vector2d& d1 = seg_dir[k];
    const Eigen::Vector2d& d2 = seg_dir[k + 1];
    const double cross = d1.x() * d2.y() - d1.y() * d2.x();
    const double turn = std::atan2(cross, d1.dot(d2));
    const double alpha = std::abs(turn);
    Corner& c = corners[k];
    c.turn_rad = turn;
    if (alpha < 1e-9) continue;  // collinear: nothing to blend
    if (request.corner_tolerance_m == 0.0 || alpha > std::numbers::pi - 1e-6) {
      c.sharp = true;
      continue;
    }
    const double half = alpha / 2.0;
    // Arc tangent to both segments: its distance from the corner is R (1/cos(a/2) - 1).
    const double r_tol = request.corner_tolerance_m / (1.0 / std::cos(half) - 1.0);
    double tangent = r_tol * std::tan(half);
    tangent = std::min({tangent, 0.5 * seg_len[k], 0.5 * seg_len[k + 1]});
    c.tangent_m = tangent;
    c.radius_m = tangent / std::tan(half);
    if (c.radius_m < 1e-6) {
      c.tangent_m = 0.0;
      c.sharp = true;
    }
  }

  // Pieces: line, arc, line, ... with a turn in place at sharp corners in kPath mode.
  double s = 0.0;
  auto add_turn = [&](const Eigen::Vector2d& at, double from_dir, double to_dir) {
    const double turn = WrapAngle(to_dir - from_dir);
    if (std::abs(turn) < 1e-12) return;
    Piece p;
    p.kind = PieceKind::kTurnInPlace;
    p.s0 = s;
    p.length = std::abs(turn);
    p.p0 = at;
    p.direction_rad = turn;  // signed turn, read by the heading builder below
    path.pieces_.push_back(p);
    path.stop_points_.push_back(s);
    s += p.length;
    path.stop_points_.push_back(s);
  };
  for (std::size_t k = 1; k <= n; ++k) {
    const double dir = std::atan2(seg_dir[k].y(), seg_dir[k].x());
    const double start_cut = corners[k - 1].tangent_m;
    const double end_cut = k < n ? corners[k].tangent_m : 0.0;
    const double line_len = seg_len[k] - start_cut - end_cut;
    if (line_len > 1e-12) {
      Piece p;
      p.kind = PieceKind::kLine;
      p.s0 = s;
      p.length = line_len;
      p.p0 = points[k - 1] + start_cut * seg_dir[k];
      p.direction_rad = dir;
      path.pieces_.push_back(p);
      s += line_len;
    }
    if (k == n) {
      path.waypoint_s_.push_back(s);
      break;
    }
    const Corner& c = corners[k];
    if (c.tangent_m > 0.0) {
      Piece p;
      p.kind = PieceKind::kArc;
      p.s0 = s;
      p.length = c.radius_m * std::abs(c.turn_rad);
      p.p0 = points[k] - c.tangent_m * seg_dir[k];
      p.direction_rad = dir;
      p.curvature = (c.turn_rad > 0 ? 1.0 : -1.0) / c.radius_m;
      path.pieces_.push_back(p);
      path.waypoint_s_.push_back(s + 0.5 * p.length);
      s += p.length;
    } else if (c.sharp) {
      path.stop_points_.push_back(s);
      path.waypoint_s_.push_back(s);
      if (request.heading == HeadingMode::kPath) {
        add_turn(points[k], dir, std::atan2(seg_dir[k + 1].y(), seg_dir[k + 1].x()));
      }
    } else {
      path.waypoint_s_.push_back(s);  // collinear
    }
  }
  path.length_ = s;

  // Heading phi(s).
  switch (request.heading) {
    case HeadingMode::kFixed:
      path.heading_.push_back(HeadingSegment{0.0, s, phi0, phi0, 0.0, 0.0});
      break;
    case HeadingMode::kWaypoints: {
      // Keys (s, phi), unwrapped to the shortest turn from the previous key;
      // slopes: 0 at the ends and where the heading turns back, else the
      // harmonic mean of the neighbouring secants (monotone, C1).
      std::vector<double> key_s{0.0};
      std::vector<double> key_phi{phi0};
      for (std::size_t i = 0; i < n; ++i) {
        const double prev = key_phi.back();
        key_s.push_back(path.waypoint_s_[i]);
        key_phi.push_back(wps[i].theta_rad ? prev + WrapAngle(*wps[i].theta_rad - prev) : prev);
      }
      std::vector<double> slope(key_s.size(), 0.0);
      for (std::size_t i = 1; i + 1 < key_s.size(); ++i) {
        const double a = (key_phi[i] - key_phi[i - 1]) / (key_s[i] - key_s[i - 1]);
        const double b = (key_phi[i + 1] - key_phi[i]) / (key_s[i + 1] - key_s[i]);
        slope[i] = (a * b <= 0.0) ? 0.0 : 2.0 / (1.0 / a + 1.0 / b);
      }
      for (std::size_t i = 0; i + 1 < key_s.size(); ++i) {
        path.heading_.push_back(HeadingSegment{key_s[i], key_s[i + 1], key_phi[i], key_phi[i + 1], slope[i], slope[i + 1]});
      }
      break;
    }
    case HeadingMode::kPath: {
      // Face along the travel direction, turning from one segment's direction
      // to the next between the segments' midpoints (one cubic with zero end
      // slopes across each blended corner): the yaw rate spreads over about a
      // segment instead of the short arc, so the heading does not demand
      // more of the wheels than the translation. At a sharp corner the robot
      // turns in place (the lines hold their direction up to it).
      double cur_s = 0.0;
      double cur_phi = phi0;
      for (std::size_t i = 0; i < path.pieces_.size(); ++i) {
        const Piece& p = path.pieces_[i];
        const double end = p.s0 + p.length;
        if (p.kind == PieceKind::kLine) {
          const double target = cur_phi + WrapAngle(p.direction_rad - cur_phi);
          const bool hold_to_end = i + 1 == path.pieces_.size() || path.pieces_[i + 1].kind == PieceKind::kTurnInPlace;
          // After a turn in place the heading is already the direction: hold it.
          const double mid = (cur_s == p.s0 && target == cur_phi) ? p.s0 : p.s0 + 0.5 * p.length;
          if (mid > cur_s) path.heading_.push_back(HeadingSegment{cur_s, mid, cur_phi, target, 0.0, 0.0});
          cur_s = std::max(cur_s, mid);
          cur_phi = target;
          if (hold_to_end && end > cur_s) {
            path.heading_.push_back(HeadingSegment{cur_s, end, cur_phi, cur_phi, 0.0, 0.0});
            cur_s = end;
          }
        } else if (p.kind == PieceKind::kTurnInPlace) {
          const double target = cur_phi + p.direction_rad;
          const double slope = p.direction_rad > 0 ? 1.0 : -1.0;
          path.heading_.push_back(HeadingSegment{p.s0, end, cur_phi, target, slope, slope});
          cur_phi = target;
          cur_s = end;
        }
        // kArc: covered by the transition that ends at the next line's midpoint.
      }
      break;
    }
  }

  for (const Piece& p : path.pieces_) {
    path.breakpoints_.push_back(p.s0);
    path.breakpoints_.push_back(p.s0 + p.length);
  }
  for (const HeadingSegment& h : path.heading_) {
    path.breakpoints_.push_back(h.s0);
    path.breakpoints_.push_back(h.s1);
  }
  std::sort(path.breakpoints_.begin(), path.breakpoints_.end());
  std::vector<double> unique;
  for (double b : path.breakpoints_) {
    if (unique.empty() || b - unique.back() > 1e-9) unique.push_back(b);
  }
  path.breakpoints_ = unique;
  std::sort(path.stop_points_.begin(), path.stop_points_.end());
  return path;
}

std::size_t Path::FindPiece(double s, bool from_left) const {
  // The last piece whose start is below s (from_left) or at most s.
  std::size_t lo = 0;
  for (std::size_t hi = pieces_.size(); hi - lo > 1;) {
    const std::size_t mid = (lo + hi) / 2;
    if (from_left ? pieces_[mid].s0 < s : pieces_[mid].s0 <= s) lo = mid; else hi = mid;
  }
  return lo;
}

std::size_t Path::FindHeading(double s, bool from_left) const {
  std::size_t lo = 0;
  for (std::size_t hi = heading_.size(); hi - lo > 1;) {
    const std::size_t mid = (lo + hi) / 2;
    if (from_left ? heading_[mid].s0 < s : heading_[mid].s0 <= s) lo = mid; else hi = mid;
  }
  return lo;
}

PathPoint Path::Eval(double s, bool from_left) const {
  s = std::clamp(s, 0.0, length_);
  PathPoint out;
  const Piece& p = pieces_[FindPiece(s, from_left)];
  const double sigma = std::clamp(s - p.s0, 0.0, p.length);
  switch (p.kind) {
    case PieceKind::kLine: {
      const Eigen::Vector2d d(std::cos(p.direction_rad), std::sin(p.direction_rad));
      out.q.tail<2>() = p.p0 + sigma * d;
      out.dq.tail<2>() = d;
      break;
    }
    case PieceKind::kArc: {
      // Chord of length sigma*sinc(k sigma/2) at the mean direction: stable for tiny curvature.
      const double half = 0.5 * p.curvature * sigma;
      const double chord = sigma * Sinc(half);
      const double mid_dir = p.direction_rad + half;
      const double dir = p.direction_rad + p.curvature * sigma;
      out.q.tail<2>() = p.p0 + chord * Eigen::Vector2d(std::cos(mid_dir), std::sin(mid_dir));
      out.dq.tail<2>() = Eigen::Vector2d(std::cos(dir), std::sin(dir));
      out.ddq.tail<2>() = p.curvature * Eigen::Vector2d(-std::sin(dir), std::cos(dir));
      break;
    }
    case PieceKind::kTurnInPlace:
      out.q.tail<2>() = p.p0;
      break;
  }

  const HeadingSegment& h = heading_[FindHeading(s, from_left)];
  const double len = h.s1 - h.s0;
  if (len <= 0.0) {
    out.q[0] = h.phi1;
    return out;
  }
  const double t = std::clamp((s - h.s0) / len, 0.0, 1.0);
  const double t2 = t * t;
  const double t3 = t2 * t;
  // Cubic Hermite basis and its derivatives in t.
  out.q[0] = (2 * t3 - 3 * t2 + 1) * h.phi0 + (t3 - 2 * t2 + t) * len * h.slope0 + (-2 * t3 + 3 * t2) * h.phi1 +
             (t3 - t2) * len * h.slope1;
  out.dq[0] = ((6 * t2 - 6 * t) * h.phi0 + (-6 * t2 + 6 * t) * h.phi1) / len + (3 * t2 - 4 * t + 1) * h.slope0 +
              (3 * t2 - 2 * t) * h.slope1;
  out.ddq[0] = ((12 * t - 6) * h.phi0 + (-12 * t + 6) * h.phi1) / (len * len) +
               ((6 * t - 4) * h.slope0 + (6 * t - 2) * h.slope1) / len;
  return out;
}

}  // namespace mecanumd::motion
