#pragma once
/// \file
/// The TOML configuration: one place that parses it into typed option structs and
/// validates every value once, with errors that name the table, key, value and the
/// allowed range.

#include <cstdint>
#include <string>
#include <vector>

#include "gaitsweep/gait/options.hpp"
#include "gaitsweep/sim/options.hpp"

namespace gaitsweep::config {

/// [robot]
struct RobotOptions {
  std::string urdf;        //!< path to the URDF, resolved relative to the config file
  double gravity = 9.81;   //!< m/s²
};

/// [spline]
struct SplineOptions {
  int degree = 5;          //!< B-spline degree d
  int control_points = 32; //!< n per joint (N_SPLINE = 6 n)
  int cyclic_orders = 3;   //!< derivatives matched across the leg swap (3: q, q̇, q̈)
};

/// One axis of the task grid: `points` values evenly spaced in [min, max].
struct GridAxis {
  double min = 0.0;
  double max = 0.0;
  int points = 1;
  std::vector<double> values() const;
};

/// [sweep.grid]
struct GridOptions {
  GridAxis ks{0.0, 1.2, 4};   //!< stride length k_s, m
  GridAxis kt{0.5, 1.08, 3};  //!< step time k_t, s
};

/// [sweep.adaptive]: after the initial grid, rounds of task points placed where the learned
/// model is least trustworthy (not part of the sweep's identity: rounds may be added to a
/// finished sweep). rounds = 0 switches it off.
struct AdaptiveOptions {
  int rounds = 0;               //!< rounds after the grid (0: a uniform sweep)
  int points_per_round = 8;     //!< task points added per round
  int budget_points = 0;        //!< most points the sweep may hold, the grid's included (0: no cap)
  double target_violation = 0.0;  //!< stop once the held-out max dense violation is at most this (0: no target)
  std::string criterion = "violation";  //!< variance (GPR), cv_error, violation or violation_distance
  std::string learner = "knn";  //!< the model the rounds fit (default settings)
  int neighbors = 5;            //!< kNN's n, where the rounds fit kNN
  int candidates = 400;         //!< seeded candidate points per round (also the held-out set of the target)
  double min_spacing = 0.0;     //!< normalized distance kept to other points (0: 0.25 / √n, at most half the grid's finer spacing)
  bool enabled() const { return rounds > 0; }
};

/// [sweep.seeding]: rounds of neighbour seeding after the grid and its adaptive rounds. Each
/// round re-solves every point from the best result of each of its neighbours (the 4 nearest
/// in grid steps) whose best fell in the round before (the first round: from every
/// neighbour), as refine tasks; a cheaper basin that one point's starts found spreads to the
/// points whose own starts missed it. The rounds end after `rounds`, or when a round lowers
/// no point's best by more than `min_gain`.
struct SeedingOptions {
  int rounds = 0;          //!< rounds after the grid (0: none)
  double min_gain = 1e-3;  //!< a point's best counts as fallen when it fell by more than this fraction
  bool enabled() const { return rounds > 0; }
};

/// [sweep] (the keys that exist so far).
struct SweepOptions {
  gait::Cost cost = gait::Cost::kVelocity;  //!< cost of every solve
  int starts_per_point = 2;                 //!< seeded starts per grid point (global search)
  std::uint64_t seed = 1;                   //!< sweep seed; start seeds derive from it
  int max_attempts = 3;                     //!< expired leases before a task fails
  std::string solver = "ipopt";             //!< "ipopt", or "synthetic" (benchmarks, fault tests)
  double synthetic_seconds = 0.0;           //!< duration of a synthetic solve
  double heartbeat_seconds = 1.0;           //!< Paranoid Pirate heartbeat interval
  int liveness = 3;                         //!< missed heartbeats before a peer counts as lost
  AdaptiveOptions adaptive;                 //!< [sweep.adaptive]
  SeedingOptions seeding;                   //!< [sweep.seeding]
};

/// [validation]: which gaits the validation walks (besides every grid point's optimum).
struct ValidationSettings {
  bool predicted = true;     //!< the learners' cross-validation predictions and the final model's
  int off_grid_points = 50;  //!< final-model rollouts at seeded points off the grid
  std::uint64_t seed = 1;    //!< of those points
};

struct Config {
  std::string path;        //!< file it was read from ("" for text)
  std::string text;        //!< the TOML text as read
  RobotOptions robot;
  SplineOptions spline;
  gait::ProblemOptions problem;
  gait::StartOptions start;
  GridOptions grid;
  SweepOptions sweep;
  sim::RolloutOptions rollout;  //!< [rollout]: not part of the sweep's identity (model::problemHash)
  ValidationSettings validation;  //!< [validation]: not part of it either
};

/// Parses and validates TOML text; relative paths resolve against `base_dir`.
/// Throws std::invalid_argument with "<source>:<line>:<col>" for syntax errors and
/// "[table] key = value: <what is allowed>" for bad values or unknown keys.
Config parseConfig(const std::string& text, const std::string& base_dir,
                   const std::string& source_name = "config");

/// The [rollout] options as canonical TOML (every key, full precision, `[rollout]` and its
/// subtables): what a ROLLOUT assignment carries and what rolloutSettingsHash() hashes.
std::string rolloutToml(const sim::RolloutOptions& options);
/// Parses a text of [rollout] tables (as rolloutToml() writes it) with the checks of
/// parseConfig(); any other table is refused. Throws std::invalid_argument naming the key.
/// A text from before a key existed keeps its stored meaning: no `model` in
/// [rollout.contact] is `stribeck`, no `anchor` in [rollout.controller] is `plan`.
sim::RolloutOptions parseRolloutToml(const std::string& text, const std::string& source_name);
/// hashHex(rolloutToml(options)): recorded with every rollout (column settings_hash).
std::string rolloutSettingsHash(const sim::RolloutOptions& options);

/// Reads a file and calls parseConfig() with the file's directory as base.
Config loadConfig(const std::string& path);

}  // namespace gaitsweep::config
