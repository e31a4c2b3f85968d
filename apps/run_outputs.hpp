// The files `nullspace run` writes from an episode's record: the CSV time series and the SVG plots
// (clearance, tracking error, joints against limits, top and side views of the scene with the
// robot drawn at several instants).
#pragma once

#include <string>

#include "apps/replay.hpp"
#include "apps/svg_plot.hpp"
#include "nullspace/episode/episode.hpp"
#include "nullspace/episode/run_record.hpp"
#include "nullspace/world/scene.hpp"

namespace nullspace::apps {

using episode::RunRecord;

/// What write_run_outputs writes beside metrics.json, timeseries.csv, the plots and path.json.
struct RunOutputOptions {
  bool replay = true;  // replay.html
  ReplayMeshes meshes = ReplayMeshes::Auto;
};

/// Every file of a finished episode in dir (docs/commands.md, `run`): metrics.json,
/// timeseries.csv, the SVG plots, path.json (with a plan) and replay.html. `run`, `compare` and a
/// study's kept runs write them so. dir must exist.
void write_run_outputs(const std::string& dir, const Scene& scene, const episode::Episode& e,
                       const RunOutputOptions& options = {});

/// time, q_i, qd_i, operational point and reference, errors, clearance and the closest pair
/// (link, obstacle, distance), contacts, activations.
/// Everything but wall-clock figures: the same seed gives the same bytes.
void write_time_series_csv(const std::string& path, const RunRecord& record, const Scene& scene);
/// The wall-clock figures per step, apart: t and the controller's tick time (µs).
void write_timing_csv(const std::string& path, const RunRecord& record);

/// clearance.svg, tracking_error.svg, joints.svg, top_view.svg, side_view.svg in dir.
void write_run_plots(const std::string& dir, const RunRecord& record, const Scene& scene);

/// The top (x–y) or side (x–z) view of a run: obstacles (unknown ones hatched and outlined on
/// top of the robot, moving ones at several instants along their dashed path), the robot at
/// six instants, the executed and (on top) the planned operational-point path, the goal, and
/// markers at the first contact and at the protective stop. Every element has a class
/// (Drawing's `css_class`) that names what it is.
Drawing scene_view(const RunRecord& record, const Scene& scene, bool top);

}  // namespace nullspace::apps
