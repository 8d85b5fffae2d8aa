#pragma once
// Grid-independence studies (Yang et al. 2025, Table 2): one load case of one diaphragm on a series of
// meshes, coarse to fine; per level the quantities of interest, their deviation from the next finer level,
// and the Grid Convergence Index (calib/gci.hpp). The study is a list of independent, deterministic jobs
// (family, level) -> JobResult, each built from the base configuration with named overrides (the mesh
// size), so that the jobs can run at once, in any order, or on other machines; analyse() combines them.
#include "calib/case.hpp"
#include "calib/gci.hpp"
#include "common/config.hpp"

#include <optional>
#include <string>
#include <vector>

namespace diaphragm::calib {

enum class GridLoad {
  force,     // a shaft force (N) under force control: the paper's 8.7 N (RD) and 1.35 N (CD)
  stroke,    // a prescribed shaft displacement (mm)
  pressure,  // a liquid pressure (MPa) at a held shaft
  sweep,     // the diaphragm's own [characterise.NAME] sweep: for the fitted coefficients k and kv
};

// The quantities a study can follow. Each has a name (the config's and the column's stem) and a unit.
enum class GridQuantity { displacement, force, volume, max_von_mises, k, kv };
struct QuantityInfo {
  GridQuantity id;
  const char* name;  // "displacement"
  const char* unit;  // "mm"
  const char* column;  // "displacement_mm"
};
const std::vector<QuantityInfo>& grid_quantities();
const QuantityInfo& info(GridQuantity q);

struct GridLevel {
  std::string name;  // "1", "2", ... or the geometry's level names
  // One of: a factor on the diaphragm's level_scale, or an element size (mm) replacing its mesh size.
  double scale = 0, size = 0;
};

struct GridStudyPlan {
  std::string config_path;
  std::vector<Override> overrides;  // applied to the base configuration before each job's own
  std::string diaphragm;
  GridLoad load = GridLoad::force;
  double value = 0;  // N, mm or MPa
  std::vector<GridQuantity> quantities;
  std::vector<GridLevel> levels;      // coarse to fine
  std::vector<std::string> families;  // "triangle" (CGAL, P2/P1), "quadrilateral" (mapped strip, Q2/Q1)
  double deviation_threshold = 0.02;  // the paper's 2 % between a level and the next finer
  double gci_threshold = 0.05;        // GCI_fine of the recommended level's pair
  double expected_order = 0;          // the element's formal order for these quantities; 0: not compared
  int threads_per_job = 0;            // assembly threads in each job; 0: the solver's setting
};

// [grid_study] of root (the rest of the file is the base case). Every key checked; ConfigError naming it.
// The levels default to the diaphragm's configured size levels.
GridStudyPlan read_grid_study(ConfigTable& root, const std::string& config_path,
                              const std::vector<Override>& overrides);
// Parse, apply the overrides, read the plan and build and mesh the base case once (so every input error is
// found before a job runs). Throws ConfigError.
GridStudyPlan load_grid_study(const std::string& config_path, const std::vector<Override>& overrides = {});

struct GridJob {
  std::string family;
  std::size_t level = 0;
  std::string id() const;  // "triangle_3": a file stem
};
std::vector<GridJob> jobs(const GridStudyPlan& plan);
// The overrides that turn the base configuration into this job's case.
std::vector<Override> job_overrides(const GridStudyPlan& plan, const GridJob& job);

struct JobResult {
  GridJob job;
  bool ok = false;
  std::string failure;  // why not, with where (the largest force reached, ...)
  long domain_elements = 0, boundary_elements = 0, unknowns = 0;
  double h_mm = 0;  // representative size (total area / elements)^(1/2), Celik Eq. 1
  std::vector<double> values;  // per plan.quantities
  int newton_iterations = 0, load_steps = 0;
  // Where the job's path passed a snap-through (stable-path following, or plain stepping that stalled and was
  // run again on the stable path): what it passed, e.g. "reached past 1 snap-through (x 4.49 -> 7.12 mm, F 6.19
  // -> 6.19 N), on the stable path after plain stepping stalled: ..."; empty when the path was smooth. Its
  // values then lie on a post-snap branch, which analyse() warns about.
  std::string path_note;
};

// One job, start to end: build the case, mesh the studied diaphragm (only it), solve, measure. Deterministic; never throws for a solver
// failure (ok = false, failure says where); throws ConfigError for input the job cannot build.
JobResult run_job(const GridStudyPlan& plan, const GridJob& job);

struct LevelRow {
  const JobResult* job = nullptr;
  std::vector<double> deviation;  // per quantity: |q - q_finer| / |q_finer|; NaN on the finest level
};
struct QuantityStudy {
  GridQuantity quantity;
  std::string family;
  std::optional<GciResult> gci;     // from the finest three levels that succeeded
  std::optional<std::size_t> recommended_level;  // index into plan.levels: this quantity's own
  std::vector<std::string> warnings;
};
// The level a family recommends for all its quantities: the finest of theirs, and the quantity that decides
// it (or, where some quantity recommends none, the first such).
struct FamilyRecommendation {
  std::string family;
  std::optional<std::size_t> level;  // index into plan.levels
  std::string decided_by;            // the quantity's name
};
struct GridStudyResult {
  std::vector<LevelRow> rows;  // per job, in jobs() order
  std::vector<QuantityStudy> studies;
  std::vector<FamilyRecommendation> overall;  // one per family
  std::vector<std::string> failures;  // jobs that failed, one line each
};
// Deviations, GCI per quantity and family, and the recommended level per quantity: the coarsest from which on
// every level deviates from the next finer by less than deviation_threshold, and whose error band
// 1.25 |q - q_ext| / |q_ext| against the Richardson extrapolate is below gci_threshold; per family the finest
// of them, with the quantity that decides.
GridStudyResult analyse(const GridStudyPlan& plan, const std::vector<JobResult>& results);

}  // namespace diaphragm::calib
