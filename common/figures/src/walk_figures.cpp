#include "gaitsweep/figures/walk_figures.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "gaitsweep/figures/plot.hpp"
#include "gaitsweep/model/dynamics.hpp"

namespace gaitsweep::figures {
namespace {

using Vec2 = Eigen::Vector2d;
using Vec6 = Eigen::Matrix<double, 6, 1>;

void needLog(const std::string& path, const sim::RolloutResult& r) {
  if (r.log.empty()) throw std::invalid_argument("'" + path + "': the rollout kept no log to draw");
}

/// The stick figure's points in the world: per leg (stance first) heel, toe, ankle, knee, hip;
/// then the base and a point up the trunk.
struct Pose {
  std::array<std::array<Vec2, 5>, 2> legs;
  Vec2 base, trunk;
};

/// Joint positions relative to the base depend only on q: the stance-rooted kinematics of q,
/// moved rigidly so that the base has the world pose `base` (x, z, pitch).
Pose poseOf(const model::Model& m, model::Data& d, const std::array<double, 6>& q_model, int stance_leg,
            const Eigen::Vector3d& base) {
  Vec6 q;
  for (int j = 0; j < 6; ++j) q[j] = q_model[stance_leg == 0 ? j : m.leg_swap[j]];
  model::forwardKinematics<double>(m, d, q, Vec6::Zero(), Vec6::Zero());
  const int b = model::body::kBase;
  const double dth = base[2] - d.theta[b];
  const double c = std::cos(dth), s = std::sin(dth);
  const Vec2 pb = d.p[b];
  const auto world = [&](const Vec2& p) {
    const Vec2 r = p - pb;
    return Vec2(c * r.x() + s * r.y() + base[0], -s * r.x() + c * r.y() + base[1]);
  };
  Pose out;
  out.legs[0] = {world({m.sole.heel_x, 0.0}), world({m.sole.toe_x, 0.0}), world(d.p[0]), world(d.p[1]), world(d.p[2])};
  out.legs[1] = {world(d.swing_heel), world(d.swing_toe), world(d.p[6]), world(d.p[5]), world(d.p[4])};
  out.base = world(pb);
  const double cb = std::cos(d.theta[b]), sb = std::sin(d.theta[b]);
  out.trunk = world(pb + Vec2(sb * 0.35, cb * 0.35));  // 0.35 m up the base's z axis
  return out;
}

}  // namespace

void writeWalkPlot(const std::string& path, const model::Model& m, const plan::WalkPlan& plan,
                   const sim::RolloutResult& r) {
  needLog(path, r);
  Figure f;
  char title[160];
  std::snprintf(title, sizeof title, "Walk of %zu steps: %s", plan.steps.size(),
                r.walked ? "walked" : r.fell ? "fell" : "did not walk");
  f.title = title;
  Panel zmp;
  zmp.title = "Centre of pressure, relative to the stance foot (planned ZMP vs simulated CoP)";
  zmp.x_label = "t (s)";
  zmp.y_label = "x (m)";
  Series planned{"planned ZMP", {}, {}, {0.84, 0.15, 0.16}, false, 1.8, false};
  Series simulated{"simulated CoP", {}, {}, {0.12, 0.47, 0.71}, false, 1.2, false};
  for (const sim::LogRow& row : r.log) {
    planned.x.push_back(row.t);
    planned.y.push_back(row.zmp_plan - row.x0);
    simulated.x.push_back(row.t);
    simulated.y.push_back(row.cop_sim - row.x0);
  }
  zmp.series = {simulated, planned};
  zmp.horizontal = {{m.sole.heel_x, "heel edge", {0.1, 0.1, 0.1}, true}, {m.sole.toe_x, "toe edge", {0.1, 0.1, 0.1}, true}};
  for (const plan::WalkStep& s : plan.steps) zmp.vertical.push_back(s.start_s);

  Panel joints;
  joints.title = "Joint angles: planned (dashed) and simulated";
  joints.x_label = "t (s)";
  joints.y_label = "q (rad)";
  for (int j = 0; j < 6; ++j) {
    Series sim_q{m.joint_names[j], {}, {}, palette(j), false, 1.4, false};
    Series plan_q{"", {}, {}, palette(j), true, 1.2, false};
    for (const sim::LogRow& row : r.log) {
      sim_q.x.push_back(row.t);
      sim_q.y.push_back(row.q_sim[j]);
      plan_q.x.push_back(row.t);
      plan_q.y.push_back(row.q_plan[j]);
    }
    joints.series.push_back(std::move(plan_q));
    joints.series.push_back(std::move(sim_q));
  }
  joints.vertical = zmp.vertical;
  f.panels = {zmp, joints};
  writePng(path, f);
}

void writeWalkAnimation(const std::string& path, const model::Model& m, const plan::WalkPlan& plan,
                        const sim::RolloutResult& r) {
  needLog(path, r);
  constexpr double kFps = 25.0, kScale = 220.0;  // px per m
  constexpr double kPanelW = 420.0, kPanelH = 340.0, kGroundY = 305.0;
  // Frames: the log row nearest every 1/25 s.
  std::vector<std::size_t> frames;
  for (double t = r.log.front().t;; t += 1.0 / kFps) {
    std::size_t i = frames.empty() ? 0 : frames.back();
    while (i + 1 < r.log.size() && r.log[i + 1].t <= t + 1e-9) ++i;
    frames.push_back(i);
    if (i + 1 >= r.log.size() || t > r.log.back().t) break;
  }
  const double duration = std::max(1.0 / kFps, static_cast<double>(frames.size()) / kFps);
  model::Data d(m);

  std::ostringstream svg;
  svg.precision(4);
  svg << std::fixed;
  const auto X = [&](double x) { return x * kScale; };
  const auto Y = [&](double z) { return kGroundY - z * kScale; };
  // Per panel: the points of each polyline per frame, the dots' x, the camera.
  struct Track {
    std::string legs[2], feet[2], trunk;
    std::string dot_x, dot_on, ref_x;
  };
  Track tracks[2];
  std::string camera;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const sim::LogRow& row = r.log[frames[k]];
    const int stance = row.step % 2;
    const char* sep = k + 1 < frames.size() ? ";" : "";
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.2f 0%s", kPanelW / 2 - X(row.base_plan[0]), sep);
    camera += buf;
    for (int panel = 0; panel < 2; ++panel) {
      const Pose pose = poseOf(m, d, panel == 0 ? row.q_plan : row.q_sim, stance,
                               panel == 0 ? row.base_plan : row.base_sim);
      Track& t = tracks[panel];
      for (int leg = 0; leg < 2; ++leg) {
        const auto& p = pose.legs[leg];
        std::ostringstream a, b;
        a.precision(1);
        b.precision(1);
        a << std::fixed << X(p[2].x()) << ',' << Y(p[2].y()) << ' ' << X(p[3].x()) << ',' << Y(p[3].y()) << ' '
          << X(p[4].x()) << ',' << Y(p[4].y()) << sep;
        b << std::fixed << X(p[0].x()) << ',' << Y(p[0].y()) << ' ' << X(p[1].x()) << ',' << Y(p[1].y()) << ' '
          << X(p[2].x()) << ',' << Y(p[2].y()) << sep;
        // Legs by the model's leg (colour stays with the leg across steps).
        const int model_leg = stance == 0 ? leg : 1 - leg;
        t.legs[model_leg] += a.str();
        t.feet[model_leg] += b.str();
      }
      std::ostringstream tr;
      tr.precision(1);
      tr << std::fixed << X(pose.base.x()) << ',' << Y(pose.base.y()) << ' ' << X(pose.trunk.x()) << ','
         << Y(pose.trunk.y()) << sep;
      t.trunk += tr.str();
      const double dot = panel == 0 ? row.zmp_plan : row.cop_sim;
      std::snprintf(buf, sizeof buf, "%.1f%s", std::isfinite(dot) ? X(dot) : X(row.zmp_plan), sep);
      t.dot_x += buf;
      std::snprintf(buf, sizeof buf, "%d%s", std::isfinite(dot) ? 1 : 0, sep);
      t.dot_on += buf;
      std::snprintf(buf, sizeof buf, "%.1f%s", X(row.zmp_plan), sep);
      t.ref_x += buf;
    }
  }
  const std::string dur = std::to_string(duration) + "s";
  const auto animate = [&](const std::string& attribute, const std::string& values, bool discrete = false) {
    return "<animate attributeName=\"" + attribute + "\" dur=\"" + dur + "\" repeatCount=\"indefinite\"" +
           (discrete ? " calcMode=\"discrete\"" : "") + " values=\"" + values + "\"/>";
  };
  // The first frame as the attribute itself: a viewer without SMIL shows that frame.
  const auto first = [](const std::string& attribute, const std::string& values) {
    return " " + attribute + "=\"" + values.substr(0, values.find(';')) + "\"";
  };

  const double width = 2 * kPanelW + 20, height = kPanelH + 40;
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
      << "\" viewBox=\"0 0 " << width << ' ' << height << "\" font-family=\"sans-serif\">\n";
  svg << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  const char* leg_color[2] = {"#1f77b4", "#ff7f0e"};
  double last_x = 0.0;
  for (const plan::WalkStep& s : plan.steps) last_x = std::max(last_x, s.x0_m + s.task.ks_m);
  for (int panel = 0; panel < 2; ++panel) {
    const double ox = panel * (kPanelW + 20);
    svg << "<svg x=\"" << ox << "\" y=\"30\" width=\"" << kPanelW << "\" height=\"" << kPanelH << "\">\n";
    svg << "<rect width=\"100%\" height=\"100%\" fill=\"#f7f7f9\" stroke=\"#ccc\"/>\n";
    svg << "<g transform=\"translate(" << camera.substr(0, camera.find(';')) << ")\">" << "<animateTransform attributeName=\"transform\" type=\"translate\" dur=\"" << dur
        << "\" repeatCount=\"indefinite\" values=\"" << camera << "\"/>\n";
    svg << "<line x1=\"" << X(-1.0) << "\" y1=\"" << Y(0) << "\" x2=\"" << X(last_x + 1.0) << "\" y2=\"" << Y(0)
        << "\" stroke=\"#555\" stroke-width=\"2\"/>\n";
    for (const plan::WalkStep& s : plan.steps)  // footholds
      svg << "<rect x=\"" << X(s.x0_m + m.sole.heel_x) << "\" y=\"" << Y(0) << "\" width=\""
          << X(m.sole.toe_x - m.sole.heel_x) << "\" height=\"4\" fill=\"#bbb\"/>\n";
    const Track& t = tracks[panel];
    for (int leg = 0; leg < 2; ++leg) {
      svg << "<polyline fill=\"none\" stroke=\"" << leg_color[leg] << "\" stroke-width=\"5\" stroke-linecap=\"round\""
          << " stroke-linejoin=\"round\"" << first("points", t.legs[leg]) << ">" << animate("points", t.legs[leg])
          << "</polyline>\n";
      svg << "<polygon fill=\"" << leg_color[leg] << "\" fill-opacity=\"0.5\" stroke=\"" << leg_color[leg] << "\""
          << first("points", t.feet[leg]) << ">"
          << animate("points", t.feet[leg]) << "</polygon>\n";
    }
    svg << "<polyline fill=\"none\" stroke=\"#333\" stroke-width=\"7\" stroke-linecap=\"round\""
        << first("points", t.trunk) << ">"
        << animate("points", t.trunk) << "</polyline>\n";
    if (panel == 1)  // the plan's ZMP as a ring for comparison
      svg << "<circle cy=\"" << Y(0) << "\" r=\"6\" fill=\"none\" stroke=\"#d62728\" stroke-width=\"2\""
          << first("cx", t.ref_x) << ">"
          << animate("cx", t.ref_x) << "</circle>\n";
    svg << "<circle cy=\"" << Y(0) << "\" r=\"5\" fill=\"" << (panel == 0 ? "#d62728" : "#1f77b4") << "\""
        << first("cx", t.dot_x) << ">"
        << animate("cx", t.dot_x) << animate("opacity", t.dot_on, true) << "</circle>\n";
    svg << "</g>\n";
    svg << "<text x=\"8\" y=\"18\" font-size=\"13\" font-weight=\"bold\">"
        << (panel == 0 ? "planned" : "simulated (Simbody)") << "</text>\n";
    svg << "<text x=\"8\" y=\"34\" font-size=\"11\" fill=\"" << (panel == 0 ? "#d62728" : "#1f77b4") << "\">● "
        << (panel == 0 ? "planned ZMP" : "centre of pressure") << "</text>\n";
    if (panel == 1) svg << "<text x=\"8\" y=\"48\" font-size=\"11\" fill=\"#d62728\">○ planned ZMP</text>\n";
    svg << "</svg>\n";
  }
  // Title and a time bar.
  char title[200];
  std::snprintf(title, sizeof title, "gaitsweep walk: %zu steps, %s, %.2f s", plan.steps.size(),
                r.walked ? "walked" : r.fell ? "fell" : "did not walk", r.log.back().t);
  svg << "<text x=\"10\" y=\"20\" font-size=\"14\" font-weight=\"bold\">" << title << "</text>\n";
  svg << "<rect x=\"0\" y=\"" << height - 6 << "\" height=\"6\" fill=\"#999\">"
      << "<animate attributeName=\"width\" dur=\"" << dur << "\" repeatCount=\"indefinite\" values=\"0;" << width
      << "\"/></rect>\n";
  svg << "</svg>\n";
  std::ofstream out(path);
  out << svg.str();
  if (!out) throw std::invalid_argument("animation '" + path + "': cannot write");
}

}  // namespace gaitsweep::figures
