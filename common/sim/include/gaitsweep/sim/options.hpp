#pragma once
/// \file
/// Typed options of a rollout: the contact model, the integrator, the controller and the
/// verdict's thresholds. Filled from the `[rollout]` table by gaitsweep::config, which
/// validates every value; the defaults are the ones that walked the library's gaits.

#include <array>
#include <string>

namespace gaitsweep::sim {

/// How the sole's friction is modelled.
enum class ContactModel {
  /// "anchored": each sole corner is held by a tangential spring and damper to an anchor on the
  /// ground, limited to mu_s N while it sticks and mu_d N while it slides (the anchor then
  /// follows the corner); the integrator sees k_t, not a steep friction curve (sole_contact).
  kAnchored,
  /// "stribeck": Simbody's compliant contact, friction mu(v) N regularized over v_t
  /// (transition_velocity), stiff at rest: about mu N / v_t per corner.
  kStribeck,
};
ContactModel parseContactModel(const std::string& name);
const char* contactModelName(ContactModel model);

/// Sole–ground contact: a penalty force f = k x (1 + c ẋ) at each penetrating sole corner,
/// with friction after `model`.
struct ContactOptions {
  ContactModel model = ContactModel::kAnchored;  //!< [anchored]
  double stiffness = 1e6;            //!< N/m per surface (in series: k / 2) [1e6]
  double dissipation = 2.0;          //!< Hunt–Crossley c, s/m [2]
  double mu_static = 0.8;            //!< [0.8]
  double mu_dynamic = 0.6;           //!< [0.6] (the planner's μ)
  double mu_viscous = 0.0;           //!< [0] (stribeck)
  double transition_velocity = 0.05; //!< m/s, friction regularization v_t [0.05] (stribeck)
  double friction_stiffness = 1e5;   //!< N/m per corner, the anchor spring k_t [1e5] (anchored)
  double friction_damping = 500.0;   //!< N·s/m per corner, its damper c_t [500] (anchored)
  double friction_update_s = 1e-3;   //!< s, the anchors' update period [1e-3] (anchored)
  /// Track the energy the contact takes (an extra integrated state), for energy ledgers; not a
  /// config key (the stribeck model always tracks it).
  bool track_energy = false;
};

/// The time integrator of a rollout.
enum class Integrator {
  kRungeKuttaMerson,     //!< "rkm": 4th order, error-controlled
  kRungeKutta3,          //!< "rk3"
  kRungeKuttaFeldberg,   //!< "rkf"
  kSemiExplicitEuler2,   //!< "semi_explicit_euler2": 1st order with a 2nd-order error estimate
  kVerlet,               //!< "verlet"
};
Integrator parseIntegrator(const std::string& name);
const char* integratorName(Integrator integrator);

/// Where a step's plan (drawn in its stance foot's frame) is placed in the world.
enum class Anchor {
  kStanceFoot,  //!< "stance_foot": at the stance foot where it stands at the step's start
  kPlan,        //!< "plan": at the planned foothold n k_s / 2, whatever the earlier steps did
};
Anchor parseAnchor(const std::string& name);
const char* anchorName(Anchor anchor);

/// Feed-forward + PD + balance (paper eqs. 8–9), evaluated at `control_rate_hz` and held.
struct ControllerOptions {
  std::array<double, 3> kp{400.0, 400.0, 200.0};  //!< N·m/rad per hip, knee, ankle
  std::array<double, 3> kd{20.0, 20.0, 10.0};     //!< N·m·s/rad per hip, knee, ankle
  std::array<double, 3> base_kp{2000.0, 2000.0, 300.0};  //!< base x, z (N/m), pitch (N·m/rad)
  std::array<double, 3> base_kd{200.0, 200.0, 30.0};     //!< base x, z (N·s/m), pitch (N·m·s/rad)
  double feedforward_scale = 1.0;  //!< factor on the planned torque τ* [1] (ablations: 0)
  bool balance = true;             //!< the base-wrench term Σ c_f A_fᵀ W_B [true]
  double control_rate_hz = 1000.0; //!< zero-order hold of the torques [1000]
  /// Factor on the front (swing) ankle's PD gains from `touchdown_lead_s` before the planned
  /// touchdown to the end of the step: a foot that lands early meets a softer ankle (1: off) [0.3]
  double touchdown_ankle_gain = 0.3;
  double touchdown_lead_s = 0.05;  //!< s [0.05]
  /// Where the base reference, the planned ZMP and the landing point of each step are placed:
  /// at the real stance foot, as a step planner re-plans from where the foot stands
  /// [stance_foot]; `plan` keeps the planned footholds (a foot that lands 1 cm off then
  /// has its base pulled 1 cm against its legs, and on quick long torque-cost steps that
  /// error grows about 2.5× per step).
  Anchor anchor = Anchor::kStanceFoot;
};

/// Errors are measured from the plan (never absolute heights: a squatting gait is a gait).
struct Thresholds {
  double fall_pitch_rad = 0.5;     //!< |base pitch − planned| beyond this: fell (`pitch`)
  double fall_height_m = 0.3;      //!< |base height − planned| beyond this: fell (`height`)
  double fall_contact_m = 0.02;    //!< a link origin other than a foot below this: fell (`contact`)
  double walk_touchdown_m = 0.05;  //!< touchdown placement error below this to walk
  double walk_slip_m = 0.02;       //!< stance-foot slip below this to walk
  double walk_pitch_rad = 0.2;     //!< max |pitch error| below this to walk
};

/// [rollout]
struct RolloutOptions {
  ContactOptions contact;
  Integrator integrator = Integrator::kRungeKuttaMerson;
  double accuracy = 1e-3;      //!< integrator accuracy [1e-3]
  double max_step_s = 0.0;     //!< integrator step bound, s; 0 = the hold period [0]
  ControllerOptions controller;
  Thresholds thresholds;
  int steps = 10;              //!< consecutive steps of one rollout [10]
};

}  // namespace gaitsweep::sim
